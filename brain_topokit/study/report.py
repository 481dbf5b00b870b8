"""The study report: regenerated from whatever jobs of a grid have finished (``OUT/report/report.md``).

Sections: Table 1 as the paper prints it (final reward mean +- std over seeds per task, sparsity)
with the paper's cell beside ours; every comparison with its p-value (tests: :mod:`brain_topokit.study.stats`);
learning curves as Figures 5-7 (mean over seeds with a +-std band, x in units of 10k steps); the
motif profile of every topology next to its scores (motifs 5 and 9, which the paper discusses);
wall time per job; the gymnasium / MuJoCo versions that ran and how they differ from the paper's;
failed jobs with their errors. Figures and tables are written atomically.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass
from functools import partial
from pathlib import Path

import numpy as np

from topokit.files import write_atomic, write_text_atomic

from brain_topokit.markdown import markdown_table, save_figure
from brain_topokit.study import stats
from brain_topokit.study.carry_over import carry_over_markdown
from brain_topokit.study.confirm import confirm_markdown
from brain_topokit.study.efficiency import efficiency_text, per_step_means, study_efficiency
from brain_topokit.study.grid import (
    PAPER_ARCHITECTURES,
    REFERENCE,
    Grid,
    describe,
    is_topology,
    paper_row,
    policy_family,
    resolve,
    rule,
    tuning_row,
)
from brain_topokit.study.paper import CLAIMS, PAPER_N_SEEDS, PAPER_TASK_SPACES, paper_score, paper_task
from brain_topokit.study.run import JobRecord, current_records
from brain_topokit.study.tuning import fairness_markdown

STEP_UNIT = 10_000  # the paper's figures count training steps in units of 10k


@dataclass(frozen=True)
class StudyResults:
    """The grid and the records of its jobs found so far (done and failed), and the jobs whose record was
    trained under another configuration than the job has now (``stale``: not counted)."""

    grid: Grid
    records: tuple[JobRecord, ...]
    stale: tuple = ()

    def done(self, task: str, architecture: str) -> list[JobRecord]:
        return [r for r in self.records if r.status == "done" and r.job.task == task
                and r.job.architecture == architecture]

    def finals(self, task: str, architecture: str) -> np.ndarray:
        """Final evaluation reward of every finished seed."""
        return np.array([r.result.final_mean for r in self.done(task, architecture)], dtype=np.float64)

    @property
    def failed(self) -> list[JobRecord]:
        return [r for r in self.records if r.status == "failed"]


def collect(grid: Grid, out) -> StudyResults:
    """Read every record of ``grid``'s jobs that exists in ``out`` and was trained under the configuration
    the job has now (:func:`~brain_topokit.study.run.current_records`); a done record of another configuration
    (a default changed since) is left where it is, not counted, and its job listed in ``stale``."""
    counted, stale = current_records(grid, out)
    return StudyResults(grid, tuple(counted.values()), stale)


def _sparsity(name: str, grid: Grid):
    if not is_topology(name):
        return None, None
    g = resolve(name, grid.netrand_seed)
    return g.sparsity, g.n_edges


def table1(results: StudyResults, efficiency: dict | None = None):
    """One row per (task, architecture): the rule that trained it, seeds done (``n_seeds``) and failed,
    mean +- std (ddof 1) of the final reward, the paper's cell of the same row (``MLP-PPO`` and
    ``MLP-ARS`` both stand beside the paper's MLP), Welch p against it when the paper trained that
    row by the same rule, Welch and Mann-Whitney p against NET-46, sparsity, size, time, and the
    mean over seeds of each job's operations per step (``efficiency``: ``{job: snn.Efficiency}``,
    :func:`~brain_topokit.study.efficiency.study_efficiency`; NaN where none)."""
    import pandas as pd

    grid, rows, efficiency = results.grid, [], efficiency or {}
    for task in grid.tasks:
        ref = results.finals(task, REFERENCE) if REFERENCE in grid.architectures else np.array([])
        for arch in grid.architectures:
            finals = results.finals(task, arch)
            done = results.done(task, arch)
            row = paper_row(arch)
            paper = paper_score(task, row) if row is not None else None
            same_rule = paper is not None and paper.rule == rule(arch)  # compare like with like only
            sparsity, n_edges = _sparsity(arch, grid)
            vs_ref = arch != REFERENCE and ref.size > 0
            rows.append({
                "task": task, "architecture": arch, "rule": rule(arch), "n_seeds": finals.size,
                "seeds_failed": sum(1 for r in results.failed if r.job.task == task and r.job.architecture == arch),
                "mean": finals.mean() if finals.size else np.nan, "std": stats.sample_std(finals),
                "paper_mean": paper.mean if paper else np.nan, "paper_std": paper.std if paper else np.nan,
                "paper_n": paper.n if paper else np.nan, "paper_rule": paper.rule if paper else "",
                "p_vs_paper_welch": stats.welch_vs_summary(finals, paper.mean, paper.std, paper.n) if same_rule else np.nan,
                f"p_vs_{REFERENCE}_welch": stats.welch(finals, ref) if vs_ref else np.nan,
                f"p_vs_{REFERENCE}_mannwhitney": stats.mann_whitney(finals, ref) if vs_ref else np.nan,
                "sparsity": sparsity if sparsity is not None else np.nan,
                "n_edges": n_edges if n_edges is not None else np.nan,
                "n_params": done[0].n_params if done else np.nan,
                # the training run's own clock (summed over resumptions), not this call's: a job answered
                # from snn.score's cache took no time here
                "wall_s_per_job": float(np.mean([r.result.wall_s for r in done])) if done else np.nan,
                "train_steps_per_s": float(np.mean([r.result.steps_per_s for r in done])) if done else np.nan,
                **per_step_means([efficiency[r.job] for r in done if r.job in efficiency]),
            })
    return pd.DataFrame(rows)


def claim_verdict(relation: str, paper_significant: bool | None, higher: bool, significant: bool) -> str:
    """Whether our NET-46-vs-rival result agrees with a claim of the paper (:class:`PaperClaim`):
    ``higher`` / ``significant`` say which way our difference goes and whether our test rejects;
    ``paper_significant`` whether the paper's P is below the same level (None: it states none)."""
    if relation == "comparable":
        return ("disagrees: a significant difference (NET-46 " + ("higher)" if higher else "lower)") if significant
                else "agrees: no significant difference")
    if not higher:
        return "disagrees: NET-46 significantly lower" if significant else "opposite direction, not significant"
    if significant:
        return "agrees" if paper_significant is not False else "agrees in direction; significant here, not in the paper"
    return "agrees: higher, not significant, as in the paper" if paper_significant is False else \
        "same direction, not significant"


def claims_table(frame, alpha: float = 0.05):
    """Each of the paper's claims about NET-46 (:data:`~brain_topokit.study.paper.CLAIMS`) on the tasks of
    ``frame`` (:func:`table1`) against each of our rows that stands for the rival (``LSTM``: LSTM-PPO,
    the paper's rule, then LSTM-ARS): both means and n, Welch's two-sided p of our seeds (as in
    ``table1``) and the verdict (:func:`claim_verdict`) at ``alpha``, for ours and for the paper's P
    (stated, or for NET-Rand derived from its Table 1 cells: :meth:`PaperClaim.derived_p`). ``p_holm`` is
    Holm's step-down adjustment of ``p_welch`` over every tested claim of the table (Holm 1979); the
    verdict, like the paper, uses the unadjusted p."""
    import pandas as pd
    from statsmodels.stats.multitest import multipletests

    rows = []
    for task, cells in frame.groupby("task", sort=False):
        cells = cells.set_index("architecture")
        if REFERENCE not in cells.index:
            continue
        ref = cells.loc[REFERENCE]
        for claim in (c for c in CLAIMS if c.task == paper_task(task)):
            paper_significant = claim.paper_significant(alpha)
            ours = sorted((a for a in cells.index if a != REFERENCE and paper_row(a) == claim.rival),
                          key=lambda a: rule(a) == "ARS")  # the paper's rule first
            for arch in ours:
                row = cells.loc[arch]
                p = row[f"p_vs_{REFERENCE}_welch"]
                verdict = (f"untested (n = {int(ref['n_seeds'])} and {int(row['n_seeds'])})" if not np.isfinite(p) else
                           claim_verdict(claim.relation, paper_significant, ref["mean"] > row["mean"], p < alpha))
                if np.isfinite(p) and min(ref["n_seeds"], row["n_seeds"]) < PAPER_N_SEEDS:
                    verdict += f" (partial: n < {PAPER_N_SEEDS})"
                rows.append({"task": task, "claim": f"NET-46 {'>' if claim.relation == 'higher' else '≈'} {claim.rival}",
                             "source": claim.source, "paper_p": claim.p_text(), "ours": arch,
                             "rule": rule(arch), f"{REFERENCE}_mean": ref["mean"], f"{REFERENCE}_n": ref["n_seeds"],
                             "rival_mean": row["mean"], "rival_n": row["n_seeds"], "p_welch": p, "p_holm": np.nan,
                             "verdict": verdict})
    table = pd.DataFrame(rows)
    if len(table) and table.p_welch.notna().any():
        tested = table.p_welch.notna()
        table.loc[tested, "p_holm"] = multipletests(table.p_welch[tested], method="holm")[1]
    return table


def _cell(mean, std, n=None) -> str:
    if not np.isfinite(mean):
        return "n/a"
    text = f"{_num(mean)} ± {_num(std)}" if np.isfinite(std) else _num(mean)
    return text + (f" (n={n})" if n is not None else "")


def _num(x: float) -> str:
    return f"{x:.2f}" if abs(x) >= 1 or x == 0 else f"{x:.3g}"


def remaining_core_hours(frame, n_seeds: int) -> tuple[float, int, int]:
    """What the missing jobs would cost: ``(core-hours, jobs estimated, jobs not estimated)``, each cell's
    missing ``n_seeds - n_seeds_done`` jobs at the mean wall time of its finished ones (one job runs on one
    core); a cell with none finished cannot be estimated."""
    missing = (n_seeds - frame.n_seeds).clip(lower=0)
    known = frame.wall_s_per_job.notna()
    return (float((missing[known] * frame.wall_s_per_job[known]).sum() / 3600), int(missing[known].sum()),
            int(missing[~known].sum()))


def completeness_line(frame, grid: Grid) -> str:
    """Which cells of the table have fewer seeds than the grid asks for, how many they have, and what
    the rest would cost (:func:`remaining_core_hours`)."""
    short = frame[frame.n_seeds < len(grid.seeds)]
    if short.empty:
        return f"Every cell has all {len(grid.seeds)} seeds."
    cells = "; ".join(f"{row.architecture} on {row.task} (n={int(row.n_seeds)})" for row in short.itertuples())
    hours, estimated, unknown = remaining_core_hours(frame, len(grid.seeds))
    cost = f"would take about {hours:.1f} core-hours at their cells' measured wall time per job"
    not_estimated = f"in {'a cell' if unknown == 1 else 'cells'} with no finished job (not estimated)"
    if not unknown:
        costs = f"The {_jobs(estimated)} {cost}"
    elif not estimated:
        costs = f"The {_jobs(unknown)} {'is' if unknown == 1 else 'are'} {not_estimated}"
    else:
        costs = f"Of the {_jobs(estimated + unknown)}, {estimated} {cost}; {unknown} {not_estimated}"
    return (f"**Incomplete: {len(short)} of {len(frame)} cells** have fewer than {len(grid.seeds)} seeds: {cells}. "
            f"{costs}. Running the same study command again continues them from the committed job records.")


def stale_lines(results: StudyResults) -> list[str]:
    """Where records trained under another configuration than their job's now were left out (empty if none)."""
    if not results.stale:
        return []
    by_cell: dict[tuple[str, str], int] = {}
    for job in results.stale:
        by_cell[job.architecture, job.task] = by_cell.get((job.architecture, job.task), 0) + 1
    cells = "; ".join(f"{arch} on {task} ({n})" for (arch, task), n in sorted(by_cell.items()))
    return ["", f"**Not counted: {len(results.stale)} records trained under another configuration** than their job "
                f"has now (a default changed since): {cells}. The study command retrains them (and sets the old "
                "records aside as `*.stale`)."]


def _jobs(n: int) -> str:
    return f"{n} missing job" + ("" if n == 1 else "s")


def table1_markdown(frame, grid: Grid) -> str:
    """Table 1's layout: one row per architecture, per task ours and the paper's cell, then sparsity."""
    header = ["architecture", "rule"] + [f"{paper_task(t)} {who}" for t in grid.tasks for who in ("(ours)", "(paper)")]
    header.append("sparsity")
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    for arch in grid.architectures:
        cells = [f"{arch} †" if beyond_the_paper(arch) else arch, rule(arch)]
        for task in grid.tasks:
            row = frame[(frame.task == task) & (frame.architecture == arch)].iloc[0]
            ours = _cell(row["mean"], row["std"], int(row["n_seeds"]) if row["n_seeds"] else None)
            other = row["paper_rule"] if row["paper_rule"] and row["paper_rule"] != row["rule"] else ""
            cells += [ours, _cell(row["paper_mean"], row["paper_std"]) + (f" (by {other})" if other else "")]
        sp = frame[frame.architecture == arch]["sparsity"].iloc[0]
        cells.append(f"{sp:.3f}" if np.isfinite(sp) else "0 (dense)")
        lines.append("| " + " | ".join(cells) + " |")
    extra = [a for a in grid.architectures if beyond_the_paper(a)]
    if extra:
        lines += ["", "† Beyond the paper (no Table 1 row of Wang et al. 2024 to compare with): "
                  + "; ".join(f"{a}: {describe(a, grid.netrand_seed).removesuffix(' (beyond the paper)')}" for a in extra)
                  + "."]
    return "\n".join(lines)


def beyond_the_paper(name: str) -> bool:
    """Whether study row ``name`` is one of ours, not one of the paper's Table 1 rows or their stand-ins
    (motor populations, the LIF-hidden family, select candidates, the authors' own NET-46 files)."""
    return name not in PAPER_ARCHITECTURES


def plot_curves(results: StudyResults, task: str, ax=None, architectures=None):
    """Figure 5-7 style: mean evaluation reward over seeds with a +-std band, x in 10k steps, of
    ``architectures`` (default: all of the grid's; each keeps its colour from the grid's order)."""
    import matplotlib.pyplot as plt

    ax = ax or plt.subplots(figsize=(6.4, 4))[1]
    for i, arch in enumerate(results.grid.architectures):
        done = results.done(task, arch)
        if not done or (architectures is not None and arch not in architectures):
            continue
        end = min(r.result.eval_steps[-1] for r in done)
        grid_x = np.linspace(0, end, 60)
        curves = np.stack([np.interp(grid_x, r.result.eval_steps, r.result.eval_mean) for r in done])
        mean, std = curves.mean(0), curves.std(0)
        ax.plot(grid_x / STEP_UNIT, mean, color=f"C{i}", label=f"{arch} (n={len(done)})")
        ax.fill_between(grid_x / STEP_UNIT, mean - std, mean + std, color=f"C{i}", alpha=0.18)
    ax.set(xlabel="training steps (x 10k)", ylabel="evaluation reward (10 noise-free episodes)" if
           results.grid.protocol.eval_episodes == 10 else
           f"evaluation reward ({results.grid.protocol.eval_episodes} noise-free episodes)", title=task)
    if ax.lines:
        ax.legend(fontsize=8, frameon=False)
    else:
        ax.text(0.5, 0.5, "no finished job yet", ha="center", va="center", transform=ax.transAxes)
    return ax


FIGURE5 = ("NET-31", "NET-46", "NET-49")  # Wang et al. 2024, Figure 5: the three connectome networks


def plot_figure5(results: StudyResults):
    """Wang et al. 2024's Figure 5 layout: NET-31, NET-46 and NET-49 (those in the grid), one panel per task."""
    import matplotlib.pyplot as plt

    tasks = results.grid.tasks
    fig, axes = plt.subplots(1, len(tasks), figsize=(4.2 * len(tasks), 3.6), squeeze=False)
    for task, ax in zip(tasks, axes[0]):
        plot_curves(results, task, ax=ax, architectures=FIGURE5)
        ax.set_ylabel("evaluation reward" if ax is axes[0][0] else "")
    fig.tight_layout()
    return fig


def motif_table(results: StudyResults, nulls: int = 1000, seed: int = 0):
    """Per topology: counts, z-scores and credible frequencies of motifs 5 and 9 (1000 uniform
    random nulls by default) beside its final reward per task; and the profiles themselves."""
    import pandas as pd

    from topokit.motifs import motif_profile

    grid, rows, profiles = results.grid, [], []
    for arch in grid.architectures:
        if not is_topology(arch):
            continue
        g = resolve(arch, grid.netrand_seed)
        prof = motif_profile(g.to_graph(), nulls=nulls, seed=seed)
        profiles.append(prof)
        row = {"architecture": arch, "what": describe(arch, grid.netrand_seed), "n_nodes": g.n_nodes,
               "n_edges": g.n_edges}
        for m in (5, 9):
            row[f"m{m}_count"] = int(prof.counts[m - 1])
            row[f"m{m}_z"] = float(prof.z[m - 1])
            row[f"m{m}_credible"] = float(prof.credible_frequency[m - 1])
        for task in grid.tasks:
            finals = results.finals(task, arch)
            row[f"{paper_task(task)}_mean"] = finals.mean() if finals.size else np.nan
        rows.append(row)
    return pd.DataFrame(rows), profiles


def _write_text(path: Path, text: str) -> None:
    write_text_atomic(path, text)


def versionsmarkdown_table(grid: Grid) -> str:
    """Which gymnasium / MuJoCo versions ran, each task's spaces next to the paper's -v2 ones, and why."""
    import gymnasium
    import mujoco

    from snn.tasks import get_task

    lines = [f"gymnasium {gymnasium.__version__}, MuJoCo {mujoco.__version__} (the `mujoco` bindings).", "",
             "| task (paper) | paper env | obs, act (paper) | env that ran | obs, act (ran) |", "|---|---|---|---|---|"]
    for task in grid.tasks:
        paper_env, p_obs, p_act = PAPER_TASK_SPACES.get(paper_task(task), ("?", "?", "?"))
        with warnings.catch_warnings():  # gymnasium flags -v4 as out of date; the text below says why it is used
            warnings.simplefilter("ignore", DeprecationWarning)
            obs, act = get_task(task).spaces()
        lines.append(f"| {paper_task(task)} | {paper_env} | {p_obs}, {p_act} | {task} | {obs}, {act} |")
    lines += ["", "Why not the paper's environments: its `-v2` MuJoCo tasks need mujoco-py (MuJoCo 1.5-2.1), which is "
              "no longer maintained and not installed here; gymnasium 1.x ships `-v4` (same model files and rewards as "
              "`-v2`/`-v3`, on the `mujoco` bindings) and `-v5`. Humanoid and HumanoidStandup observe 376 values "
              "in `-v2`/`-v4` and 348 in `-v5`, which leaves out 28 entries that are constant (the world body's "
              "inertia, velocity and external force, and the root joint's actuator force). `-v4` is the default "
              "(`--gym-version v5` for the maintained versions). The external contact forces (`cfrc_ext`) may differ "
              "too: mujoco-py 2.x reported them as zeros (a known gym issue), current MuJoCo computes them. "
              "MountainCarContinuous-v0 has no MuJoCo and is the paper's environment."]
    return "\n".join(lines)


#: Where each row's hyperparameters come from (``snn.tasks``, ``snn.sb3``), task by task.
TUNING_TEXT = (
    "Where the rows' settings come from, task by task (each row's setting and its source: the table below). "
    "MountainCarContinuous: three tuning plans (next section). On the report's seeds the per-row winners of "
    "the first two (the mean over 3 tuning seeds for every ARS row; `tuning-mc-min`, the worst of 5) helped "
    "one row and hurt others, failing on seeds the tuning seeds never showed (docs/study/tuning*/report_runs). "
    "The first plan's confirmation stage kept the SNN rows' shared N = 4, b = 2, α 0.02, ν 0.3 (each row's "
    "best missed the flag on other rows) and gave MLP-ARS and LSTM-ARS their trial 13. The third, "
    "`tuning-mc-wide`, offers N up to 16 and noise from 0.01 (MountainCar's episodes end at the flag, so a "
    "larger N still leaves many updates). Its race on 3 fresh seeds chose settings that then missed the flag "
    "on a third to a half of the report's seeds (tuning-mc-wide/report_runs), so its candidates were raced "
    "again on 10 fresh seeds, 1110-1119, which decided: the SNN rows N = 4, b = 2, α 0.0172, ν 0.150 "
    "(NET-46's trial 12; 90.8 over 40 runs against the old setting's 86.4), MLP-ARS N = 8, b = 8, α 0.0152, "
    "ν 0.0212 (trial 14), LSTM-ARS kept its trial 13. HalfCheetah: every ARS row "
    "was tuned by the same plan (16 trials, 300k steps, 3 tuning seeds, successive halving); a family's "
    "default is the setting with the best mean over all its rows' tuning seeds among those each row ran on "
    "every seed: for the four SNN rows the enqueued N = 4, b = 2, α 0.02, ν 0.03, for MLP-ARS and LSTM-ARS "
    "(one row each) their best trial; then a confirmation stage raced each family's default and 4 of its best trials on "
    "every row of the family on 3 fresh seeds (below): it kept the SNN and MLP defaults and gave LSTM-ARS its trial 1 "
    "(N = 2, b = 2, α 0.02, ν 0.042) instead of the plan's best. Humanoid: the same plan for every SNN row, then their race "
    "on 3 fresh seeds (below). Ranked by the mean over the four rows, as the races had been, it chose NET-31's trial 13 "
    "(492 over 12 runs against the old default's 388), the candidate the three brain rows liked best: NET-Rand scored "
    "368 there, and on the report's seeds NET-Rand at NET-49's trial 14 scored 514 ± 60 against 390 at trial 13 "
    "(docs/study/tuning/sensitivity). Since a family default of three brain rows and one random row decides Table 1's "
    "brain-vs-random comparison, every SNN race is now ranked by kind (`--weighting kinds`: the mean of the brain "
    "rows' mean and NET-Rand's); raced again that way (trial 13 the incumbent, a fifth challenger in the freed slot) "
    "Humanoid's chose NET-31's trial 19 (N = 2, b = 2, α 0.0175, ν 0.083; 493 by kind, 543 over 12 runs: brain rows "
    "582-604, NET-Rand 392; against trial 13, paired +51, 95% CI -8 to 111), while MountainCar's and HalfCheetah's "
    "kept their SNN defaults. MLP-ARS's Humanoid plan and race gave it its "
    "trial 19 (N = 4, b = 2, α 0.0087, ν 0.091; 533 on the race's 3 seeds against the old default's 263), LSTM-ARS's "
    "its trial 1, the SNN default enqueued as every plan's second point (513 against 432). HumanoidStandup: the ARS "
    "paper's Humanoid step and noise with N = b = 4, untuned, for every ARS row (HumanoidStandup is not in the ARS "
    "paper). MLP-PPO and "
    "LSTM-PPO take rl-baselines3-zoo's hyperparameters, tuned by the zoo's authors for the zoo's own "
    "training budgets, not for this protocol: a PPO plan of the same trials costs ~15 core-hours on "
    "MountainCar and ~33 on HalfCheetah here, more than this machine has given it. What that leaves open: "
    "where a PPO row at the zoo's settings already scores significantly above NET-46 (HalfCheetah and "
    "HumanoidStandup, claims table below), tuning it would not turn the verdict in NET-46's favour, since a "
    "plan starts from the zoo's entry (its trial 0) and replaces it only by a setting that scores higher on "
    "the tuning seeds; the verdicts it can change are MountainCar's, where the zoo's MLP-PPO fails on some "
    "seeds, and Humanoid's, where the PPO rows are higher but not significantly, so those plans come first. "
    "`topokit study paper --tuned DIR` trains each row at its own best trial instead (a variant row such as "
    "NET-46-M4 at its row's), and with `--tuned-by race` at its own pick in its family's race (the finalist with "
    "its best mean on that row; `picked_by` in the confirmation table).")


def tuning_sections(out, results: StudyResults) -> list[str]:
    """The fairness table of ``OUT/tuning`` and of every other tuning folder ``OUT/tuning-*`` (another
    plan, e.g. a failure-aware objective), one after the other, each with what its report runs showed
    (:func:`~brain_topokit.study.carry_over.carry_over_markdown`) and its confirmation stage
    (:func:`~brain_topokit.study.confirm.confirm_markdown`)."""
    folders = [Path(out) / "tuning"] + sorted(Path(out).glob("tuning-*"))
    parts = []
    for folder in folders:
        if folder.name != "tuning":
            parts += [f"### Plan `{folder.name}`", ""]
        parts += [fairness_markdown(folder), ""]
        for extra in (confirm_markdown(folder), carry_over_markdown(folder, results)):
            if extra:
                parts += [extra, ""]
    return parts


def setting_source(grid: Grid, task: str, architecture: str) -> tuple[str, str]:
    """One row's optimiser setting on a task and where it comes from: its own tuned setting
    (``--tuned``), its family's default with that default's provenance (``snn.tasks``), an untuned
    default, or rl-baselines3-zoo's hyperparameters (the PPO rows)."""
    from snn.tasks import get_task

    family = policy_family(architecture, grid.netrand_seed)
    if rule(architecture) != "ARS":
        return ("rl-baselines3-zoo's entry for the task (`snn.sb3.ZOO_HYPERPARAMETERS`)",
                "the zoo's authors, for the zoo's own budgets; not tuned for this protocol")
    a = grid.row_ars(task, architecture, family)
    setting = ars_label(a)
    if grid.tuned_fields(task, architecture) is not None:
        row = tuning_row(architecture)
        owner = "its own" if row == architecture else f"{row}'s"
        if grid.tuned_by == "race":
            return setting, (f"{owner} race pick (`study paper --tuned DIR --tuned-by race`): the finalist of its family's "
                             f"race with the best mean on {row} (Tuning fairness, confirmation stage)")
        return setting, f"{owner} tuned setting (`study paper --tuned`): the best trial of {row}'s plan (Tuning fairness)"
    where = get_task(task).provenance_of(family)
    overrides = f"; overridden here: {', '.join(f'{k}={v:g}' for k, v in grid.ars)}" if grid.ars else ""
    return setting, (f"the {family} default of `snn.tasks`: {where}" if where else
                     f"the {family} default of `snn.tasks`, never tuned") + overrides


def ars_label(a) -> str:
    """``N=.., b=.., α=.., ν=..`` of an ARSConfig (4 significant digits)."""
    return f"N={a.n_directions}, b={a.top_directions}, α={a.step_size:.4g}, ν={a.noise:.4g}"


def settings_markdown(grid: Grid) -> str:
    """Which setting trained each row of Table 1 on each task, and where it comes from (:func:`setting_source`):
    one line per task and (rule, setting, source), naming its rows in the grid's order."""
    lines = ["| task | rows | rule | setting | source |", "|---|---|---|---|---|"]
    for task in grid.tasks:
        groups: dict[tuple, list[str]] = {}
        for architecture in grid.architectures:
            groups.setdefault((rule(architecture), *setting_source(grid, task, architecture)), []).append(architecture)
        lines += [f"| {paper_task(task)} | {', '.join(rows)} | {how} | {setting} | {source} |"
                  for (how, setting, source), rows in groups.items()]
    return "\n".join(lines)


def _ars_text(grid: Grid) -> str:
    per_task = []
    for task in grid.tasks:
        groups: dict = {}   # families sharing a setting share its entry
        for family, label in (("snn", "SNNs"), ("mlp", "MLP"), ("lstm", "LSTM")):
            groups.setdefault(grid.ars_config(task, family), []).append(label)
        for a, labels in groups.items():
            per_task.append(f"{task} ({', '.join(labels)}) {ars_label(a)}"
                            + (f", survival bonus {a.reward_shift:g} removed in training" if a.reward_shift else ""))
        for _, arch, _ in (t for t in grid.tuned if t[0] == task):
            a = grid.row_ars(task, arch)
            own = "race pick" if grid.tuned_by == "race" else "tuned setting"
            per_task.append(f"{task} {arch} (its own {own}, see Tuning fairness) {ars_label(a)}")
    source = "each task's defaults (`snn.tasks`) with " + ", ".join(f"{k}={v:g}" for k, v in grid.ars) \
        if grid.ars else "each task's defaults (`snn.tasks`)"
    return f"{source}: " + "; ".join(per_task) + " (2N episodes per update)"


def write_report(grid: Grid, out, *, report_dir=None, nulls: int = 1000, motifs: bool = True) -> Path:
    """Write ``report.md`` (default ``OUT/report/``) with its PNGs and CSVs from the finished jobs."""
    results = collect(grid, out)
    folder = Path(report_dir) if report_dir is not None else Path(out) / "report"
    folder.mkdir(parents=True, exist_ok=True)
    efficiency = study_efficiency(results, folder / "efficiency.json")
    frame = table1(results, efficiency)
    claims = claims_table(frame)
    for name, table in (("table1.csv", frame), ("claims.csv", claims)):
        write_atomic(folder / name, partial(table.to_csv, index=False))
    p = grid.protocol
    n_done = sum(r.status == "done" for r in results.records)
    parts = ["# Study report: Wang et al. 2024, Table 1 and Figures 5-7", "",
             f"Jobs finished: {n_done} of {len(grid.jobs())} ({len(results.failed)} failed). Seeds "
             f"{list(grid.seeds)}; {p.steps} training steps per job, an evaluation of {p.eval_episodes} "
             f"noise-free episodes every {p.eval_every} steps, at most {p.max_episode_steps} steps per episode "
             f"(the paper: {PAPER_N_SEEDS} seeds, 300k steps, 10 episodes every 10k). Optimiser: ARS V2-t, "
             f"{_ars_text(grid)}. Score = the last evaluation's mean reward; mean ± sample std "
             "(ddof 1) over seeds. MLP-ARS and LSTM-ARS are sized to NET-46's parameter count on each task; "
             "MLP-PPO and LSTM-PPO are trained by stable-baselines3 under the same protocol (the optimiser above does not apply).", "",
             "## Table 1", "", table1_markdown(frame, grid), "", completeness_line(frame, grid), *stale_lines(results),
             "",
             "Sparsity = 1 − edges / (n(n − 1)) of our topology (`LayeredGraph.sparsity`; the paper's column says "
             "0.61 for both SNNs). The paper's 16 cells ship in `brain_topokit/study/data/wang2024_table1.csv` "
             "(Wang et al. 2024, Table 1); NET-31 and NET-49 have none (\"n/a\"). The paper trained its MLP by PPO "
             "and its LSTM by BPTT; our `MLP-PPO` (stable-baselines3 PPO) and `LSTM-PPO` (sb3-contrib RecurrentPPO, "
             "truncated BPTT inside PPO) rows are trained that way (PPO and RecurrentPPO with rl-baselines3-zoo's tuned hyperparameters "
             "for the task, `snn.sb3.ZOO_HYPERPARAMETERS`, one environment stepped), "
             "and `MLP-ARS` / `LSTM-ARS` are the same kinds of network trained by our ARS, sized to NET-46. A "
             "paper cell trained by another rule than our row is marked \"by RULE\" and not tested against.", "",
             TUNING_TEXT, "",
             "### Settings per row", "",
             "The optimiser setting that trained each row's jobs and its provenance (ARS: N directions, the b "
             "best of them, step size α, noise ν; 300k steps per job):", "",
             settings_markdown(grid), "",
             "## Tuning fairness", "", *tuning_sections(out, results),
             *efficiency_text(frame, efficiency),
             "## The paper's claims", "",
             "Each claim the paper makes about NET-46 (Figure 5, Table 1, Section 4.4 with its P-values; "
             "`brain_topokit/study/data/wang2024_claims.csv`) against each of our rows standing for the rival, the "
             "paper's rule first. Test: Welch's two-sided t-test of our seeds at 0.05, no correction (the paper "
             "does not say which test gave its P). Verdict: \"agrees\" when our difference has the claim's "
             "direction and the same significance as the paper's P (a claim without a P counts as one of "
             "significance). `p_holm`: the same p after Holm's correction over all the tested claims of this table "
             "(statsmodels `multipletests`), for a reader who asks which differences survive a correction for "
             "multiple comparisons.", "",
             markdown_table(claims) if len(claims) else "No NET-46 result to compare yet.", "",
             f"NET-Rand is one random graph (`--netrand-seed {grid.netrand_seed}`; the paper also drew one), trained "
             "with every seed, so a NET-46-vs-NET-Rand verdict is about that draw, not about random graphs in "
             "general: `topokit.controls` and `topokit.net_rand(seed=k)` give a fresh draw per seed for that "
             "question (the learner's ablations, docs/learner/report.md).", "",
             "With n and m seeds the exact two-sided Mann-Whitney p (in the next table) cannot go below "
             "2 / C(n + m, n): 0.1 for 3 vs 3 seeds, 0.0079 for 5 vs 5, 1.1e-5 for 10 vs 10.", "",
             "## Comparisons", "",
             f"`p_vs_paper_welch`: Welch's t-test of our seeds against the paper's mean ± std with its n = "
             f"{PAPER_N_SEEDS} (scipy `ttest_ind_from_stats`, `equal_var=False`). `p_vs_{REFERENCE}_welch` / "
             f"`_mannwhitney`: our seeds of each architecture against our {REFERENCE} seeds, Welch's t-test and the "
             "two-sided Mann-Whitney U test. No correction for multiple comparisons; with few seeds these tests "
             "have little power.", "",
             markdown_table(frame[["task", "architecture", "rule", "n_seeds", "seeds_failed", "mean", "std", "paper_mean",
                              "paper_std", "p_vs_paper_welch", f"p_vs_{REFERENCE}_welch",
                              f"p_vs_{REFERENCE}_mannwhitney"]]), "", "(all columns: [table1.csv](table1.csv))", "",
             "## Learning curves (Figures 5-7)", ""]
    if any(a in grid.architectures for a in FIGURE5):
        save_figure(plot_figure5(results), folder / "figure5.png")
        parts += ["Figure 5 (the paper's claim: NET-46 above NET-31 and NET-49 on every task):", "",
                  "![Figure 5: NET-31, NET-46 and NET-49 on every task](figure5.png)", "", "Every architecture, per task:", ""]
    for task in grid.tasks:
        name = f"curves_{task}.png"
        save_figure(plot_curves(results, task).figure, folder / name)
        parts += [f"![learning curves on {task}]({name})", ""]
    if motifs and any(is_topology(a) for a in grid.architectures):
        mframe, profiles = motif_table(results, nulls=nulls)
        from topokit.motifs import compare_profiles

        save_figure(compare_profiles(profiles).plot().figure, folder / "motifs.png")
        parts += ["## Motif profiles and scores", "",
                  f"Motif 5 (the feed-forward loop, 030T) and motif 9 (the 3-cycle, 030C), which the paper "
                  f"discusses with its Figure 3G-I, of every topology against {nulls} uniform random graphs of the "
                  "same size (`topokit.motif_profile`): count, z-score and credible frequency (frequency × (1 − P)), "
                  "beside the mean final reward per task, so whether the topologies richer in them score better can "
                  "be read off. The figure shows all 13 classes.", "", markdown_table(mframe), "", "![motif profiles](motifs.png)", ""]
    parts += ["## Wall time per job", "",
              markdown_table(frame[["task", "architecture", "n_seeds", "n_params", "wall_s_per_job",
                               "train_steps_per_s"]]), "",
              "Wall time per job = the training run's own clock, evaluations included (they do not count as "
              "training steps), summed over resumptions; the machine was shared with other work, so these are "
              "upper bounds.", "",
              "## Environments", "", versionsmarkdown_table(grid), ""]
    if results.failed:
        parts += ["## Failed jobs", "", "| job | error |", "|---|---|"]
        parts += [f"| {r.job.label} | {str(r.error).replace('|', '/')} |" for r in results.failed]
        parts += ["", "Failed jobs are retried the next time the study runs."]
    path = folder / "report.md"
    _write_text(path, "\n".join(parts) + "\n")
    return path
