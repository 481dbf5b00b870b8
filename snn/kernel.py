"""The compiled inner loop of :meth:`snn.network.Network.simulate`: ``unfolds`` hybrid Euler steps of B
copies in one call (numba), O(neurons + synapses) per copy and unfold.

Layout: lanes. Inside the kernel the state of neuron position ``p`` and copy ``b`` is lane
``p B + b`` of a flat array, the neurons ordered by decreasing in-degree (``Network._rows``);
the synapses are stored slot by slot (jagged diagonals): slot ``k`` holds the ``k``-th in-edge of every
neuron with more than ``k`` of them, in the same lane order, so the neurons that slot ``k`` reaches
are a prefix of the lanes. One unfold is a few flat loops whose length is not B (numba vectorises
innermost loops only, and a loop over B = 4 copies is too short; its superword vectoriser is off):

1. the Eq. 5 gates ``g = 1/2 + tanh(sigma (V - mu) / 2) / 2`` of the leaky integrators
   (:func:`tanh`), ``g = 1`` in the unfold after a spike of a LIF neuron and else 0, once per
   neuron lane, then copied to the synapse lanes of its out-edges (or, when sigma and mu are given
   per synapse and copy, once per synapse lane from the presynaptic potentials copied there);
2. ``num = cm/dt V + drive``, ``den = leak`` per neuron lane;
3. per slot, ``wg = w g; num += wg E; den += wg`` over the slot's lanes, so each neuron sums its
   in-edges in edge order, whatever the batch;
4. the semi-implicit step ``V = num / den`` (:func:`snn.neurons.semi_implicit_step`) and, for LIF
   neurons, the spike rule (:func:`snn.neurons.fire_and_reset`).

Every copy sees the same float32 operations in the same order, so a copy's result does not depend
on the batch it runs in. No fast-math: results are reproducible bit for bit.
"""

from __future__ import annotations

import numba
import numpy as np

_HALF = np.float32(0.5)
_TANH_CLAMP = np.float32(7.90531110763549805)
_TANH_P = tuple(np.float32(c) for c in (4.89352455891786e-03, 6.37261928875436e-04, 1.48572235717979e-05,
                                        5.12229709037114e-08, -8.60467152213735e-11, 2.00018790482477e-13,
                                        -2.76076847742355e-16))
_TANH_Q = tuple(np.float32(c) for c in (4.89352518554385e-03, 2.26843463243900e-03, 1.18534705686654e-04,
                                        1.19825839466702e-06))
_JIT = {"cache": True, "nogil": True, "error_model": "numpy"}


@numba.njit(cache=True, inline="always", error_model="numpy")
def tanh(x):  # pragma: no cover - compiled
    """float32 tanh as Eigen's rational approximation (odd degree-13 / even degree-6 polynomials on
    x clamped to +-7.905; max abs error 3.4e-7 against float64 tanh): unlike a libm call it
    vectorises, which halves the cost of an unfold."""
    x = _TANH_CLAMP if x > _TANH_CLAMP else (-_TANH_CLAMP if x < -_TANH_CLAMP else x)
    x2 = x * x
    a, b = _TANH_P, _TANH_Q
    p = ((((((a[6] * x2 + a[5]) * x2 + a[4]) * x2 + a[3]) * x2 + a[2]) * x2 + a[1]) * x2 + a[0])
    q = (((b[3] * x2 + b[2]) * x2 + b[1]) * x2 + b[0])
    return x * p / q


@numba.njit(**_JIT)
def _to_lanes(a, rows):  # pragma: no cover - compiled
    """The flat lanes of ``a`` (n, B): lane ``p B + b`` is ``a[rows[p], b]``."""
    n, batch = a.shape
    out = np.empty(n * batch, a.dtype)
    for p in range(n):
        out[p * batch:(p + 1) * batch] = a[rows[p]]
    return out


@numba.njit(**_JIT)
def _from_lanes(a, lanes, rows):  # pragma: no cover - compiled
    """Write flat lanes back into ``a`` (n, B): the inverse of :func:`_to_lanes`."""
    n, batch = a.shape
    for p in range(n):
        a[rows[p]] = lanes[p * batch:(p + 1) * batch]


_SHORT_BLOCKS = 16   # below this B a block is copied lane by lane across the blocks (an inner loop of B does not vectorise)


@numba.njit(**_JIT)
def _gather_blocks(out, a, blocks):  # pragma: no cover - compiled
    """Block ``q`` of ``out`` is block ``blocks[q]`` of ``a`` (blocks of B lanes, one per copy)."""
    batch = out.size // blocks.size
    if batch < _SHORT_BLOCKS:
        for b in range(batch):
            for q in range(blocks.size):
                out[q * batch + b] = a[blocks[q] * batch + b]
    else:
        for q in range(blocks.size):
            src, dst = blocks[q] * batch, q * batch
            for b in range(batch):
                out[dst + b] = a[src + b]


@numba.njit(**_JIT)
def _gates(gate, v, fired, spiking_lanes, half_sigma, mu):  # pragma: no cover - compiled
    """``gate[i]`` = the Eq. 5 sigmoid ``1/2 + tanh(half_sigma[i] (v[i] - mu[i])) / 2``, then, at the
    lanes ``spiking_lanes`` (LIF neurons), ``fired[i]`` (1 or 0)."""
    for i in range(gate.size):
        gate[i] = _HALF + _HALF * tanh(half_sigma[i] * (v[i] - mu[i]))
    for i in spiking_lanes:
        gate[i] = np.float32(1.0) if fired[i] else np.float32(0.0)


@numba.njit(**_JIT)
def _synaptic_sums(num, den, w, gate, reversal, slot_lanes, conductance):  # pragma: no cover - compiled
    """``num[i] += w g E`` and (conductance synapses) ``den[i] += w g`` for the synapse lanes of
    every slot in turn; slot ``k`` is ``slot_lanes[k]:slot_lanes[k + 1]`` and reaches the neuron
    lanes ``0 .. slot length - 1``."""
    for k in range(slot_lanes.size - 1):
        lo, hi = slot_lanes[k], slot_lanes[k + 1]
        wk, gk, ek = w[lo:hi], gate[lo:hi], reversal[lo:hi]
        for i in range(hi - lo):
            wg = wk[i] * gk[i]
            num[i] += wg * ek[i]
            if conductance:
                den[i] += wg


@numba.njit(**_JIT)
def _step_and_fire(v, fired, spikes, v_sum, num, den, threshold, reset):  # pragma: no cover - compiled
    """Per neuron lane ``V = num / den``, then the spike rule: ``V >= threshold`` fires (``spikes += 1``)
    and resets to ``reset``; ``v_sum += V``."""
    for i in range(v.size):
        x = num[i] / den[i]
        f = x >= threshold[i]
        if f:
            x = reset[i]
            spikes[i] += np.float32(1.0)
        fired[i] = f
        v[i] = x
        v_sum[i] += x


@numba.njit(**_JIT)
def advance(v, fired, spikes, v_sum, drive, rows, leak, cm_dt, threshold, reset, w, reversal, slot_lanes,
            sources, gate_spiking, half_sigma, mu, per_synapse, unfolds, conductance=True):  # pragma: no cover - compiled
    """Advance ``v`` and ``fired`` (n, B) in place by ``unfolds`` steps; adds the spike counts and
    potentials of every unfold to ``spikes`` and ``v_sum`` (n, B).

    Per unfold ``V <- (cm/dt V + drive + sum w g E) / (leak + sum w g)`` with ``drive`` = gleak vleak
    + I (n, B) and ``leak`` = cm/dt + gleak; ``conductance=False`` (current synapses) leaves
    ``sum w g`` out of the denominator. Neuron ``rows[p]`` is lane block ``p``; ``leak``, ``cm_dt``,
    ``threshold``, ``reset`` are given per neuron lane (n B,); ``w`` and ``reversal`` per synapse lane
    (m B,), slot by slot (``slot_lanes``), and ``sources`` (m,) the position of each synapse's
    presynaptic neuron. The gates are one per neuron lane, or one per synapse lane when
    ``per_synapse``: ``half_sigma``, ``mu`` and ``gate_spiking``, the gates from LIF neurons."""
    v_l, fired_l, drive_l = _to_lanes(v, rows), _to_lanes(fired, rows), _to_lanes(drive, rows)
    spikes_l, v_sum_l = _to_lanes(spikes, rows), _to_lanes(v_sum, rows)
    num, den = np.empty(v_l.size, np.float32), np.empty(v_l.size, np.float32)
    gate, synapse_gate = np.empty(half_sigma.size, np.float32), np.empty(w.size, np.float32)
    v_pre, fired_pre = np.empty(w.size if per_synapse else 0, np.float32), np.empty(w.size if per_synapse else 0, np.bool_)
    for _ in range(unfolds):
        if per_synapse:
            _gather_blocks(v_pre, v_l, sources)
            _gather_blocks(fired_pre, fired_l, sources)
            _gates(synapse_gate, v_pre, fired_pre, gate_spiking, half_sigma, mu)
        else:
            _gates(gate, v_l, fired_l, gate_spiking, half_sigma, mu)
            _gather_blocks(synapse_gate, gate, sources)
        for i in range(v_l.size):
            num[i] = cm_dt[i] * v_l[i] + drive_l[i]
            den[i] = leak[i]
        _synaptic_sums(num, den, w, synapse_gate, reversal, slot_lanes, conductance)
        _step_and_fire(v_l, fired_l, spikes_l, v_sum_l, num, den, threshold, reset)
    _from_lanes(v, v_l, rows)
    _from_lanes(fired, fired_l, rows)
    _from_lanes(spikes, spikes_l, rows)
    _from_lanes(v_sum, v_sum_l, rows)
