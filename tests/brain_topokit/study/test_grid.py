"""The paper's grid, name errors, and the p-value helpers against hand computations."""

from __future__ import annotations

import math

import numpy as np
import pytest

from topokit.errors import ConstraintError, UnknownNameError

from brain_topokit.study import stats
from brain_topokit.study.grid import PAPER_ARCHITECTURES, paper_grid, paper_row, resolve, rule, task_id, topology_kind


def test_paper_grid_is_the_papers_protocol():
    # Wang et al. 2024, Section 4.1: 10 seeds, 300k steps, 10 noise-free episodes every 10k steps, four tasks
    grid = paper_grid()
    assert grid.seeds == tuple(range(10))
    assert (grid.protocol.steps, grid.protocol.eval_every, grid.protocol.eval_episodes) == (300_000, 10_000, 10)
    assert grid.tasks == ("MountainCarContinuous-v0", "HalfCheetah-v4", "Humanoid-v4", "HumanoidStandup-v4")
    assert grid.architectures == ("NET-31", "NET-46", "NET-49", "NET-Rand", "MLP-PPO", "LSTM-PPO", "MLP-ARS", "LSTM-ARS",
                                  "SELECT-1", "SELECT-2")
    jobs = grid.jobs()
    assert len(jobs) == 10 * 4 * 10 == len(set(jobs))
    # seed-major: every (task, architecture) cell gets seed 0 before any gets seed 1
    assert {j.seed for j in jobs[:40]} == {0} and jobs[40].seed == 1


def test_small_grid_options_and_versions():
    grid = paper_grid(seeds=3, steps=5000, tasks=["humanoid", "HalfCheetah-v5"], architectures=["NET-46", "MLP-ARS"],
                      gym_version="v5")
    assert grid.tasks == ("Humanoid-v5", "HalfCheetah-v5") and grid.seeds == (0, 1, 2)
    assert grid.protocol.eval_every == 5000  # never beyond the budget
    assert grid.fingerprint() != paper_grid(seeds=3, steps=6000, tasks=["humanoid"]).fingerprint()
    assert task_id("MountainCarContinuous", "v5") == "MountainCarContinuous-v0"


@pytest.mark.parametrize("kwargs, match", [
    ({"architectures": ["NET-47"]}, "NET-46"),
    ({"architectures": ["SELECT-0"]}, "architecture"),
    ({"tasks": ["Hopper"]}, "task"),
    ({"gym_version": "v3", "tasks": ["Humanoid"]}, "gymnasium version"),
])
def test_unknown_names_are_clear_errors(kwargs, match):
    with pytest.raises(UnknownNameError, match=match):
        paper_grid(**kwargs)


def test_bad_counts_are_constraint_errors():
    with pytest.raises(ConstraintError, match="seeds"):
        paper_grid(seeds=0)


def test_resolve_architectures():
    net46, rand = resolve("NET-46"), resolve("NET-Rand")
    assert (rand.nodes, rand.layers, rand.n_edges) == (net46.nodes, net46.layers, net46.n_edges)
    assert rand.edge_set() != net46.edge_set()
    assert resolve("MLP-ARS") == "mlp" and resolve("LSTM-ARS") == "lstm"
    assert resolve("MLP-PPO") == "ppo" and resolve("LSTM-PPO") == "recurrent-ppo"
    sel = resolve("SELECT-1")
    assert 30 <= sel.n_nodes <= 60 and sel.name == "SELECT-1"  # the paper's 30-60 region rule
    assert set(PAPER_ARCHITECTURES) == {"NET-31", "NET-46", "NET-49", "NET-Rand", "MLP-PPO", "LSTM-PPO", "MLP-ARS", "LSTM-ARS"}


def test_rules_and_paper_rows_follow_the_papers_table():
    # Table 1: SNNs by ARS, the MLP by PPO, the LSTM by BPTT; our ARS baselines stand beside the same rows
    assert [rule(a) for a in ("NET-46", "NET-Rand", "SELECT-1", "MLP-ARS", "LSTM-ARS", "MLP-PPO", "LSTM-PPO")] == \
        ["ARS", "ARS", "ARS", "ARS", "ARS", "PPO", "BPTT"]
    assert [paper_row(a) for a in ("NET-46", "MLP-PPO", "MLP-ARS", "LSTM-PPO", "Linear-ARS")] == \
        ["NET-46", "MLP", "MLP", "LSTM", None]
    with pytest.raises(UnknownNameError, match="MLP-PPO"):
        rule("MLP")


def test_topology_kinds_random_for_netrand_and_its_variants_brain_for_the_rest_none_for_baselines():
    names = ("NET-31", "NET-46", "NET-49", "SELECT-3", "NET-46-LIF", "NET-46-M4", "NET-Rand", "NET-Rand-M16", "MLP-ARS",
             "LSTM-PPO")
    assert [topology_kind(n) for n in names] == ["brain"] * 6 + ["random"] * 2 + [None] * 2
    with pytest.raises(UnknownNameError, match="NET-46"):
        topology_kind("NET-47")


def test_welch_matches_the_formula_by_hand():
    from scipy.stats import t as student_t

    a, b = np.array([1.0, 2.0, 3.0, 4.0]), np.array([2.0, 4.0, 6.0, 8.0, 10.0])
    va, vb = a.var(ddof=1) / a.size, b.var(ddof=1) / b.size
    t = (a.mean() - b.mean()) / math.sqrt(va + vb)
    df = (va + vb) ** 2 / (va ** 2 / (a.size - 1) + vb ** 2 / (b.size - 1))  # Welch-Satterthwaite
    expected = 2 * student_t.sf(abs(t), df)
    assert stats.welch(a, b) == pytest.approx(expected, rel=1e-12)
    assert stats.welch_vs_summary(a, b.mean(), b.std(ddof=1), b.size) == pytest.approx(expected, rel=1e-12)


def test_mann_whitney_exact_small_case():
    # fully separated samples of 3 and 3: U = 0, exact two-sided p = 2 / C(6, 3) = 0.1
    assert stats.mann_whitney([1, 2, 3], [4, 5, 6]) == pytest.approx(0.1)


def test_undefined_tests_are_nan():
    assert math.isnan(stats.welch([1.0], [1.0, 2.0]))
    assert math.isnan(stats.welch([1.0, 1.0], [2.0, 2.0]))
    assert math.isnan(stats.welch_vs_summary([3.0], 2468.18, 962.36, 10))
    assert math.isnan(stats.mann_whitney([], [1.0]))
    assert math.isnan(stats.sample_std([1.0]))


def test_ars_overrides():
    from snn.tasks import get_task

    plain = paper_grid(tasks=["HalfCheetah", "MountainCarContinuous"])
    grid = paper_grid(tasks=["HalfCheetah", "MountainCarContinuous"], ars={"n_directions": 8, "top_directions": 4,
                                                                           "noise": None})
    hc = grid.ars_config("HalfCheetah-v4")
    assert (hc.n_directions, hc.top_directions) == (8, 4)
    assert hc.noise == get_task("HalfCheetah-v4").ars.noise  # None leaves a default alone
    assert plain.ars_config("HalfCheetah-v4") == get_task("HalfCheetah-v4").ars
    assert grid.fingerprint() != plain.fingerprint()
    with pytest.raises(UnknownNameError, match="ARS setting"):
        paper_grid(ars={"directions": 8})


def test_motor_population_architectures_are_beyond_the_paper():
    from topokit.populations import motor_populations

    from atlas.presets import net46
    from brain_topokit.study.grid import check_architecture, describe, paper_row, resolve

    big = resolve("NET-46-M4")
    ref = motor_populations(net46(), 4)
    assert big.name == "NET-46-M4" and big.edge_set() == ref.edge_set() and big.n_nodes == 52
    assert paper_row("NET-46-M4") is None and "4 LIF neurons per motor region" in describe("NET-46-M4")
    assert resolve("NET-Rand-M16").n_nodes == 46 + 15 * 2
    for bad in ("NET-46-M1", "NET-46-M0", "MLP-ARS-M4", "NET-47-M4"):
        with pytest.raises(UnknownNameError):
            check_architecture(bad)


def test_a_tuned_row_trains_its_own_setting_and_leaves_the_others_alone():
    from brain_topokit.study.run import job_hashes, score_arguments
    from snn.tasks import ARSConfig

    task = "MountainCarContinuous-v0"
    own = {"n_directions": 2, "top_directions": 1, "step_size": 0.005, "noise": 0.07, "reward_shift": 0.0}
    plain = paper_grid(seeds=2, tasks=[task], architectures=["NET-46", "NET-Rand"])
    tuned = paper_grid(seeds=2, tasks=[task], architectures=["NET-46", "NET-Rand"],
                       tuned={(task, "NET-46"): own, ("HalfCheetah-v4", "NET-46"): own})
    assert score_arguments(tuned, task, "NET-46", [0])["ars"] == ARSConfig(**own)
    assert score_arguments(tuned, task, "NET-Rand", [0])["ars"] == score_arguments(plain, task, "NET-Rand", [0])["ars"]
    assert tuned.fingerprint() == plain.fingerprint()       # record files keep their names ...
    before, after = job_hashes(plain, plain.jobs()), job_hashes(tuned, tuned.jobs())
    for job in plain.jobs():                                # ... and only the tuned row's jobs rerun
        assert (before[job] == after[job]) == (job.architecture == "NET-Rand")
    assert len(tuned.tuned) == 1                            # a task outside the grid is dropped


def test_a_variant_trains_its_rows_tuned_setting_so_it_differs_from_the_row_in_one_thing():
    from brain_topokit.study.grid import tuning_row
    from brain_topokit.study.run import score_arguments
    from snn.tasks import ARSConfig

    assert [tuning_row(a) for a in ("NET-46-M4", "NET-Rand-M16", "NET-46-LIF", "NET-46-authors", "NET-31", "MLP-ARS")] \
        == ["NET-46", "NET-Rand", "NET-46", "NET-46", "NET-31", "MLP-ARS"]
    task = "MountainCarContinuous-v0"
    own = {"n_directions": 2, "top_directions": 1, "step_size": 0.005, "noise": 0.07, "reward_shift": 0.0}
    # the row's tuning reaches its variants even when the row itself is not in the grid
    grid = paper_grid(seeds=1, tasks=[task], architectures=["NET-46-M4", "NET-46-LIF", "NET-Rand-M4"],
                      tuned={(task, "NET-46"): own})
    for variant in ("NET-46-M4", "NET-46-LIF"):
        assert score_arguments(grid, task, variant, [0])["ars"] == ARSConfig(**own)
    assert score_arguments(grid, task, "NET-Rand-M4", [0])["ars"] == grid.ars_config(task, "snn")
