"""snn.score and `topokit score`: cache, resume after kill -9, damaged files, CLI."""

import signal
import subprocess
import sys
import textwrap
import time

import numpy as np
import pytest

from topokit.errors import ConstraintError

from brain_topokit.cli.main import main as topokit_main
from snn.scoring import score
from snn.tasks import ARSConfig, Protocol
from tests.support import graphs
from tests.support.kill9 import kill_after_first_checkpoint
from tests.support.paths import ROOT

ARS = ARSConfig(2, 1, 0.02, 0.3)            # 4 MountainCar episodes (<= 4k steps) per iteration
PROTOCOL = Protocol(steps=3000, eval_every=3000, eval_episodes=2)


def test_score_table_and_cache(tmp_path, small_layered):
    table = score({"small": small_layered, "linear": "linear"}, seeds=2, protocol=PROTOCOL, ars=ARS,
                  cache_dir=tmp_path, progress=False)
    frame = table.to_frame()
    assert frame.graph.tolist() == ["small", "linear"] and frame.n_seeds.tolist() == [2, 2]
    per_seed = table.seed_frame()
    expected = per_seed.groupby("graph", sort=False).final_mean.agg(["mean", "std"])
    assert np.allclose(frame.final_mean, expected["mean"]) and np.allclose(frame.final_std, expected["std"] * np.sqrt(1 / 2))
    assert len(list(tmp_path.glob("*.json"))) == 4 and not list(tmp_path.glob("*.ckpt.npz"))
    again = score({"small": small_layered, "linear": "linear"}, seeds=2, protocol=PROTOCOL, ars=ARS,
                  cache_dir=tmp_path, progress=False)
    assert again.results[0][1].wall_s == table.results[0][1].wall_s  # read from the cache, not rerun
    assert set(table.curves().columns) >= {"graph", "seed", "step", "eval_mean"}
    back = type(table).from_json(table.to_json())
    assert back.to_frame().equals(frame) and np.array_equal(back.results[1][0].theta, table.results[1][0].theta)
    table.plot()


def test_damaged_cached_result_is_moved_aside_and_rerun(tmp_path, small_layered):
    first = score(small_layered, seeds=[5], protocol=PROTOCOL, ars=ARS, cache_dir=tmp_path, progress=False)
    (path,) = tmp_path.glob("*.json")
    path.write_text("{ truncated")
    with pytest.warns(UserWarning, match="damaged"):
        second = score(small_layered, seeds=[5], protocol=PROTOCOL, ars=ARS, cache_dir=tmp_path, progress=False)
    assert np.array_equal(first.results[0][0].theta, second.results[0][0].theta)
    assert list(tmp_path.glob("*.corrupt"))
    # a damaged checkpoint of an unfinished job: moved aside, the job restarts from scratch
    path.unlink()
    path.with_name(path.stem + ".ckpt.npz").write_bytes(b"PK\x03\x04 garbage")
    with pytest.warns(UserWarning, match="cannot be read") as caught:
        third = score(small_layered, seeds=[5], protocol=PROTOCOL, ars=ARS, cache_dir=tmp_path, progress=False)
    assert np.array_equal(first.results[0][0].theta, third.results[0][0].theta)
    assert list(tmp_path.glob("*.ckpt.npz.corrupt"))
    message = next(str(w.message) for w in caught if "cannot be read" in str(w.message))
    assert "moved to" in message and "delete" not in message  # one instruction, the one that happened


def test_an_edited_cached_result_fails_its_checksum_and_is_rerun(tmp_path, small_layered):
    import json

    first = score(small_layered, seeds=[5], protocol=PROTOCOL, ars=ARS, cache_dir=tmp_path, progress=False)
    (path,) = tmp_path.glob("*.json")
    stored = json.loads(path.read_text())
    stored["record"]["eval_mean"][-1] += 500.0  # a hand edit of the final score
    path.write_text(json.dumps(stored))
    with pytest.warns(UserWarning, match="fails its checksum"):
        second = score(small_layered, seeds=[5], protocol=PROTOCOL, ars=ARS, cache_dir=tmp_path, progress=False)
    assert second.results[0][0].final_mean == first.results[0][0].final_mean
    assert list(tmp_path.glob("*.json.corrupt"))


def test_a_valid_record_copied_over_another_jobs_file_is_refused(tmp_path, small_layered):
    """Two jobs' records swapped (each keeps a valid checksum): the cache checks a record's configuration
    against the key it is stored under, so each seed gets its own result back, not the other's."""
    from snn.training import config_hash

    first = score(small_layered, seeds=[0, 1], protocol=PROTOCOL, ars=ARS, cache_dir=tmp_path, progress=False)
    by_seed = {run.config["seed"]: run for run in first.results[0]}
    assert by_seed[0].final_mean != by_seed[1].final_mean or not (by_seed[0].theta == by_seed[1].theta).all()
    paths = {seed: tmp_path / f"{config_hash(run.config)}.json" for seed, run in by_seed.items()}
    texts = {seed: path.read_text() for seed, path in paths.items()}
    paths[0].write_text(texts[1])
    paths[1].write_text(texts[0])
    with pytest.warns(UserWarning, match="another job's result"):
        second = score(small_layered, seeds=[0, 1], protocol=PROTOCOL, ars=ARS, cache_dir=tmp_path, progress=False)
    for run in second.results[0]:
        assert np.array_equal(run.theta, by_seed[run.config["seed"]].theta)
    assert len(list(tmp_path.glob("*.json.corrupt"))) == 2


def test_bad_entries():
    with pytest.raises(ConstraintError, match="baseline"):
        score(["transformer"], seeds=1, protocol=PROTOCOL, progress=False)
    with pytest.raises(ConstraintError, match="distinct names"):
        score([graphs.small_layered("x"), graphs.small_layered("x")], seeds=1, protocol=PROTOCOL, progress=False)


SCRIPT = textwrap.dedent("""
    import sys
    from tests.snn.test_scoring import ARS
    from tests.support.graphs import small_layered
    from snn.scoring import score
    from snn.tasks import Protocol
    score(small_layered(), seeds=[1], protocol=Protocol(steps=40000, eval_every=20000, eval_episodes=2), ars=ARS,
          cache_dir=sys.argv[1], progress=False)
""")


def test_resume_after_kill_9_equals_uninterrupted(tmp_path, small_layered):
    protocol = Protocol(steps=40000, eval_every=20000, eval_episodes=2)
    killed, clean = tmp_path / "killed", tmp_path / "clean"
    kill_after_first_checkpoint(SCRIPT, killed)
    resumed = score(small_layered, seeds=[1], protocol=protocol, ars=ARS, cache_dir=killed, progress=False)
    fresh = score(small_layered, seeds=[1], protocol=protocol, ars=ARS, cache_dir=clean, progress=False)
    a, b = resumed.results[0][0], fresh.results[0][0]
    assert np.array_equal(a.theta, b.theta) and np.array_equal(a.eval_mean, b.eval_mean)
    assert a.iterations == b.iterations


def test_sigterm_stops_parallel_jobs_and_keeps_checkpoints(tmp_path):
    """`kill PID` on `topokit score --jobs 2` acts as Ctrl-C: exit 130, no worker trains on."""
    cache = tmp_path / "cache"
    proc = subprocess.Popen([sys.executable, "-m", "brain_topokit.cli.main", "score", "linear", "--seeds", "2",
                             "--steps", "1000000", "--eval-every", "1000000", "--eval-episodes", "1", "--jobs", "2",
                             "--cache", str(cache), "--quiet"], cwd=ROOT,
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    deadline = time.time() + 120
    while time.time() < deadline and len(list(cache.glob("*.ckpt.npz"))) < 2:
        time.sleep(0.05)
    assert len(list(cache.glob("*.ckpt.npz"))) == 2, "both jobs should be training (checkpointing) by now"
    proc.send_signal(signal.SIGTERM)
    assert proc.wait(timeout=30) == 130
    assert b"interrupted" in proc.stderr.read()
    written = {p: p.stat().st_mtime_ns for p in cache.glob("*.ckpt.npz")}
    time.sleep(2.0)   # an orphaned worker would rewrite its checkpoint after every ~0.1 s iteration
    assert {p: p.stat().st_mtime_ns for p in cache.glob("*.ckpt.npz")} == written
    assert not list(cache.glob("*.json")), "no job can have finished 1M steps"


def test_cli_score_writes_table(tmp_path, capsys):
    graph = tmp_path / "g.json"
    graphs.small_layered("mine").save(graph)
    out = tmp_path / "table.csv"
    rc = topokit_main(["score", str(graph), "linear", "--seeds", "1", "--steps", "2000", "--eval-episodes", "1",
                       "--cache", str(tmp_path / "cache"), "--out", str(out), "--quiet"])
    assert rc == 0
    text = capsys.readouterr().out
    assert "mine" in text and "linear" in text
    assert out.exists() and (tmp_path / "table_curves.csv").exists()
    assert topokit_main(["score", "net-47", "--steps", "10"]) == 2
    assert "did you mean" in capsys.readouterr().err
    assert topokit_main(["score", str(tmp_path / "missing" / "g"), "--steps", "10"]) == 2
    assert f"no such file: {tmp_path / 'missing' / 'g'}; give a LayeredGraph file" in capsys.readouterr().err


def test_pipeline_scoring_stage(tmp_path):
    import argparse

    from brain_topokit.pipeline import PipelineRun, stage_scores

    args = argparse.Namespace(score_task="MountainCarContinuous-v0", score_steps=1500, score_seeds=1,
                              score_eval_episodes=1)
    run = PipelineRun(tmp_path, args, data={"references": {"NET-46": graphs.small_layered("NET-46")}})
    stage_scores(run)
    assert (tmp_path / "scores.csv").exists() and (tmp_path / "scores.png").exists()
    assert "Reinforcement-learning scores" in run.sections[0] and "mlp" in run.sections[0]


def test_ppo_baselines_share_the_protocol(tmp_path):
    pytest.importorskip("stable_baselines3")
    pytest.importorskip("sb3_contrib")
    protocol = Protocol(steps=128, eval_every=64, eval_episodes=2, max_episode_steps=50)
    tiny = {"sb3": {"n_steps": 64, "batch_size": 32, "n_epochs": 1}}
    table = score(["ppo", "recurrent-ppo"], seeds=1, protocol=protocol, cache_dir=tmp_path, progress=False,
                  snn_options=tiny)
    for runs in table.results:
        r = runs[0]
        assert r.eval_steps.tolist() == [0, 64, 128] and r.train_steps == 128
        assert np.all(np.isfinite(r.eval_mean)) and r.steps_per_s > 0
        assert r.config["policy"]["options"]["n_steps"] == 64
    again = score(["ppo"], seeds=1, protocol=protocol, cache_dir=tmp_path, progress=False, snn_options=tiny)
    assert again.results[0][0].wall_s == table.results[0][0].wall_s  # cached


def test_ppo_takes_the_zoos_tuned_hyperparameters_under_the_callers(tmp_path):
    """rl-baselines3-zoo's entries (values typed from hyperparams/ppo.yml and ppo_lstm.yml) are what an SB3
    job uses, with its VecNormalize statistics in the result; a caller's option wins."""
    pytest.importorskip("stable_baselines3")
    from snn.sb3 import sb3_options
    from snn.tasks import get_task

    mc = get_task("MountainCarContinuous-v0")
    zoo = sb3_options("ppo", mc)
    assert (zoo["gamma"], zoo["n_steps"], zoo["use_sde"], zoo["normalize"]) == (0.9999, 8, True, True)
    assert sb3_options("ppo", mc, {"gamma": 0.99})["gamma"] == 0.99
    lstm = sb3_options("recurrent-ppo", mc)  # the zoo's MountainCarContinuousNoVel-v0 entry
    assert (lstm["n_steps"], lstm["sde_sample_freq"], lstm["policy_kwargs"]["lstm_hidden_size"]) == (1024, 8, 32)
    humanoid = sb3_options("ppo", get_task("Humanoid-v4"))
    assert (humanoid["gamma"], humanoid["learning_rate"], humanoid["batch_size"], humanoid["n_epochs"]) == (0.95, 3.56987e-05, 256, 5)
    standup = sb3_options("recurrent-ppo", get_task("HumanoidStandup-v4"))
    assert (standup["learning_rate"], standup["batch_size"], standup["clip_range"]) == (2.55673e-05, 32, 0.3)
    assert sb3_options("ppo", get_task("HalfCheetah-v5"))["policy_kwargs"]["net_arch"] == {"pi": [256, 256], "vf": [256, 256]}
    protocol = Protocol(steps=64, eval_every=64, eval_episodes=1, max_episode_steps=40)
    run = score(["ppo"], seeds=1, protocol=protocol, cache_dir=tmp_path, progress=False,
                snn_options={"sb3": {"batch_size": 32, "n_steps": 32, "n_epochs": 1}}).results[0][0]
    options = run.config["policy"]["options"]
    assert options["gamma"] == 0.9999 and options["n_steps"] == 32 and options["normalize"] is True
    assert not np.allclose(run.obs_mean, 0) and np.all(run.obs_std > 0)  # the normaliser's statistics


def test_parallel_jobs_equal_serial_jobs(tmp_path, small_layered):
    entries = {"small": small_layered, "linear": "linear"}
    serial = score(entries, seeds=[0, 1], protocol=PROTOCOL, ars=ARS, cache_dir=tmp_path / "a", progress=False)
    parallel = score(entries, seeds=[0, 1], protocol=PROTOCOL, ars=ARS, cache_dir=tmp_path / "b", jobs=2,
                     progress=False)
    for runs_a, runs_b in zip(serial.results, parallel.results):
        for a, b in zip(runs_a, runs_b):
            assert np.array_equal(a.theta, b.theta) and np.array_equal(a.eval_mean, b.eval_mean)
