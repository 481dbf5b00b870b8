"""The study report regenerates from partial results; Table 1 numbers against independent recomputation."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from topokit.errors import UnknownNameError

from brain_topokit.cli.main import main
from brain_topokit.study.grid import paper_grid
from brain_topokit.study.paper import TABLE1, paper_score
from brain_topokit.study.report import collect, table1, write_report
from brain_topokit.study.run import run_study
from tests.support.study_fakes import fake_final, fake_result

TINY = dict(steps=400, eval_every=200, eval_episodes=2, max_episode_steps=100)


def partial_runner(job, grid, cache_dir, *, workers=1, progress=False):
    if job.architecture == "MLP-ARS" and job.seed == 2:
        raise FloatingPointError("simulated NaN in the simulator")
    return fake_result(job, grid)


@pytest.fixture
def partial_study(tmp_path):
    """3 architectures x HalfCheetah x 3 seeds, one job failed and seed 2 of NET-Rand never run."""
    grid = paper_grid(seeds=3, tasks=["HalfCheetah"], architectures=["NET-46", "NET-Rand", "MLP-ARS"], **TINY)
    first_two = paper_grid(seeds=2, tasks=["HalfCheetah"], architectures=["NET-46", "NET-Rand", "MLP-ARS"], **TINY)
    run_study(first_two, tmp_path, runner=partial_runner, progress=False)
    only = paper_grid(seeds=3, tasks=["HalfCheetah"], architectures=["NET-46", "MLP-ARS"], **TINY)
    run_study(only, tmp_path, runner=partial_runner, progress=False)
    return grid, tmp_path


def test_table1_from_partial_results(partial_study):
    grid, out = partial_study
    frame = table1(collect(grid, out)).set_index("architecture")
    for arch, seeds in (("NET-46", [0, 1, 2]), ("NET-Rand", [0, 1]), ("MLP-ARS", [0, 1])):
        finals = np.array([fake_final(j) for j in grid.jobs() if j.architecture == arch and j.seed in seeds])
        row = frame.loc[arch]
        assert row.n_seeds == len(seeds)
        assert row["mean"] == pytest.approx(finals.mean()) and row["std"] == pytest.approx(finals.std(ddof=1))
    assert frame.loc["MLP-ARS"].seeds_failed == 1 and frame.loc["NET-Rand"].seeds_failed == 0
    # the paper's cell and the Welch p-value against it, recomputed here from scipy directly
    from scipy.stats import mannwhitneyu, ttest_ind, ttest_ind_from_stats

    paper = paper_score("HalfCheetah-v4", "NET-46")
    assert (paper.mean, paper.std, paper.n) == (2468.18, 962.36, 10)
    net46 = np.array([fake_final(j) for j in grid.jobs() if j.architecture == "NET-46"])
    expected = ttest_ind_from_stats(net46.mean(), net46.std(ddof=1), 3, 2468.18, 962.36, 10, equal_var=False).pvalue
    assert frame.loc["NET-46"].p_vs_paper_welch == pytest.approx(expected)
    rand = np.array([fake_final(j) for j in grid.jobs() if j.architecture == "NET-Rand" and j.seed < 2])
    assert frame.loc["NET-Rand"]["p_vs_NET-46_welch"] == pytest.approx(ttest_ind(rand, net46, equal_var=False).pvalue)
    assert frame.loc["NET-Rand"]["p_vs_NET-46_mannwhitney"] == pytest.approx(mannwhitneyu(rand, net46).pvalue)
    assert np.isnan(frame.loc["MLP-ARS"].sparsity) and frame.loc["NET-46"].sparsity == pytest.approx(
        1 - frame.loc["NET-46"].n_edges / (46 * 45))


def test_a_record_of_another_configuration_is_not_counted_and_not_moved(partial_study):
    """After a row's setting changes (here: a tuned setting for NET-46), its old records are no longer
    its results: the report leaves them out and says so; only the study command sets them aside."""
    grid, out = partial_study
    tuned = paper_grid(seeds=3, tasks=["HalfCheetah"], architectures=["NET-46", "NET-Rand", "MLP-ARS"], **TINY,
                       tuned={("HalfCheetah-v4", "NET-46"): {"n_directions": 2, "top_directions": 1,
                                                              "step_size": 0.01, "noise": 0.05}})
    results = collect(tuned, out)
    assert sorted(j.seed for j in results.stale if j.architecture == "NET-46") == [0, 1, 2]
    assert {j.architecture for j in results.stale} == {"NET-46"}
    frame = table1(results).set_index("architecture")
    assert frame.loc["NET-46"].n_seeds == 0 and frame.loc["NET-Rand"].n_seeds == 2
    text = write_report(tuned, out, nulls=10, motifs=False).read_text()
    assert "Not counted: 3 records trained under another configuration" in text and "NET-46 on HalfCheetah-v4 (3)" in text
    assert len(list(out.glob("jobs/HalfCheetah-v4/NET-46/*.json"))) == 3 and not list(out.rglob("*.stale"))


def test_report_regenerates_from_partial_results(partial_study):
    grid, out = partial_study
    path = write_report(grid, out, nulls=20)
    text = path.read_text()
    assert "## Table 1" in text and "(n=3)" in text and "(n=2)" in text
    assert "2468.18 ± 962.36" in text  # the paper's cell beside ours
    assert "simulated NaN in the simulator" in text and "MLP-ARS on HalfCheetah-v4, seed 2" in text
    assert "gymnasium" in text and "| HalfCheetah | HalfCheetah-v2 | 17, 6 | HalfCheetah-v4 | 17, 6 |" in text
    for name in ("curves_HalfCheetah-v4.png", "figure5.png", "motifs.png", "table1.csv"):
        assert (path.parent / name).stat().st_size > 0
    assert not list(path.parent.glob("*.tmp*"))


def test_figure5_draws_only_the_connectome_networks(partial_study):
    from brain_topokit.study.report import plot_curves, plot_figure5

    grid, out = partial_study
    results = collect(grid, out)
    fig = plot_figure5(results)
    assert [[line.get_label() for line in ax.lines] for ax in fig.axes] == [["NET-46 (n=3)"]]  # no NET-31/49 here
    every = plot_curves(results, "HalfCheetah-v4")
    assert [line.get_label() for line in every.lines] == ["NET-46 (n=3)", "NET-Rand (n=2)", "MLP-ARS (n=2)"]
    assert every.lines[0].get_color() == fig.axes[0].lines[0].get_color()  # a network keeps its colour
    net46 = np.stack([fake_result(j, grid).eval_mean for j in grid.jobs() if j.architecture == "NET-46"])
    assert fig.axes[0].lines[0].get_ydata()[0] == pytest.approx(net46[:, 0].mean())  # the seeds' mean at step 0


def test_report_with_no_finished_job(tmp_path):
    grid = paper_grid(seeds=1, tasks=["MountainCarContinuous"], architectures=["MLP-ARS"], **TINY)
    text = write_report(grid, tmp_path).read_text()
    assert "Jobs finished: 0 of 1" in text and "n/a" in text


def test_the_papers_sixteen_cells_ship_with_their_rules():
    """Spot checks typed from the paper's Table 1 (not read from the shipped file)."""
    assert len(TABLE1) == 16 and all(score.source and score.n == 10 for score in TABLE1.values())
    assert TABLE1["MountainCarContinuous", "NET-46"] == paper_score("MountainCarContinuous-v0", "NET-46")
    assert (TABLE1["MountainCarContinuous", "NET-46"].mean, TABLE1["MountainCarContinuous", "NET-46"].std) == (99.14, 0.12)
    cell = TABLE1["HumanoidStandup", "NET-46"]
    assert (cell.mean, cell.std, cell.rule, cell.sparsity) == (147697, 11931, "ARS", 0.61)
    assert {TABLE1[t, "MLP"].rule for t in ("MountainCarContinuous", "HalfCheetah", "Humanoid", "HumanoidStandup")} == {"PPO"}
    assert {TABLE1[t, "LSTM"].rule for t in ("MountainCarContinuous", "HalfCheetah", "Humanoid", "HumanoidStandup")} == {"BPTT"}
    assert paper_score("HalfCheetah-v4", "NET-31") is None


def test_only_cells_trained_by_the_same_rule_are_tested(partial_study):
    grid, out = partial_study
    frame = table1(collect(grid, out)).set_index("architecture")
    assert frame.loc["MLP-ARS", "paper_rule"] == "PPO" and np.isnan(frame.loc["MLP-ARS", "p_vs_paper_welch"])
    assert frame.loc["MLP-ARS", "paper_mean"] == 1601.05  # shown beside ours, marked PPO in the report
    assert np.isfinite(frame.loc["NET-Rand", "p_vs_paper_welch"])
    text = write_report(grid, out, nulls=10).read_text()
    assert "1601.05 ± 506.50 (by PPO)" in text
    # seeds 0-2 asked: NET-Rand has 2 done, MLP-ARS 2 (one failed); NET-46 is complete
    assert "Incomplete: 2 of 3 cells" in text and "NET-Rand on HalfCheetah-v4 (n=2)" in text
    assert "NET-46 on HalfCheetah-v4 (n=" not in text
    assert "The 2 missing jobs would take about" in text


def test_remaining_core_hours_by_hand():
    import pandas as pd

    from brain_topokit.study.report import remaining_core_hours

    frame = pd.DataFrame({"n_seeds": [10, 4, 0, 7], "wall_s_per_job": [60.0, 1800.0, np.nan, 360.0]})
    # (10 - 4) x 0.5 h + (10 - 7) x 0.1 h = 3.3 h for 9 jobs; the empty cell's 10 are not estimated
    assert remaining_core_hours(frame, 10) == (pytest.approx(3.3), 9, 10)
    assert remaining_core_hours(frame, 3) == (0.0, 0, 3)  # more seeds done than asked count as none missing


def test_the_paper_rules_rows_are_tested_against_the_paper(tmp_path):
    """MLP-PPO and LSTM-PPO are trained as the paper trained its MLP and LSTM: their cells are tested."""
    from scipy.stats import ttest_ind_from_stats

    grid = paper_grid(seeds=3, tasks=["HalfCheetah"], architectures=["MLP-PPO", "LSTM-PPO", "MLP-ARS"], **TINY)
    run_study(grid, tmp_path, runner=partial_runner, progress=False)
    frame = table1(collect(grid, tmp_path)).set_index("architecture")
    assert list(frame["rule"]) == ["PPO", "BPTT", "ARS"]
    finals = np.array([fake_final(j) for j in grid.jobs() if j.architecture == "MLP-PPO"])
    expected = ttest_ind_from_stats(finals.mean(), finals.std(ddof=1), 3, 1601.05, 506.50, 10, equal_var=False).pvalue
    assert frame.loc["MLP-PPO", "p_vs_paper_welch"] == pytest.approx(expected)
    assert frame.loc["LSTM-PPO", "paper_mean"] == 1009.51 and np.isfinite(frame.loc["LSTM-PPO", "p_vs_paper_welch"])
    assert np.isnan(frame.loc["MLP-ARS", "p_vs_paper_welch"])


def test_cli_report_only_and_errors(partial_study, capsys):
    grid, out = partial_study
    args = ["study", "paper", "--seeds", "3", "--tasks", "HalfCheetah", "--architectures", "NET-46", "NET-Rand", "MLP-ARS",
            "--steps", "400", "--eval-every", "200", "--eval-episodes", "2", "--max-episode-steps", "100",
            "--out", str(out), "--report-only", "--nulls", "10"]
    assert main(args) == 0
    assert (out / "report" / "report.md").exists() and (out / "report" / "claims.csv").exists()
    assert "## The paper's claims" in (out / "report" / "report.md").read_text()
    assert main(["study", "paper", "--architectures", "NET-47", "--report-only", "--out", str(out)]) == 2
    assert "did you mean 'NET-46'" in capsys.readouterr().err


def test_claim_verdicts_by_hand():
    from brain_topokit.study.report import claim_verdict

    cases = {  # (relation, the paper's P significant?, NET-46 higher here?, significant here?) -> verdict
        ("higher", True, True, True): "agrees",
        ("higher", None, True, True): "agrees",
        ("higher", False, True, True): "agrees in direction; significant here, not in the paper",
        ("higher", False, True, False): "agrees: higher, not significant, as in the paper",
        ("higher", True, True, False): "same direction, not significant",
        ("higher", True, False, False): "opposite direction, not significant",
        ("higher", False, False, True): "disagrees: NET-46 significantly lower",
        ("comparable", False, False, False): "agrees: no significant difference",
        ("comparable", False, True, True): "disagrees: a significant difference (NET-46 higher)",
    }
    for args, verdict in cases.items():
        assert claim_verdict(*args) == verdict, args


def test_the_papers_claims_ship_as_printed():
    from brain_topokit.study.paper import CLAIMS

    assert len(CLAIMS) == 20  # 5 rivals x 4 tasks
    by = {(c.task, c.rival): c for c in CLAIMS}
    assert (by["MountainCarContinuous", "LSTM"].relation, by["MountainCarContinuous", "LSTM"].paper_p) == ("comparable", "0.94")
    assert by["MountainCarContinuous", "MLP"].paper_p == "<0.01" and by["MountainCarContinuous", "MLP"].paper_significant()
    assert [by[t, "LSTM"].paper_p for t in ("HalfCheetah", "Humanoid", "HumanoidStandup")] == ["0.01", "0.12", "0.04"]
    assert [by[t, "MLP"].paper_p for t in ("HalfCheetah", "Humanoid", "HumanoidStandup")] == ["0.01", "0.19", "0.15"]
    assert by["Humanoid", "MLP"].paper_significant() is False and by["HalfCheetah", "NET-31"].paper_significant() is None
    assert by["Humanoid", "MLP"].paper_significant(alpha=0.2) and not by["MountainCarContinuous", "MLP"].paper_significant(0.005)


def test_the_paper_p_for_net_rand_is_welch_on_its_two_cells():
    from scipy.stats import ttest_ind_from_stats

    from brain_topokit.study.paper import CLAIMS

    by = {(c.task, c.rival): c for c in CLAIMS}
    humanoid = by["Humanoid", "NET-Rand"]  # Table 1: 564.13 +- 37.65 and 545.65 +- 32.79, n = 10 each
    expected = ttest_ind_from_stats(564.13, 37.65, 10, 545.65, 32.79, 10, equal_var=False).pvalue
    assert humanoid.derived_p() == pytest.approx(expected) and humanoid.p_text() == f"{expected:.2g} (Welch on its cells)"
    assert humanoid.paper_significant() is False and humanoid.paper_significant(alpha=0.3) is True
    assert by["Humanoid", "MLP"].derived_p() is None and by["Humanoid", "MLP"].p_text() == "0.19"  # stated
    assert by["Humanoid", "NET-31"].derived_p() is None and by["Humanoid", "NET-31"].p_text() == "not stated"  # no cells


def test_claims_table_against_scipy(partial_study):
    from scipy.stats import ttest_ind, ttest_ind_from_stats

    from brain_topokit.study.report import claims_table

    grid, out = partial_study
    claims = claims_table(table1(collect(grid, out))).set_index("ours")
    assert list(claims.index) == ["NET-Rand", "MLP-ARS"]  # the two rivals this grid has on HalfCheetah
    seeds = {"NET-46": [0, 1, 2], "NET-Rand": [0, 1], "MLP-ARS": [0, 1]}  # see partial_study
    finals = {a: np.array([fake_final(j) for j in grid.jobs() if j.architecture == a and j.seed in s])
              for a, s in seeds.items()}
    # the paper states no P for NET-Rand (Welch on its own two HalfCheetah cells: 0.19); it gives 0.01 for the MLP
    derived = ttest_ind_from_stats(2468.18, 962.36, 10, 1917.40, 819.39, 10, equal_var=False).pvalue
    assert claims.loc["NET-Rand"].paper_p == f"{derived:.2g} (Welch on its cells)" and derived > 0.05
    assert claims.loc["MLP-ARS"].paper_p == "0.01" and claims.loc["MLP-ARS"].claim == "NET-46 > MLP"
    for rival, paper_significant in (("NET-Rand", False), ("MLP-ARS", True)):
        row = claims.loc[rival]
        p = ttest_ind(finals[rival], finals["NET-46"], equal_var=False).pvalue
        assert row.p_welch == pytest.approx(p) and row.rival_n == len(seeds[rival])
        higher, significant = finals["NET-46"].mean() > finals[rival].mean(), p < 0.05
        if not higher:
            expected = "disagrees" if significant else "opposite direction"
        elif significant:
            expected = "agrees" if paper_significant else "agrees in direction"
        else:
            expected = "same direction" if paper_significant else "agrees: higher, not significant"
        assert row.verdict.startswith(expected) and row.verdict.endswith("(partial: n < 10)")
    # Holm over the two tested claims, by hand: the smaller p times 2, the larger p no lower than that
    low, high = sorted(claims.p_welch)
    holm = {low: min(1.0, 2 * low), high: min(1.0, max(2 * low, high))}
    assert claims.p_holm.tolist() == pytest.approx([holm[p] for p in claims.p_welch])


@pytest.mark.parametrize("n_seeds, walls, expected", [
    ([4, 7], [1800.0, 360.0], "The 9 missing jobs would take about 3.3 core-hours"),
    ([9, 10], [1800.0, 360.0], "The 1 missing job would take about 0.5 core-hours"),
    ([4, 7], [np.nan, np.nan], "The 9 missing jobs are in cells with no finished job (not estimated)"),
    ([9, 10], [np.nan, 360.0], "The 1 missing job is in a cell with no finished job (not estimated)"),
    ([4, 7], [1800.0, np.nan], "Of the 9 missing jobs, 6 would take about 3.0 core-hours at their cells' measured "
                               "wall time per job; 3 in cells with no finished job (not estimated)"),
])
def test_completeness_line_names_what_is_estimated(n_seeds, walls, expected):
    import pandas as pd

    from brain_topokit.study.report import completeness_line

    frame = pd.DataFrame({"architecture": ["NET-46", "MLP-ARS", "NET-31"], "task": ["HalfCheetah-v4"] * 3,
                          "n_seeds": n_seeds + [10], "wall_s_per_job": walls + [60.0]})
    grid = paper_grid(seeds=10, tasks=["HalfCheetah"], architectures=["NET-46", "MLP-ARS", "NET-31"])
    line = completeness_line(frame, grid)
    short = len([n for n in n_seeds if n < 10])
    assert line.startswith(f"**Incomplete: {short} of 3 cells** have fewer than 10 seeds: NET-46 on HalfCheetah-v4 "
                           f"(n={n_seeds[0]})")
    assert expected in line


def test_completeness_line_of_a_complete_study():
    import pandas as pd

    from brain_topokit.study.report import completeness_line

    frame = pd.DataFrame({"architecture": ["NET-46", "MLP-ARS"], "task": ["HalfCheetah-v4"] * 2,
                          "n_seeds": [10, 10], "wall_s_per_job": [60.0, 30.0]})
    grid = paper_grid(seeds=10, tasks=["HalfCheetah"], architectures=["NET-46", "MLP-ARS"])
    assert completeness_line(frame, grid) == "Every cell has all 10 seeds."
    frame.loc[1, "n_seeds"] = 9
    assert completeness_line(frame, grid).startswith("**Incomplete: 1 of 2 cells**")


def test_settings_per_row_name_each_rows_source():
    """A tuned row shows its own setting, a family default its snn.tasks provenance (or that it was never
    tuned), a PPO row the zoo: checked against the defaults written in snn.tasks."""
    from brain_topokit.study.report import setting_source, settings_markdown
    from snn.tasks import get_task

    tuned = {("HalfCheetah-v4", "NET-Rand"): {"n_directions": 2, "top_directions": 1, "step_size": 0.0125,
                                             "noise": 0.08}}
    grid = paper_grid(seeds=1, tasks=["HalfCheetah", "Humanoid"],
                      architectures=["NET-46", "NET-Rand", "NET-Rand-M4", "MLP-ARS", "MLP-PPO"], tuned=tuned)
    setting, source = setting_source(grid, "HalfCheetah-v4", "NET-Rand")
    assert setting == "N=2, b=1, α=0.0125, ν=0.08" and "its own tuned setting" in source
    setting, source = setting_source(grid, "HalfCheetah-v4", "NET-Rand-M4")
    assert setting == "N=2, b=1, α=0.0125, ν=0.08" and "NET-Rand's tuned setting" in source
    raced = replace(grid, tuned_by="race")    # the same setting, picked in NET-Rand's family race
    assert setting_source(raced, "HalfCheetah-v4", "NET-Rand") == (
        "N=2, b=1, α=0.0125, ν=0.08", "its own race pick (`study paper --tuned DIR --tuned-by race`): the finalist "
        "of its family's race with the best mean on NET-Rand (Tuning fairness, confirmation stage)")
    with pytest.raises(UnknownNameError, match="tuned_by"):
        replace(grid, tuned_by="best")
    setting, source = setting_source(grid, "HalfCheetah-v4", "NET-46")
    assert setting == "N=4, b=2, α=0.02, ν=0.03"
    assert get_task("HalfCheetah-v4").provenance["snn"] in source
    assert get_task("HalfCheetah-v4").provenance["mlp"] in setting_source(grid, "HalfCheetah-v4", "MLP-ARS")[1]
    assert get_task("Humanoid-v4").provenance["snn"] in setting_source(grid, "Humanoid-v4", "NET-46")[1]
    assert get_task("Humanoid-v4").provenance["mlp"] in setting_source(grid, "Humanoid-v4", "MLP-ARS")[1]
    assert "never tuned" in setting_source(grid, "HumanoidStandup-v4", "MLP-ARS")[1]
    assert "zoo" in setting_source(grid, "Humanoid-v4", "MLP-PPO")[0]
    table = settings_markdown(grid).splitlines()
    # one line per task and (rule, setting, source): on HalfCheetah every row differs (NET-Rand tuned, its
    # variant at NET-Rand's setting); on Humanoid the three SNN rows share the snn default
    assert len(table) == 2 + 5 + 3
    assert table[-3].startswith("| Humanoid | NET-46, NET-Rand, NET-Rand-M4 | ARS | N=2, b=2, α=0.01747, ν=0.08267 |")
    assert [line.split(" | ")[1] for line in table[2:7]] == ["NET-46", "NET-Rand", "NET-Rand-M4", "MLP-ARS", "MLP-PPO"]


def test_rows_beyond_the_paper_are_marked_in_table1():
    from brain_topokit.study.report import beyond_the_paper, table1_markdown

    grid = paper_grid(seeds=1, tasks=["HalfCheetah"], architectures=["NET-46", "NET-46-M4", "NET-46-LIF", "MLP-ARS"])
    frame = table1(collect(grid, "/nonexistent-study"))
    text = table1_markdown(frame, grid)
    assert "| NET-46-M4 † |" in text and "| NET-46-LIF † |" in text and "| NET-46 |" in text and "| MLP-ARS |" in text
    assert "NET-46-M4: atlas.presets, every connectome edge among the paper's regions, with 4 LIF neurons per motor region;" in text
    assert "NIR-exact" in text and "(beyond the paper)" not in text
    assert [a for a in grid.architectures if beyond_the_paper(a)] == ["NET-46-M4", "NET-46-LIF"]


def test_the_header_names_each_familys_setting():
    """Every ARS family's setting per task, families with one setting in one entry (HalfCheetah's LSTM
    default differs from its MLP's; on Humanoid the LSTM's race chose the SNNs' setting, the MLP's another)."""
    from brain_topokit.study.report import _ars_text

    text = _ars_text(paper_grid(seeds=1, tasks=["HalfCheetah", "Humanoid"], architectures=["NET-46"]))
    assert "HalfCheetah-v4 (SNNs) N=4, b=2, α=0.02, ν=0.03" in text
    assert "HalfCheetah-v4 (LSTM) N=2, b=2, α=0.02, ν=0.042" in text
    assert "HalfCheetah-v4 (MLP) N=4, b=2, α=0.005386" in text
    assert "Humanoid-v4 (SNNs, LSTM) N=2, b=2, α=0.01747, ν=0.08267" in text
    assert "Humanoid-v4 (MLP) N=4, b=2, α=0.008674, ν=0.0907" in text
    assert "N=4, b=4" not in text.split("Humanoid-v4", 1)[1]      # no Humanoid family keeps the untuned setting
