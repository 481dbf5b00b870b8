"""Trained spiking policies leave the toolkit: :func:`to_torch` rebuilds one as a ``torch.nn.Module``
that acts as our simulator does, step for step (:mod:`snn.export.pytorch`).

Needs the optional extra ``brain-topokit[export]`` (PyTorch; CPU torch suffices); importing this
package does not import torch.
"""

from __future__ import annotations

import importlib.util

from topokit.errors import ConstraintError

EXTRA = "pip install 'brain-topokit[export]' (CPU torch suffices)"

__all__ = ["to_torch"]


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
