"""Fake job runners for the study tests: synthetic TrainResults, no training."""

from __future__ import annotations

import zlib

import numpy as np

from snn.training import TrainResult


def fake_final(job) -> float:
    """A deterministic 'final reward' per job, known to the tests without running anything."""
    return float(zlib.crc32(f"{job.task}|{job.architecture}|{job.seed}".encode()) % 1000) / 10.0


def fake_result(job, grid) -> TrainResult:
    steps = np.arange(0, grid.protocol.steps + 1, grid.protocol.eval_every, dtype=np.int64)
    final = fake_final(job)
    curve = np.linspace(0.0, final, len(steps))
    return TrainResult(config={"task": job.task, "arch": job.architecture, "seed": job.seed}, eval_steps=steps,
                       eval_mean=curve, eval_std=np.ones(len(steps)), train_steps=int(steps[-1]), iterations=len(steps),
                       wall_s=0.01, nan_episodes=0, theta=np.zeros(5), obs_mean=np.zeros(2), obs_std=np.ones(2))


def fake_runner(job, grid, cache_dir, *, workers=1, progress=False) -> TrainResult:
    return fake_result(job, grid)


def failing_mlp_runner(job, grid, cache_dir, *, workers=1, progress=False) -> TrainResult:
    if job.architecture == "MLP-ARS":
        raise RuntimeError("simulated failure of an MLP job")
    return fake_result(job, grid)
