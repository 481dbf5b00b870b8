"""gymnasium's MuJoCo tasks stepped through ``mujoco.mj_step`` on each environment's own ``MjData``, with
observations, rewards and terminations computed for the whole batch with numpy, bit-identical to
gymnasium's ``env.step`` (tested: tests/snn/test_envbatch.py, tests/snn/test_envbatch_humanoid.py).
That skips gymnasium's per-step Python (action checks, property lookups, info dicts, ``np.concatenate``
of copies). HalfCheetah's observation and reward read only qpos/qvel, so it also skips
``mj_rnePostConstraint`` (it only fills force outputs, ``cacc``/``cfrc_*``, that ``mj_step`` never
reads): measured on 64 HalfCheetah-v5 environments round robin, about 40 -> 30 us per env step (a bare
``mj_step`` loop: 29). The Humanoid tasks observe ``cinert``, ``cvel``, ``qfrc_actuator`` and
``cfrc_ext`` and pay for contact forces, so they call ``mj_rnePostConstraint`` once after the
``frame_skip`` substeps, exactly where gymnasium's ``do_simulation`` does. Resets always go through
gymnasium's ``env.reset(seed=...)``, so reset noise and the reset observation are gymnasium's own.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from snn.envbatch.base import EnvBatch


def _flat(array) -> np.ndarray:
    """A 1-D view of a C-contiguous ``array`` (never a copy: it must follow MjData as it changes)."""
    view = array.view()
    view.shape = (array.size,)
    return view


@dataclass(frozen=True)
class ForwardRunOutcome:
    """Observation and reward of a forward-running task (gymnasium's HalfCheetah): obs = (qpos[skip:],
    qvel) concatenated, reward = forward_weight * dx/dt - ctrl_weight * sum(action^2); it never ends.
    Parameters are read from the env instance, so make kwargs are respected."""

    skip: int
    forward_weight: float
    ctrl_weight: float
    dt: float
    rne = False  # the observation and reward read only qpos/qvel: no mj_rnePostConstraint
    contact = False
    memo = False  # qpos[0] is as cheap to read again

    @classmethod
    def of(cls, env) -> ForwardRunOutcome:
        return cls(int(env._exclude_current_positions_from_observation), env._forward_reward_weight,
                   env._ctrl_cost_weight, env.dt)

    def parts(self, env) -> tuple:
        data = env.data
        return data.qpos[self.skip:], data.qvel

    def position(self, env):
        """The x whose rate is rewarded, as a zero-argument function read before and after each step."""
        qpos = env.data.qpos
        return lambda: qpos[0]

    def __call__(self, x_before, x_after, obs, actions, cfrc):
        x_velocity = (x_after - x_before) / self.dt
        rewards = self.forward_weight * x_velocity - self.ctrl_weight * np.sum(np.square(actions), axis=1)
        return obs, rewards, np.zeros(len(obs), bool)


def _humanoid_parts(env, skip: int) -> tuple:
    """Views of what gymnasium's Humanoid/HumanoidStandup ``_get_obs`` concatenates: qpos[skip:], qvel,
    cinert, cvel, qfrc_actuator, cfrc_ext; v4 takes each whole, v5 drops the world body (row 0) and
    the free joint's 6 actuator forces and honours its ``include_*_in_observation`` flags (``is True``
    as gymnasium tests them)."""
    data = env.data
    parts = [data.qpos[skip:], data.qvel]
    v5 = hasattr(env, "_include_cinert_in_observation")
    for name, first in (("cinert", 1), ("cvel", 1), ("qfrc_actuator", 6), ("cfrc_ext", 1)):
        if not v5:
            parts.append(_flat(getattr(data, name)))
        elif getattr(env, f"_include_{name}_in_observation") is True:
            parts.append(_flat(getattr(data, name)[first:]))
    return tuple(parts)


@dataclass(frozen=True)
class WalkOutcome:
    """gymnasium's Humanoid-v4/-v5: reward = (forward_weight * dx_com/dt + healthy) - ctrl_cost (v4)
    or - (ctrl_cost + clip(contact_weight * sum(cfrc_ext^2))) (v5), x_com the mass-weighted mean of
    ``xipos`` (gymnasium's ``mass_center``), ctrl_cost = ctrl_weight * sum(ctrl^2); healthy = healthy_reward
    while z_min < qpos[2] < z_max (v4: always, when unhealthy ends the episode); terminated when
    unhealthy if ``terminate_when_unhealthy``. Same operations in the same order as gymnasium."""

    skip: int
    forward_weight: float
    ctrl_weight: float
    healthy_reward: float
    terminate: bool
    z_range: tuple
    dt: float
    mass_sum: float
    v4: bool
    contact_weight: float = 0.0
    contact_range: tuple = (-np.inf, np.inf)
    rne = True  # cfrc_ext (and cinert, cvel, qfrc_actuator) as gymnasium's do_simulation leaves them
    memo = True

    @property
    def contact(self) -> bool:
        return not self.v4

    @classmethod
    def of(cls, env) -> WalkOutcome:
        v4 = not hasattr(env, "_contact_cost_weight")
        return cls(2 * int(env._exclude_current_positions_from_observation), env._forward_reward_weight,
                   env._ctrl_cost_weight, env._healthy_reward, bool(env._terminate_when_unhealthy),
                   tuple(env._healthy_z_range), env.dt, env.model.body_mass.sum(), v4,
                   *(() if v4 else (env._contact_cost_weight, tuple(env._contact_cost_range))))

    def parts(self, env) -> tuple:
        return _humanoid_parts(env, self.skip)

    def position(self, env):
        """Numerator of gymnasium's ``mass_center`` x, computed by the same einsum on this env's arrays."""
        einsum, mass, xipos = np.einsum, env.model.body_mass, env.data.xipos
        return lambda: einsum("b,bj->j", mass, xipos)[0]

    def __call__(self, x_before, x_after, obs, actions, cfrc):
        ctrl = np.asarray(actions, np.float64)  # what data.ctrl holds: gymnasium's costs read data.ctrl
        x_velocity = (x_after / self.mass_sum - x_before / self.mass_sum) / self.dt
        z = obs[:, 2 - self.skip]
        min_z, max_z = self.z_range
        healthy = (min_z < z) & (z < max_z)
        paid = (healthy | self.terminate) if self.v4 else healthy
        rewards = self.forward_weight * x_velocity + paid.astype(np.float64) * self.healthy_reward
        ctrl_cost = self.ctrl_weight * np.sum(np.square(ctrl), axis=1)
        if self.v4:
            rewards = rewards - ctrl_cost
        else:
            contact_cost = np.clip(self.contact_weight * np.sum(np.square(cfrc), axis=1), *self.contact_range)
            rewards = rewards - (ctrl_cost + contact_cost)
        terminated = ~healthy if self.terminate else np.zeros(len(obs), bool)
        return obs, rewards, terminated


@dataclass(frozen=True)
class StandupOutcome:
    """gymnasium's HumanoidStandup-v4/-v5: reward = qpos[2] / timestep - ctrl_weight * sum(ctrl^2)
    - min(impact_weight * sum(cfrc_ext^2), 10) + 1 (v5: its weights and ``np.clip`` range; like
    gymnasium, ``uph_cost_weight`` is not applied); it never ends."""

    skip: int
    timestep: float
    ctrl_weight: float
    impact_weight: float
    impact_range: tuple | None  # None: v4's Python min(cost, 10)
    rne = True
    contact = True
    memo = False

    @classmethod
    def of(cls, env) -> StandupOutcome:
        if not hasattr(env, "_impact_cost_weight"):
            return cls(2, env.model.opt.timestep, 0.1, 0.5e-6, None)
        return cls(2 * int(env._exclude_current_positions_from_observation), env.model.opt.timestep,
                   env._ctrl_cost_weight, env._impact_cost_weight, tuple(env._impact_cost_range))

    def parts(self, env) -> tuple:
        return _humanoid_parts(env, self.skip)

    def position(self, env):
        return None

    def __call__(self, x_before, x_after, obs, actions, cfrc):
        ctrl = np.asarray(actions, np.float64)
        uph_cost = (obs[:, 2 - self.skip] - 0) / self.timestep
        quad_ctrl_cost = self.ctrl_weight * np.sum(np.square(ctrl), axis=1)
        quad_impact_cost = self.impact_weight * np.sum(np.square(cfrc), axis=1)
        if self.impact_range is None:
            quad_impact_cost = np.where(10 < quad_impact_cost, 10.0, quad_impact_cost)  # min(cost, 10)
        else:
            quad_impact_cost = np.clip(quad_impact_cost, *self.impact_range)
        rewards = uph_cost - quad_ctrl_cost - quad_impact_cost + 1
        return obs, rewards, np.zeros(len(obs), bool)


def _direct_tasks() -> dict:
    """Unwrapped env class -> builder of its outcome; add Hopper/Walker-like tasks here."""
    from gymnasium.envs.mujoco import (
        half_cheetah_v4,
        half_cheetah_v5,
        humanoid_v4,
        humanoid_v5,
        humanoidstandup_v4,
        humanoidstandup_v5,
    )

    return {half_cheetah_v5.HalfCheetahEnv: ForwardRunOutcome.of, half_cheetah_v4.HalfCheetahEnv: ForwardRunOutcome.of,
            humanoid_v5.HumanoidEnv: WalkOutcome.of, humanoid_v4.HumanoidEnv: WalkOutcome.of,
            humanoidstandup_v5.HumanoidStandupEnv: StandupOutcome.of,
            humanoidstandup_v4.HumanoidStandupEnv: StandupOutcome.of}


class MujocoEnvBatch(EnvBatch):
    """Steps ``mujoco.mj_step(model, data, nstep=frame_skip)`` on each env's own MjData, then (where the
    observation or reward reads force outputs: Humanoid, HumanoidStandup) ``mujoco.mj_rnePostConstraint``
    once, as gymnasium's ``do_simulation`` does; copies the observation from numpy views of MjData made
    once per env, and computes all rewards and terminations at once, bit-identical to gymnasium's
    ``env.step``. ``make`` must give an unwrapped env of a supported class."""

    def __init__(self, make, first=None):
        import mujoco

        self._mj_step, self._mj_rne = mujoco.mj_step, mujoco.mj_rnePostConstraint
        self._sims = []
        self._outcome = None
        super().__init__(make, first)

    def _add(self, env):
        if self._outcome is None:
            self._outcome = _direct_tasks()[type(env)](env)
            self._frame_skip = env.frame_skip
            self._nbody = env.model.nbody
        super()._add(env)
        out, data = self._outcome, env.data
        # memo (Humanoid): [data.time, x] after this batch last stepped the env. The next step's x before
        # is that x (the same MjData, untouched in between) unless the env was reset meanwhile (time -> 0):
        # it saves the second mass-centre einsum a step
        self._sims.append((env.model, data, data.ctrl, out.parts(env), out.position(env),
                           _flat(data.cfrc_ext) if out.contact else None, [None, 0.0] if out.memo else None))

    def step(self, rows, actions):
        frame_skip, mj_step, out = self._frame_skip, self._mj_step, self._outcome
        mj_rne = self._mj_rne if out.rne else None
        k = len(rows)
        obs = np.empty((k,) + self.observation_space.shape)
        x_before, x_after = np.zeros(k), np.zeros(k)
        cfrc = np.empty((k, 6 * self._nbody)) if out.contact else None
        concatenate = np.concatenate
        for j, i in enumerate(rows):
            model, data, data_ctrl, parts, position, cfrc_ext, memo = self._sims[i]
            if position is not None:
                x_before[j] = memo[1] if memo is not None and memo[0] == data.time else position()
            data_ctrl[:] = actions[j]
            mj_step(model, data, nstep=frame_skip)
            if mj_rne is not None:
                mj_rne(model, data)
            concatenate(parts, out=obs[j])
            if position is not None:
                x_after[j] = x = position()
                if memo is not None:
                    memo[0], memo[1] = data.time, x
            if cfrc_ext is not None:
                cfrc[j] = cfrc_ext
        return out(x_before, x_after, obs, actions, cfrc)

    def close(self):
        super().close()
        self._sims = []
