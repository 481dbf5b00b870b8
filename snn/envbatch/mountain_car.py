"""gymnasium's MountainCarContinuous-v0 stepped for a whole batch in one compiled call, bit-identical
to its ``env.step`` (tested: tests/snn/test_envbatch_mountain_car.py).

The dynamics (Moore 1990; gymnasium's ``Continuous_MountainCarEnv``), per environment step:

    force = min(max(a, -1), 1)
    v <- clip(v + 0.0015 force - 0.0025 cos(3 p), -0.07, 0.07)
    p <- clip(p + v, -1.2, 0.6);  v <- 0 if p = -1.2 and v < 0
    done = p >= 0.45 and v >= goal_velocity;  reward = 100 done - 0.1 a^2

gymnasium computes them with numpy scalars, so each operation's precision follows numpy's promotion
rules (NEP 50): the state is float64 after ``reset`` and float32 after a step; ``3 * p`` is taken in
the state's precision; a float32 velocity plus a Python float (the clipped force's bound) is float32
arithmetic, plus a float64 (an unclipped force) float64; a comparison of a float32 with a Python float
is made in float32; a clipped value is a Python float again. The kernel tracks that precision per
value, so every bit is gymnasium's. The state stays in each environment's ``env.state`` (read before
and written after each step), so the envs remain usable on their own (``reset``, ``render``).
"""

from __future__ import annotations

import math

import numba
import numpy as np

from snn.envbatch.base import EnvBatch

_F64, _F32, _PY = 0, 1, 2   # what a value is in gymnasium: np.float64, np.float32, a Python float


@numba.njit(cache=True, inline="always")
def _as(x, kind, c):
    """``(x, c)`` as numpy compares them: in float32 when ``x`` is a float32 and ``c`` a Python float."""
    if kind == _F32:
        return np.float64(np.float32(x)), np.float64(np.float32(c))
    return x, c


@numba.njit(cache=True, inline="always")
def _add(x, xk, y, yk):
    """``x + y`` as numpy promotes it: a float32 with a float32 or a Python float stays float32, else float64."""
    if xk == _F32 and yk != _F64:
        return np.float64(np.float32(np.float32(x) + np.float32(y))), _F32
    return x + y, _F64


@numba.njit(cache=True, inline="always")
def _clip(x, kind, low, high):
    """gymnasium's ``if x > high: x = high`` then ``if x < low: x = low``, compared as numpy does; a
    bound taken is a Python float."""
    a, h = _as(x, kind, high)
    if a > h:
        x, kind = high, _PY
    a, lo = _as(x, kind, low)
    if a < lo:
        x, kind = low, _PY
    return x, kind


@numba.njit(cache=True)
def _steps(states, wide, actions, goal_velocity, two, obs, rewards, ended):
    """One step of each row: ``states`` (k, 2) position and velocity (exact values), ``wide`` whether a
    row's state is float64 (just reset); writes the float32 next states into ``obs`` (as float64).
    ``two`` = 2.0, given at run time so that the compiler keeps libm's ``pow(a, 2)`` (what gymnasium's
    ``math.pow`` calls), which differs from ``a * a`` in about 1 case in 1000."""
    for j in range(states.shape[0]):
        p, v, a = states[j, 0], states[j, 1], actions[j]
        pk = _F64 if wide[j] else _F32
        c = math.cos(3.0 * p) if pk == _F64 else math.cos(np.float64(np.float32(3.0) * np.float32(p)))
        fk = _PY if (a < -1.0 or a > 1.0) else _F64   # min/max returned the bound, a Python float
        force = -1.0 if a < -1.0 else 1.0 if a > 1.0 else a
        rhs = force * 0.0015 - 0.0025 * c
        v, vk = _add(v, pk, rhs, fk)   # the velocity has the state's precision
        v, vk = _clip(v, vk, -0.07, 0.07)
        p, pk = _add(p, pk, v, vk)
        p, pk = _clip(p, pk, -1.2, 0.6)
        x, lim = _as(p, pk, -1.2)
        if x == lim and v < 0.0:
            v, vk = 0.0, _PY
        x, lim = _as(p, pk, 0.45)
        y, goal = _as(v, vk, goal_velocity)
        ended[j] = done = x >= lim and y >= goal
        rewards[j] = (100.0 if done else 0.0) - math.pow(a, two) * 0.1
        obs[j, 0], obs[j, 1] = np.float32(p), np.float32(v)


class MountainCarBatch(EnvBatch):
    """gymnasium's ``Continuous_MountainCarEnv`` (unwrapped, any ``goal_velocity``), all rows in one
    compiled call, bit-identical to ``env.step`` for float64 actions (what a rollout passes).

    After its first step each env's ``env.state`` is a row of one float32 array that the batch updates
    in place (gymnasium assigns a new float32 array each step; the values are the same). A state the
    env got otherwise (``reset``, or set by hand) is read before the step."""

    def _add(self, env):
        super()._add(env)
        self._state = np.zeros((len(self.envs), 2), np.float32)   # a new buffer: every env is read again
        self._views = [None] * len(self.envs)

    def step(self, rows, actions):
        envs, views, k = self.envs, self._views, len(rows)
        states, wide = self._state[rows].astype(np.float64), np.zeros(k, bool)
        fresh = [j for j, i in enumerate(rows) if envs[i].state is not views[i]]
        for j in fresh:
            state = envs[rows[j]].state
            states[j], wide[j] = state, state.dtype != np.float32
        obs, rewards, ended = np.empty((k, 2)), np.empty(k), np.empty(k, bool)
        _steps(states, wide, np.asarray(actions, np.float64)[:, 0], float(envs[0].goal_velocity), 2.0,
               obs, rewards, ended)
        self._state[rows] = obs
        for j in fresh:
            i = rows[j]
            envs[i].state = views[i] = self._state[i]
        return obs, rewards, ended
