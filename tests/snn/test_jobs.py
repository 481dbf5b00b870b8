"""snn.jobs: whole training jobs in this process, in worker processes or as Ray tasks, with the same
results; failures as data; a Ray address that answers nothing is our error, at once."""

from __future__ import annotations

import numpy as np
import pytest

from topokit.errors import ConstraintError, UnknownNameError

from snn.evaluator import connect_ray
from snn.jobs import run_jobs
from snn.scoring import score
from snn.tasks import ARSConfig, Protocol

PROTOCOL = Protocol(steps=3000, eval_every=1500, eval_episodes=1)
ARS = ARSConfig(2, 1, 0.02, 0.3)


def _square(x):
    if x == 3:
        raise ValueError("three is not allowed")
    return x * x


@pytest.mark.parametrize("jobs", [1, 2])
def test_results_and_failures_come_back_by_index(jobs):
    out = {i: (r, e) for i, r, e in run_jobs(_square, [1, 2, 3, 4], jobs=jobs)}
    assert {i: r for i, (r, e) in out.items() if e is None} == {0: 1, 1: 4, 3: 16}
    assert out[2][0] is None and out[2][1].message == "ValueError: three is not allowed"
    assert "Traceback" in out[2][1].traceback


def test_bad_backend_and_counts():
    with pytest.raises(UnknownNameError, match="unknown job backend 'spark'"):
        list(run_jobs(_square, [1], backend="spark"))
    with pytest.raises(ConstraintError, match="jobs must be a whole number >= 1, got 0"):
        list(run_jobs(_square, [1], jobs=0))


def test_ray_jobs_give_the_process_backends_table(tmp_path, small_layered):
    ray = pytest.importorskip("ray")
    entries = {"small": small_layered, "linear": "linear"}
    kwargs = dict(seeds=2, protocol=PROTOCOL, ars=ARS, progress=False)
    local = score(entries, cache_dir=tmp_path / "local", jobs=2, **kwargs)
    try:
        on_ray = score(entries, cache_dir=tmp_path / "ray", backend="ray", **kwargs)
    finally:
        ray.shutdown()
    for a, b in zip(np.ravel(local.results), np.ravel(on_ray.results)):
        assert a.final_mean == b.final_mean and np.array_equal(a.theta, b.theta)
        assert np.array_equal(a.eval_mean, b.eval_mean)


def test_an_unreachable_ray_address_is_refused_at_once(monkeypatch):
    pytest.importorskip("ray")
    import socket

    with socket.socket() as s:  # a loopback port nobody listens on
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    monkeypatch.setenv("RAY_ADDRESS", f"127.0.0.1:{port}")
    with pytest.raises(ConstraintError, match=rf"no Ray cluster answers at RAY_ADDRESS='127.0.0.1:{port}'"):
        connect_ray()
