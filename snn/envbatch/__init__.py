"""B environments of one task stepped together: the stepping half of a lockstep rollout.

:func:`env_batch` picks the implementation: :class:`MujocoEnvBatch` (:mod:`snn.envbatch.mujoco`) for the
gymnasium MuJoCo tasks of :data:`snn.TASKS` (HalfCheetah-v5/-v4, Humanoid-v5/-v4, HumanoidStandup-v5/-v4,
unwrapped, any make kwargs), :class:`MountainCarBatch` (:mod:`snn.envbatch.mountain_car`) for
MountainCarContinuous-v0, both bit-identical to gymnasium's ``env.step``; :class:`GymEnvBatch`
(:mod:`snn.envbatch.base`) calls ``env.step`` on each environment (any gymnasium environment).
"""

from __future__ import annotations

from snn.envbatch.base import EnvBatch, GymEnvBatch
from snn.envbatch.mountain_car import MountainCarBatch
from snn.envbatch.mujoco import ForwardRunOutcome, MujocoEnvBatch, StandupOutcome, WalkOutcome

__all__ = ["EnvBatch", "GymEnvBatch", "MujocoEnvBatch", "MountainCarBatch", "ForwardRunOutcome", "WalkOutcome",
           "StandupOutcome", "env_batch"]


def env_batch(make) -> EnvBatch:
    """:class:`MujocoEnvBatch` when ``make()`` gives an unwrapped env of a supported MuJoCo class,
    :class:`MountainCarBatch` for an unwrapped MountainCarContinuous (a wrapper could
    change observations, rewards or episode ends, so wrapped envs keep ``env.step``), else
    :class:`GymEnvBatch`."""
    from gymnasium.envs.classic_control.continuous_mountain_car import Continuous_MountainCarEnv

    from snn.envbatch.mujoco import _direct_tasks

    first = make()
    if getattr(first, "unwrapped", None) is not first:
        return GymEnvBatch(make, first)
    if type(first) in _direct_tasks():
        return MujocoEnvBatch(make, first)
    if type(first) is Continuous_MountainCarEnv:
        return MountainCarBatch(make, first)
    return GymEnvBatch(make, first)
