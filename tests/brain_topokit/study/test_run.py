"""run_study: failures recorded without stopping the study, resumption without redoing jobs, kill -9;
run_studies: several grids in one pool."""

from __future__ import annotations

import json
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

from topokit.errors import ConstraintError

from brain_topokit.study import run as run_module
from brain_topokit.study.grid import paper_grid
from brain_topokit.study.run import current_records, pending_line, record_path, records_line, run_studies, run_study
from tests.support import study_fakes
from tests.support.paths import ROOT
from tests.support.study_fakes import fake_final, fake_result, fake_runner

TINY = dict(seeds=2, steps=400, eval_every=200, eval_episodes=2, max_episode_steps=100,
            tasks=["MountainCarContinuous"])


def counting_runner(calls, fail=lambda job: False):
    def runner(job, grid, cache_dir, *, workers=1, progress=False):
        calls.append(job)
        if fail(job):
            raise RuntimeError(f"simulated MuJoCo error in {job.architecture}")
        return fake_result(job, grid)
    return runner


def all_json_files_parse(folder: Path) -> bool:
    for path in folder.rglob("*"):
        if path.is_file():
            assert ".tmp" not in path.name, f"temporary file left: {path}"
            if path.suffix == ".json":
                json.loads(path.read_text())
    return True


def test_failed_job_is_recorded_and_the_study_goes_on(tmp_path):
    grid = paper_grid(architectures=["NET-46", "NET-Rand", "MLP-ARS"], **TINY)
    calls = []
    fail = lambda job: job.architecture == "NET-Rand" and job.seed == 1  # noqa: E731
    run = run_study(grid, tmp_path, runner=counting_runner(calls, fail), progress=False)
    assert len(calls) == 6 and run.executed == 6
    assert [r.job for r in run.failed] == [j for j in grid.jobs() if fail(j)]
    bad = run.failed[0]
    assert bad.status == "failed" and "simulated MuJoCo error in NET-Rand" in bad.error and "RuntimeError" in bad.error
    assert "Traceback" in bad.traceback
    done = [r for r in run.records if r.status == "done"]
    assert len(done) == 5 and all(r.result.final_mean == pytest.approx(fake_final(r.job)) for r in done)
    saved = json.loads(record_path(tmp_path, grid, bad.job).read_text())["record"]
    assert saved["status"] == "failed" and saved["protocol"]["steps"] == 400

    # next run: finished jobs are not redone, the failed one is retried (and now succeeds)
    again = []
    run2 = run_study(grid, tmp_path, runner=counting_runner(again), progress=False)
    assert again == [bad.job] and not run2.failed
    # with nothing left, nothing runs
    third = []
    assert run_study(grid, tmp_path, runner=counting_runner(third), progress=False).executed == 0 and third == []


def test_failed_jobs_stay_failed_without_retry(tmp_path):
    grid = paper_grid(architectures=["MLP-ARS"], **TINY)
    run_study(grid, tmp_path, runner=counting_runner([], lambda job: True), progress=False)
    calls = []
    run = run_study(grid, tmp_path, runner=counting_runner(calls), progress=False, retry_failed=False)
    assert calls == [] and len(run.failed) == 2


def test_a_changed_budget_does_not_reuse_records(tmp_path):
    grid = paper_grid(architectures=["MLP-ARS"], **TINY)
    run_study(grid, tmp_path, runner=fake_runner, progress=False)
    calls = []
    run_study(grid.with_protocol(steps=600), tmp_path, runner=counting_runner(calls), progress=False)
    assert len(calls) == 2


def test_damaged_record_is_moved_aside_and_rerun(tmp_path):
    grid = paper_grid(architectures=["MLP-ARS"], **TINY)
    run_study(grid, tmp_path, runner=fake_runner, progress=False)
    path = record_path(tmp_path, grid, grid.jobs()[0])
    path.write_text(path.read_text()[:50])  # truncated
    calls = []
    run = run_study(grid, tmp_path, runner=counting_runner(calls), progress=False)
    assert calls == [grid.jobs()[0]] and not run.failed
    assert path.with_name(path.name + ".corrupt").exists()


def test_committed_records_are_read_back_and_another_algorithm_versions_are_rerun(tmp_path, monkeypatch):
    """A records folder copied to another machine (a fresh clone) counts as finished; a record made by
    another algorithm version is moved aside as stale and its job runs again, the rest go on."""
    import shutil

    from topokit.files import read_checked_json, write_checked_json

    grid = paper_grid(architectures=["MLP-ARS"], **TINY)
    run_study(grid, tmp_path / "a", runner=fake_runner, progress=False)
    shutil.copytree(tmp_path / "a" / "jobs", tmp_path / "b" / "jobs")  # only the records travel, no cache
    stale = record_path(tmp_path / "b", grid, grid.jobs()[1])
    data = read_checked_json(stale)
    write_checked_json(stale, {**data, "algorithm_version": run_module.ALGORITHM_VERSION - 1})
    calls = []
    with pytest.warns(UserWarning, match="made by algorithm version .* moved to .*stale"):
        run = run_study(grid, tmp_path / "b", runner=counting_runner(calls), progress=False)
    assert calls == [grid.jobs()[1]] and not run.failed and len(run.records) == 2
    assert stale.with_name(stale.name + ".stale").exists()


def test_a_large_policys_parameters_stay_out_of_its_record(tmp_path):
    """A policy of more than RECORD_MAX_PARAMS numbers (the SB3 networks) is recorded by its count only,
    so the committed record stays small; it reads back as done, and the report counts its parameters."""
    import dataclasses

    from brain_topokit.study.report import collect, table1
    from brain_topokit.study.run import RECORD_MAX_PARAMS

    def runner(job, grid, cache_dir, *, workers=1, progress=False):
        size = RECORD_MAX_PARAMS + 1 if job.architecture == "MLP-PPO" else RECORD_MAX_PARAMS
        return dataclasses.replace(fake_result(job, grid), theta=np.full(size, 0.123456789))

    grid = paper_grid(architectures=["MLP-PPO", "MLP-ARS"], **{**TINY, "seeds": 1})
    run_study(grid, tmp_path, runner=runner, progress=False)
    big, small = (json.loads(record_path(tmp_path, grid, job).read_text())["record"] for job in grid.jobs())
    assert big["result"]["theta"] is None and big["n_params"] == RECORD_MAX_PARAMS + 1
    assert len(small["result"]["theta"]) == small["n_params"] == RECORD_MAX_PARAMS
    assert record_path(tmp_path, grid, grid.jobs()[0]).stat().st_size < 10_000
    calls = []
    again = run_study(grid, tmp_path, runner=counting_runner(calls), progress=False)
    assert calls == [] and [r.status for r in again.records] == ["done", "done"]
    assert again.records[0].result.theta.size == 0 and again.records[0].n_params == RECORD_MAX_PARAMS + 1
    frame = table1(collect(grid, tmp_path)).set_index("architecture")
    assert frame.loc["MLP-PPO", "n_params"] == RECORD_MAX_PARAMS + 1
    assert frame.loc["MLP-ARS", "n_params"] == RECORD_MAX_PARAMS


def test_killed_study_resumes_without_redoing_finished_jobs(tmp_path):
    log = tmp_path / "executions.log"
    script = tmp_path / "study_script.py"
    script.write_text(textwrap.dedent(f"""
        import os, signal, sys
        sys.path.insert(0, {str(ROOT)!r})
        from brain_topokit.study.grid import paper_grid
        from brain_topokit.study.run import run_study
        from tests.support.study_fakes import fake_result

        def runner(job, grid, cache_dir, *, workers=1, progress=False):
            with open({str(log)!r}, "a") as fh:
                fh.write(job.label + "\\n")
            if job.architecture == "MLP-ARS" and job.seed == 0:
                os.kill(os.getpid(), signal.SIGKILL)  # kill -9 in the middle of the study
            return fake_result(job, grid)

        grid = paper_grid(architectures=["NET-46", "NET-Rand", "MLP-ARS"], **{TINY!r})
        run_study(grid, {str(tmp_path / "out")!r}, runner=runner, progress=False)
    """))
    proc = subprocess.run([sys.executable, str(script)], capture_output=True, timeout=120)
    assert proc.returncode == -9
    grid = paper_grid(architectures=["NET-46", "NET-Rand", "MLP-ARS"], **TINY)
    first = log.read_text().splitlines()
    assert first == [j.label for j in grid.jobs()[:3]]  # killed during the third job
    assert all_json_files_parse(tmp_path / "out")
    calls = []
    run = run_study(grid, tmp_path / "out", runner=counting_runner(calls), progress=False)
    assert [j.label for j in calls] == [j.label for j in grid.jobs()[2:]]  # the two finished jobs are not redone
    assert len(run.records) == 6 and not run.failed
    assert all_json_files_parse(tmp_path / "out")


def test_parallel_jobs_match_serial(tmp_path):
    grid = paper_grid(architectures=["NET-46", "MLP-ARS"], **TINY)
    serial = run_study(grid, tmp_path / "a", runner=fake_runner, progress=False)
    parallel = run_study(grid, tmp_path / "b", runner=fake_runner, progress=False, jobs=2)
    assert [r.job for r in parallel.records] == [r.job for r in serial.records]
    assert np.allclose([r.result.final_mean for r in parallel.records], [r.result.final_mean for r in serial.records])


def test_several_grids_share_one_pool_each_with_its_own_records(tmp_path):
    a = paper_grid(architectures=["NET-46"], **TINY)
    b = a.with_protocol(steps=600)
    calls = []
    runs = run_studies([a, b], tmp_path / "x", runner=counting_runner(calls), progress=False)
    assert len(calls) == 4 and [r.executed for r in runs] == [2, 2]
    for grid, run in zip((a, b), runs):
        assert tuple(r.job for r in run.records) == grid.jobs()
        for job in grid.jobs():
            stored = json.loads(record_path(tmp_path / "x", grid, job).read_text())["record"]
            assert stored["protocol"]["steps"] == grid.protocol.steps
    assert runs[1].records[0].result.train_steps == 600
    again = []
    assert [r.executed for r in run_studies([b, a], tmp_path / "x", runner=counting_runner(again), progress=False)] == [0, 0]
    assert again == []
    alone = run_study(b, tmp_path / "y", runner=fake_runner, progress=False)
    pooled = run_studies([a, b], tmp_path / "z", runner=fake_runner, progress=False, jobs=2)[1]
    assert [r.result.final_mean for r in pooled.records] == [r.result.final_mean for r in alone.records]
    with pytest.raises(ConstraintError, match="repeats a grid"):
        run_studies([a, b, a], tmp_path / "w", runner=fake_runner, progress=False)


def test_records_read_once_serve_the_plan_line_and_the_run(tmp_path, monkeypatch):
    """`study paper` reads the records once (hashing every job's configuration is seconds on the full
    grid): given them, pending_line and run_study do not read again, and run what they say."""
    grid = paper_grid(architectures=["NET-46", "MLP-ARS"], **TINY)
    run_study(grid, tmp_path, runner=counting_runner([], lambda job: job.architecture == "MLP-ARS"), progress=False)
    records = current_records(grid, tmp_path, check_configuration=False)

    def no_second_read(*args, **kwargs):
        raise AssertionError("the records were read again")

    monkeypatch.setattr(run_module, "current_records", no_second_read)
    assert pending_line(grid, tmp_path, records).startswith("4 jobs, 2 with a current record in --out")
    calls = []
    run = run_study(grid, tmp_path, runner=counting_runner(calls), progress=False, records=records)
    assert sorted(j.seed for j in calls) == [0, 1] and {j.architecture for j in calls} == {"MLP-ARS"}
    assert run.executed == 2 and not run.failed
    with pytest.raises(ConstraintError, match="records gives 1 grids' records for 2 grids"):
        run_studies([grid, grid.with_protocol(steps=600)], tmp_path, runner=fake_runner, records=[records])


@pytest.mark.parametrize("args, kwargs, expected", [
    ((3, 0, 5, 1.3, "basis"), {}, "3 with a current record in --out; the other 5 take about 1.3 core-hours (basis)"),
    ((3, 2, 5, 1.0, "b"), {"unestimated": 1},
     "3 with a current record in --out (2 more trained under an older configuration: set aside and trained again); "
     "4 of the other 5 take about 1.0 core-hours (b); 1 in cells with no record in --out (not estimated)"),
    ((0, 0, 4, None, "b"), {"unestimated": 4}, "0 with a current record in --out; 4 in cells with no record in --out "
     "(not estimated)"),
    ((6, 0, 0, None, "b"), {}, "6 with a current record in --out"),
    ((1, 0, 2, None, "b"), {}, "1 with a current record in --out"),   # no estimate to give
])
def test_the_start_line_of_study_paper_and_variance(args, kwargs, expected):
    assert records_line(*args, **kwargs) == expected


def test_real_tiny_grid_trains_and_resumes_from_the_score_cache(tmp_path):
    # 2 architectures x MountainCarContinuous x 2 seeds x 400 steps (100-step episodes), real ARS training
    grid = paper_grid(architectures=["NET-46", "MLP-ARS"], **TINY)
    run = run_study(grid, tmp_path, progress=False)
    assert not run.failed and len(run.records) == 4
    for rec in run.records:
        assert rec.result.train_steps >= 400 and np.isfinite(rec.result.final_mean)
        assert rec.result.eval_steps[0] == 0
    mlp = next(r for r in run.records if r.job.architecture == "MLP-ARS").result
    net = next(r for r in run.records if r.job.architecture == "NET-46").result
    assert abs(len(mlp.theta) - len(net.theta)) < 0.05 * len(net.theta)  # MLP sized to NET-46's parameters
    cached = {p: p.stat().st_mtime_ns for p in (tmp_path / "cache").glob("*.json")}
    assert len(cached) == 4
    # the job records are the study's index; with them gone, snn.score's cache answers without retraining
    for rec in run.records:
        record_path(tmp_path, grid, rec.job).unlink()
    again = run_study(grid, tmp_path, progress=False)
    assert [r.result.final_mean for r in again.records] == [r.result.final_mean for r in run.records]
    assert {p: p.stat().st_mtime_ns for p in (tmp_path / "cache").glob("*.json")} == cached


def test_committed_records_are_never_retrained_but_a_changed_default_is(tmp_path, monkeypatch):
    """Records copied without the cache (a commit on another machine) are read back as finished when the
    job's configuration is unchanged; after a default changes, the job's record is stale and it reruns."""
    import shutil
    from dataclasses import replace

    from snn.tasks import get_task

    grid = paper_grid(architectures=["NET-46"], **TINY)
    run_study(grid, tmp_path / "a", progress=False)
    shutil.copytree(tmp_path / "a" / "jobs", tmp_path / "b" / "jobs")
    again = run_study(grid, tmp_path / "b", progress=False)
    assert again.executed == 0 and not list((tmp_path / "b").glob("cache/*.json"))  # nothing trained, nothing cached
    task = get_task("MountainCarContinuous-v0")
    changed = replace(task.ars_for("snn"), step_size=task.ars_for("snn").step_size * 2)
    monkeypatch.setattr(type(task), "ars_for", lambda self, family: changed)
    with pytest.warns(UserWarning, match="another configuration"):
        rerun = run_study(grid, tmp_path / "b", progress=False)
    assert rerun.executed == 2 and all(r.result.config["ars"]["step_size"] == changed.step_size for r in rerun.records)


def test_a_record_whose_hash_does_not_match_its_content_is_refused(tmp_path):
    from brain_topokit.study.run import read_job_record, write_job_record

    grid = paper_grid(architectures=["NET-46"], **TINY)
    run_study(grid, tmp_path, runner=fake_runner, progress=False)
    path = record_path(tmp_path, grid, grid.jobs()[0])
    data = json.loads(path.read_text())["record"]
    data["result"]["config"]["seed"] = 99  # content edited, the stored configuration hash left as it was
    write_job_record(path, data)  # a valid checksum: only the configuration hash can tell
    with pytest.warns(UserWarning, match="configuration hash"):
        assert read_job_record(path) is None
    assert path.with_name(path.name + ".corrupt").exists() and not path.exists()


def test_ray_backend_runs_jobs_and_records_failures(tmp_path):
    ray = pytest.importorskip("ray")
    from ray import cloudpickle

    cloudpickle.register_pickle_by_value(study_fakes)  # Ray workers need not find the tests folder
    grid = paper_grid(architectures=["NET-46", "MLP-ARS"], **TINY)
    try:
        run = run_study(grid, tmp_path, backend="ray", runner=study_fakes.failing_mlp_runner, progress=False)
    finally:
        ray.shutdown()
    assert [r.job for r in run.records] == list(grid.jobs())
    assert {r.job.architecture for r in run.failed} == {"MLP-ARS"} and "simulated" in run.failed[0].error
    done = [r for r in run.records if r.status == "done"]
    assert [r.result.final_mean for r in done] == pytest.approx([fake_final(r.job) for r in done])


def test_a_record_of_another_configuration_is_set_aside_and_rerun(tmp_path, monkeypatch):
    """With the default runner, a done record trained before a default changed (another configuration
    hash) is moved aside as ``*.stale`` and its job trains again; one of the same configuration is kept."""
    from dataclasses import replace

    from snn import tasks

    grid = paper_grid(architectures=["Linear-ARS"], **{**TINY, "steps": 800, "eval_every": 400})
    first = run_study(grid, tmp_path, progress=False)
    assert first.executed == 2 and not first.failed
    assert run_study(grid, tmp_path, progress=False).executed == 0          # same configuration: kept
    task = tasks.TASKS["MountainCarContinuous-v0"]
    monkeypatch.setitem(tasks.TASKS, task.name, replace(task, ars=replace(task.ars, step_size=task.ars.step_size / 2)))
    with pytest.warns(UserWarning) as caught:
        again = run_study(grid, tmp_path, progress=False)
    assert [str(w.message) for w in caught if "stale" in str(w.message)] == [  # one warning for both records
        f"2 records in {tmp_path / 'jobs'} were trained under another configuration than their jobs have now (a "
        "default or the code changed): set aside as *.stale, those jobs train again"]
    assert again.executed == 2
    assert len(list(tmp_path.rglob("*.stale"))) == 2
    assert {r.result.config["ars"]["step_size"] for r in again.records} == {task.ars.step_size / 2}


def test_the_pending_line_prices_each_cell_at_its_records_median_wall_time(tmp_path):
    from brain_topokit.study.run import pending_line, read_job_record, write_job_record

    two = paper_grid(architectures=["NET-46", "MLP-ARS"], **{**TINY, "seeds": 1})
    run_study(two, tmp_path, runner=fake_runner, progress=False)
    for job, wall in zip(two.jobs(), (3600.0, 1800.0)):   # NET-46 seed 0: 1 h, MLP-ARS seed 0: 0.5 h
        path = record_path(tmp_path, two, job)
        record = read_job_record(path)
        write_job_record(path, {**record.to_dict(two), "wall_s": wall})
    grid = paper_grid(architectures=["NET-46", "MLP-ARS", "NET-Rand"], **{**TINY, "seeds": 3})
    assert pending_line(grid, tmp_path) == (
        "9 jobs, 2 with a current record in --out; 4 of the other 7 take about 3.0 core-hours (per cell, the median "
        "wall time of its records in --out); 3 in cells with no record in --out (not estimated)")


def test_records_of_the_same_configuration_are_adopted_from_another_folder_and_nothing_else(tmp_path):
    """A row tuned to the very setting another folder trained it with (there by an ARS override, so under
    another grid fingerprint) is copied, not retrained; a row whose configuration differs trains; the
    source folder is left as it was, even a damaged record in it."""
    from dataclasses import asdict, replace

    from brain_topokit.study.run import adopt_records
    from snn.tasks import get_task

    tiny = {**TINY, "steps": 800, "eval_every": 400}
    task = "MountainCarContinuous-v0"
    source = paper_grid(architectures=["Linear-ARS", "MLP-ARS"], ars={"noise": 0.2}, **tiny)
    assert run_study(source, tmp_path / "src", progress=False).executed == 4
    damaged = tmp_path / "src" / "jobs" / task / "Linear-ARS" / "seed0-0000000000.json"
    damaged.write_text("{")
    before = sorted(p.relative_to(tmp_path) for p in (tmp_path / "src" / "jobs").rglob("*"))
    own = asdict(replace(get_task(task).ars_for("linear"), noise=0.2))
    target = paper_grid(architectures=["Linear-ARS", "MLP-ARS"], tuned={(task, "Linear-ARS"): own}, **tiny)
    assert target.fingerprint() != source.fingerprint()
    assert adopt_records(target, tmp_path / "dst", [tmp_path / "src"], copy=False) and not (tmp_path / "dst").exists()
    adopted = adopt_records(target, tmp_path / "dst", [tmp_path / "src"])
    assert sorted((j.architecture, j.seed) for j in adopted) == [("Linear-ARS", 0), ("Linear-ARS", 1)]
    assert all(p.parent.name == "Linear-ARS" and p.name != damaged.name for p in adopted.values())
    assert sorted(p.relative_to(tmp_path) for p in (tmp_path / "src" / "jobs").rglob("*")) == before
    run = run_study(target, tmp_path / "dst", progress=False)
    assert sorted((r.job.architecture, r.job.seed) for r in run.records if r.job not in adopted) == [
        ("MLP-ARS", 0), ("MLP-ARS", 1)] and run.executed == 2      # the MLP's default noise: another configuration
    assert adopt_records(target, tmp_path / "dst", [tmp_path / "src"]) == {}   # every job has its record now


def test_study_paper_reuse_with_report_only_assembles_a_study_without_training(tmp_path, capsys):
    from brain_topokit.cli.main import main

    flags = ["--seeds", "2", "--steps", "800", "--eval-every", "400", "--eval-episodes", "2", "--max-episode-steps",
             "100", "--tasks", "MountainCarContinuous", "--architectures", "Linear-ARS", "--nulls", "10", "--quiet"]
    assert main(["study", "paper", *flags, "--out", str(tmp_path / "src")]) == 0
    capsys.readouterr()
    assert main(["study", "paper", *flags, "--out", str(tmp_path / "dst"), "--reuse", str(tmp_path / "src"),
                 "--report-only"]) == 0
    out = capsys.readouterr().out
    assert out.splitlines()[0] == f"2 done records of the same configuration copied from --reuse {tmp_path / 'src'}"
    copied = sorted(p.name for p in (tmp_path / "dst" / "jobs").rglob("*.json"))
    assert copied == sorted(p.name for p in (tmp_path / "src" / "jobs").rglob("*.json")) and len(copied) == 2
    assert not (tmp_path / "dst" / "cache").exists()       # nothing trained
    assert "Jobs finished: 2 of 2" in (tmp_path / "dst" / "report" / "report.md").read_text()
