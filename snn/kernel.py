"""The compiled inner loop of :meth:`snn.network.Network.simulate`: ``unfolds`` hybrid Euler steps of B
copies in one call (numba), O(neurons + synapses) per copy and unfold.

Per unfold, every presynaptic neuron's conductance gate is computed once -- the Eq. 5 sigmoid
``g = 1/2 + tanh(sigma (V - mu) / 2) / 2`` of a leaky integrator (:func:`tanh`), or ``g = 1`` in the unfold after
a spike of a LIF neuron -- then each target sums its in-edges (a CSR over targets) and takes the
semi-implicit step (:func:`snn.neurons.semi_implicit_step`) and, for LIF neurons, the spike rule
(:func:`snn.neurons.fire_and_reset`). When sigma and mu are given per synapse and copy the
sigmoid is evaluated per synapse instead. The batch is the innermost, contiguous axis; every copy
sees the same float32 operations in the same order, so a copy's result does not depend on the
batch it runs in. No fast-math: results are reproducible bit for bit.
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


@numba.njit(cache=True, inline="always", error_model="numpy")
def tanh(x):  # pragma: no cover - compiled
    """float32 tanh as Eigen's rational approximation (odd degree-13 / even degree-6 polynomials on
    x clamped to +-7.905; max abs error 3.4e-7 against float64 tanh): unlike a libm call it
    vectorises across the batch, which halves the cost of an unfold."""
    x = _TANH_CLAMP if x > _TANH_CLAMP else (-_TANH_CLAMP if x < -_TANH_CLAMP else x)
    x2 = x * x
    a, b = _TANH_P, _TANH_Q
    p = ((((((a[6] * x2 + a[5]) * x2 + a[4]) * x2 + a[3]) * x2 + a[2]) * x2 + a[1]) * x2 + a[0])
    q = (((b[3] * x2 + b[2]) * x2 + b[1]) * x2 + b[0])
    return x * p / q


@numba.njit(cache=True, nogil=True, error_model="numpy")
def advance(v, fired, drive, leak, w, in_ptr, in_edges, sources, reversal, spiking, threshold, reset,  # noqa: C901  one fused numba kernel
            half_sigma, mu, per_synapse, cm_dt, unfolds, spikes, v_sum, conductance=True):  # pragma: no cover - compiled
    """Advance ``v`` and ``fired`` (n, B) in place by ``unfolds`` steps; adds the spike counts and
    potentials of every unfold to ``spikes`` and ``v_sum`` (n, B).

    ``conductance=False`` makes every synapse current-based: ``sum w g E`` enters the numerator and
    ``sum w g`` stays out of the denominator (``V <- (cm/dt V + drive + sum w g E) / (cm/dt + gleak)``).

    ``drive`` = gleak vleak + I and ``leak`` = cm/dt + gleak (n, B); ``w`` (m, B) synaptic weights;
    edges of target ``t`` are ``in_edges[in_ptr[t]:in_ptr[t + 1]]``; ``spiking`` (n,) marks LIF
    neurons. ``half_sigma``/``mu`` are (n, 1) per presynaptic neuron, or (m, B) per synapse when
    ``per_synapse``."""
    n, batch = v.shape
    gate = np.zeros((n, batch), np.float32)
    new_v = np.empty((n, batch), np.float32)
    num = np.empty(batch, np.float32)
    den = np.empty(batch, np.float32)
    for _ in range(unfolds):
        for j in range(n):
            if spiking[j]:
                for b in range(batch):
                    gate[j, b] = np.float32(1.0) if fired[j, b] else np.float32(0.0)
            elif not per_synapse:
                for b in range(batch):
                    gate[j, b] = _HALF + _HALF * tanh(half_sigma[j, 0] * (v[j, b] - mu[j, 0]))
        for t in range(n):
            for b in range(batch):
                num[b] = cm_dt[t] * v[t, b] + drive[t, b]
                den[b] = leak[t, b]
            for k in range(in_ptr[t], in_ptr[t + 1]):
                e = in_edges[k]
                j = sources[e]
                rev = reversal[e]
                if per_synapse and not spiking[j]:
                    for b in range(batch):
                        wg = w[e, b] * (_HALF + _HALF * tanh(half_sigma[e, b] * (v[j, b] - mu[e, b])))
                        num[b] += wg * rev
                        if conductance:
                            den[b] += wg
                else:
                    for b in range(batch):
                        wg = w[e, b] * gate[j, b]
                        num[b] += wg * rev
                        if conductance:
                            den[b] += wg
            for b in range(batch):
                new_v[t, b] = num[b] / den[b]
        for t in range(n):
            for b in range(batch):
                x = new_v[t, b]
                f = x >= threshold[t]
                if f:
                    x = reset[t]
                    spikes[t, b] += np.float32(1.0)
                fired[t, b] = f
                v[t, b] = x
                v_sum[t, b] += x
