"""Fake job runners for the study tests: synthetic TrainResults, no training."""

from __future__ import annotations

import zlib
from functools import cache

import numpy as np

from snn.training import TrainResult


def fake_final(job) -> float:
    """A deterministic 'final reward' per job, known to the tests without running anything."""
    return float(zlib.crc32(f"{job.task}|{job.architecture}|{job.seed}".encode()) % 1000) / 10.0


@cache
def _job_shape(grid, task: str, architecture: str) -> tuple[dict, int, int]:
    """The configurations of the cell's jobs (by seed), its policy's parameter count and observation size
    (the policy the study builds for the cell: ``_study_entry``, as the report's efficiency count does)."""
    from brain_topokit.study.efficiency import _study_entry
    from brain_topokit.study.run import score_arguments
    from snn.scoring import configurations

    configs = configurations(**score_arguments(grid, task, architecture, list(grid.seeds)))
    policy = _study_entry(grid, task, architecture).policy
    return configs, (policy.n_params if policy is not None else 5), (policy.obs_dim if policy is not None else 2)


def fake_result(job, grid) -> TrainResult:
    """A result whose configuration is the one the job really has (so the report's configuration check
    keeps it), with a synthetic learning curve ending at :func:`fake_final`."""
    steps = np.arange(0, grid.protocol.steps + 1, grid.protocol.eval_every, dtype=np.int64)
    final = fake_final(job)
    curve = np.linspace(0.0, final, len(steps))
    configs, n_params, obs_dim = _job_shape(grid, job.task, job.architecture)
    return TrainResult(config=configs[job.architecture, job.seed], eval_steps=steps,
                       eval_mean=curve, eval_std=np.ones(len(steps)), train_steps=int(steps[-1]), iterations=len(steps),
                       wall_s=0.01, nan_episodes=0, theta=np.zeros(n_params), obs_mean=np.zeros(obs_dim),
                       obs_std=np.ones(obs_dim))


def fake_runner(job, grid, cache_dir, *, workers=1, progress=False) -> TrainResult:
    return fake_result(job, grid)


def failing_mlp_runner(job, grid, cache_dir, *, workers=1, progress=False) -> TrainResult:
    if job.architecture == "MLP-ARS":
        raise RuntimeError("simulated failure of an MLP job")
    return fake_result(job, grid)
