"""What every export reads off a trained spiking policy: the policy, its parameters and its normaliser."""

from __future__ import annotations

import numpy as np

from topokit.errors import ConstraintError

from snn.policies.spiking import SNNPolicy


def trained_parts(trained, theta, obs_mean, obs_std, *, exporter: str, refusal: str):
    """``(policy, theta (P,), obs_mean, obs_std)`` of an object with ``policy``, ``theta``,
    ``obs_mean``, ``obs_std`` (e.g. :class:`snn.TrainedPolicy`), or of a policy given with its
    parameters; the arguments given win, the normaliser defaults to 0 and 1.

    ``exporter`` names the calling function and ``refusal`` says why a non-spiking policy is refused,
    in our :class:`~topokit.errors.ConstraintError`; no ``theta`` is refused too."""
    policy = getattr(trained, "policy", trained)
    if not isinstance(policy, SNNPolicy):
        raise ConstraintError(f"{exporter} exports spiking policies (SNNPolicy), not a {type(policy).__name__}: "
                              f"{refusal}")
    if policy is not trained:
        theta = trained.theta if theta is None else theta
        obs_mean = getattr(trained, "obs_mean", None) if obs_mean is None else obs_mean
        obs_std = getattr(trained, "obs_std", None) if obs_std is None else obs_std
    if theta is None:
        raise ConstraintError(f"{exporter} needs the policy's parameters: {exporter}(policy, theta=theta, "
                              "obs_mean=..., obs_std=...)")
    obs_mean = np.zeros(policy.obs_dim) if obs_mean is None else np.asarray(obs_mean, np.float64)
    obs_std = np.ones(policy.obs_dim) if obs_std is None else np.asarray(obs_std, np.float64)
    return policy, np.asarray(theta, np.float64).reshape(-1), obs_mean, obs_std
