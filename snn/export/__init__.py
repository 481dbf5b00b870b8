"""Trained spiking policies leave the toolkit: :func:`to_torch` rebuilds one as a ``torch.nn.Module``
that acts as our simulator does, step for step (:mod:`snn.export.pytorch`); :func:`to_nir` writes it
as a NIR graph, exact for :data:`snn.policies.LIF_CURRENT` and linearised for the conductance
network, and :func:`nir_fidelity` measures how snnTorch running that graph acts beside our kernel
(:mod:`snn.export.nir`).

Needs the optional extra ``brain-topokit[export]`` (PyTorch, CPU torch suffices; nir, nirtorch,
snnTorch); importing this package imports none of them.
"""

from __future__ import annotations

import importlib.util

from topokit.errors import ConstraintError

EXTRA = "pip install 'brain-topokit[export]' (CPU torch suffices)"

__all__ = ["nir_fidelity", "to_nir", "to_torch"]
NIR_MODULES = ("torch", "nir", "nirtorch", "snntorch")


def require(*modules: str) -> None:
    """Raise our error naming the ``export`` extra when one of ``modules`` cannot be imported."""
    missing = [m for m in modules if importlib.util.find_spec(m) is None]
    if missing:
        raise ConstraintError(f"the export needs {', '.join(missing)}, which is not installed: {EXTRA}")


def to_torch(trained, theta=None, obs_mean=None, obs_std=None, *, action_bounds=None, exact: bool = True,
             surrogate_slope: float = 10.0):
    """Rebuild a trained spiking policy as a ``torch.nn.Module`` that reproduces its actions.

    The module (:class:`snn.export.pytorch.SpikingPolicyModule`) runs the same network as
    :meth:`snn.Network.simulate` on the graph's edges only: the observation normaliser, the input
    projection onto the LIF input layer, ``unfolds`` semi-implicit Euler steps of the conductance
    synapses per environment step, the LIF spike and reset of the input and motor layers, and the
    readout ``u = tanh(P_out (z - m) / s + b)``. With ``exact=True`` every float32 operation is the
    simulator's, in its order, so actions agree to float32 rounding of the final readout (measured:
    <= 1e-6 over 1,000 HalfCheetah steps). ncps' ``LTCCell`` is not used, see
    :mod:`snn.export.pytorch` for why.

    Parameters
    ----------
    trained : object or snn.SNNPolicy
        A trained policy with attributes ``policy`` (an :class:`snn.SNNPolicy`), ``theta``,
        ``obs_mean`` and ``obs_std`` (what ``snn.load_policy`` returns); or the policy itself, with
        ``theta`` (and the normaliser) given as the next arguments.
    theta : array_like, optional
        ``(P,)`` parameter vector, when ``trained`` is a policy.
    obs_mean : array_like, optional
        ``(obs_dim,)`` observation mean of the normaliser. Default: 0 (or ``trained.obs_mean``).
    obs_std : array_like, optional
        ``(obs_dim,)`` observation std. Default: 1 (or ``trained.obs_std``).
    action_bounds : tuple of array_like, optional
        ``(low, high)`` of the environment's action box: the module then returns environment
        actions (float64, as :func:`snn.encoding.to_action_space`); default: ``u`` in [-1, 1].
    exact : bool, default True
        Reproduce the simulator's float32 arithmetic (sequential synaptic sums, numpy's input
        projection); ``False`` uses plain torch reductions (faster, runs on a GPU; actions differ by
        float32 rounding, and a spike may then flip).
    surrogate_slope : float, default 10.0
        Slope k of the fast-sigmoid surrogate gradient ``1 / (1 + k |V - threshold|)^2`` of the spike.

    Returns
    -------
    torch.nn.Module
        A :class:`snn.export.pytorch.SpikingPolicyModule`; ``module(obs, state)`` returns
        ``(action, state)``.

    Raises
    ------
    topokit.errors.ConstraintError
        PyTorch is not installed (the message names the ``export`` extra), a policy that is not a
        spiking one, or a policy given without ``theta``.

    Examples
    --------
    >>> import numpy as np, torch
    >>> from snn import SNNPolicy
    >>> from snn.export import to_torch
    >>> from topokit.examples import small_layered
    >>> policy = SNNPolicy.from_graph(small_layered(), obs_dim=2, act_dim=1)
    >>> theta = policy.init_params(seed=0)
    >>> module = to_torch(policy, theta)
    >>> obs = np.array([[0.3, -0.2]])
    >>> action, state = module(torch.from_numpy(obs))
    >>> expected = policy.controller(theta[None]).act(obs)
    >>> bool(np.abs(action.detach().numpy() - expected).max() < 1e-6)
    True
    """
    require("torch")
    from snn.export.pytorch import SpikingPolicyModule

    return SpikingPolicyModule.from_policy(trained, theta, obs_mean, obs_std, action_bounds=action_bounds,
                                           exact=exact, surrogate_slope=surrogate_slope)


def to_nir(trained, path=None, *, theta=None, obs_mean=None, obs_std=None, dt: float = 1e-4, seed: int = 0):
    """Export a trained spiking policy as a NIR graph, written to ``path`` (HDF5, ``nir.write``) if given.

    Sensory and motor neurons become NIR ``LIF`` nodes, leaky-integrator hidden neurons ``LI``
    nodes, the synapses ``Linear`` maps and the observation current an ``Affine`` on the raw
    observation. Our semi-implicit step ``V <- (c V + b + sum C x + I) / (c + L)`` (``c = cm * unfolds``)
    is NIR's ``tau dv/dt = (v_leak - v) + R I`` under forward Euler at step ``dt`` with
    ``tau = dt (c + L) / L``, ``R = tau / dt``, ``v_leak = 0`` and ``I = (b + sum C x + I_obs) / (c + L)``.
    Exact for :data:`snn.policies.LIF_CURRENT` (current synapses, all neurons LIF). NIR has no
    conductance or sigmoid primitive: there is **no exact export of the conductance network**
    (Eq. 5); its synapses are linearised around the trained network's operating point (mean
    potentials and spike rates, seeded). The tanh readout is no NIR node: it travels in the graph's
    ``metadata``. :mod:`snn.export.nir` gives the derivation.

    Parameters
    ----------
    trained : object or snn.SNNPolicy
        A trained policy with ``policy``, ``theta``, ``obs_mean`` and ``obs_std`` (what
        ``snn.load_policy`` returns), or the policy itself with ``theta``.
    path : str or os.PathLike, optional
        The ``.nir`` file to write.
    theta : array_like, optional
        ``(P,)`` parameters, when ``trained`` is a policy.
    obs_mean, obs_std : array_like, optional
        The observation normaliser (default: that of ``trained``, else 0 and 1).
    dt : float, default 1e-4
        NIR time of one unfold, in seconds (snnTorch's NIR import simulates at 1e-4).
    seed : int, default 0
        Seed of the operating-point probe (linearised export only).

    Returns
    -------
    nir.NIRGraph
        The graph.

    Raises
    ------
    topokit.errors.ConstraintError
        nir, nirtorch, snnTorch or torch missing (the message names the ``export`` extra), a policy
        that is not spiking (an MLP or LSTM baseline: the message says what NIR can hold), or a
        policy given without ``theta``.

    Examples
    --------
    >>> import numpy as np
    >>> from snn import SNNPolicy
    >>> from snn.export import to_nir
    >>> from snn.policies import LIF_CURRENT
    >>> from topokit.examples import small_layered
    >>> policy = SNNPolicy.from_graph(small_layered(), obs_dim=2, act_dim=1, **LIF_CURRENT)
    >>> graph = to_nir(policy, theta=policy.init_params(seed=0))
    >>> sorted(graph.nodes), bool(graph.metadata["exact"])
    (['encoder', 'input', 'lif', 'lif_to_lif', 'output'], True)
    >>> round(float(graph.nodes["lif"].tau[0]), 9)   # dt (cm unfolds + gleak) / gleak = 1e-4 (0.5 * 6 + 1) / 1
    0.0004
    """
    require(*NIR_MODULES)
    from snn.export.nir import to_nir_graph

    graph = to_nir_graph(trained, theta=theta, obs_mean=obs_mean, obs_std=obs_std, dt=dt, seed=seed)
    if path is not None:
        import nir

        nir.write(path, graph)
    return graph


def nir_fidelity(trained, episodes: int = 10, *, task=None, max_steps=None, seed: int = 0, path=None):
    """Run the NIR export of a trained policy in snnTorch beside our kernel on the same episodes.

    Open loop, snnTorch gets our kernel's observation sequence and the action RMSE and largest
    difference are measured; closed loop, snnTorch acts on its own and the episode rewards are
    compared (same reset seeds: the training evaluation's, :func:`snn.play`). The graph is written
    to ``path`` and read back (``type_check=True``) when ``path`` is given.

    Parameters
    ----------
    trained : object
        A trained spiking policy with ``policy``, ``theta``, ``obs_mean``, ``obs_std``, ``task`` and
        ``seed`` (an :class:`snn.TrainedPolicy`).
    episodes : int, default 10
        Episodes.
    task : str, optional
        The task (default: ``trained.task``).
    max_steps : int, optional
        Episode limit (default: the task's).
    seed : int, default 0
        Seed of the operating-point probe, and the episodes' seed when ``trained`` has none.
    path : str or os.PathLike, optional
        Where to write the ``.nir`` file that snnTorch then reads.

    Returns
    -------
    snn.export.nir.NIRFidelity
        Action RMSE and largest difference, the rewards of both and their mean difference.

    Raises
    ------
    topokit.errors.ConstraintError
        The ``export`` extra missing, a policy that is not spiking, or fewer than one episode.
    """
    require(*NIR_MODULES)
    if int(episodes) < 1:
        raise ConstraintError(f"episodes must be 1 or more, got {episodes}")
    from snn.export.nir import fidelity

    return fidelity(trained, int(episodes), task=task, seed=seed, max_steps=max_steps, path=path)
