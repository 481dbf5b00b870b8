"""Does a row's tuned setting carry over to the report's seeds? (issue 31: tuning fairness)

A tuning plan picks each row's best trial by its mean over a few tuning seeds; with most trials pruned
after one seed, that best is partly luck of those seeds (a winner's curse). A plan's folder keeps
*report runs*, each row's best trial trained on the report's seeds under the study's protocol:
``<plan>/report_runs/<task>/<row>/seed<k>-<fingerprint>.json`` (study job records). Per task and row
with report runs, :func:`carry_over` sets beside each other the best trial's mean over the tuning seeds
(the plan's objective: the mean, or the worst seed; from its summary), the report runs' final rewards, and Table 1's row on the same seeds (the setting
Table 1 trains now: a shared or family default), with the paired t-test of report runs minus Table 1
(:func:`scipy.stats.ttest_rel`, two-sided; none where the two are the same runs).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from brain_topokit.study.grid import Job
from brain_topokit.study.run import read_job_record
from brain_topokit.study.tuning import read_summaries


def report_runs(folder) -> dict[tuple[str, str], dict[int, float]]:
    """``{(task, row): {seed: final reward}}`` of the done records under ``folder/report_runs``."""
    out: dict[tuple[str, str], dict[int, float]] = {}
    for path in sorted(Path(folder, "report_runs").glob("*/*/seed*.json")):
        record = read_job_record(path)
        if record is not None and record.status == "done":
            job: Job = record.job
            out.setdefault((job.task, job.architecture), {})[job.seed] = float(record.result.final_mean)
    return out


def carry_over(folder, results) -> list[dict]:
    """One row per (task, row) with report runs in tuning plan ``folder``: ``tuning_value`` (the best
    trial's value in the plan, its objective over the tuning seeds), ``report_mean``/``report_std`` (its report runs), ``table1_mean`` (Table 1's
    row on the same seeds, from ``results``: :class:`~brain_topokit.study.report.StudyResults`), ``n`` (seeds
    both have), ``difference`` (report runs minus Table 1) and ``p_paired``."""
    from scipy import stats

    summaries = read_summaries(folder)
    rows = []
    for (task, arch), runs in sorted(report_runs(folder).items()):
        table1 = {r.job.seed: float(r.result.final_mean) for r in results.done(task, arch)}
        seeds = sorted(set(runs) & set(table1))
        if len(seeds) < 2:
            continue
        a, b = np.array([runs[s] for s in seeds]), np.array([table1[s] for s in seeds])
        best = (summaries.get((task, arch)) or {}).get("best") or {}
        same = bool(np.array_equal(a, b))
        rows.append({"task": task, "row": arch, "best_trial": best.get("trial"), "tuning_value": best.get("value"),
                     "n": len(seeds), "report_mean": a.mean(), "report_std": a.std(ddof=1), "table1_mean": b.mean(),
                     "difference": a.mean() - b.mean(),
                     "p_paired": None if same else float(stats.ttest_rel(a, b).pvalue)})
    return rows


def carry_over_markdown(folder, results) -> str:
    """:func:`carry_over` as a markdown paragraph and table (empty when the plan has no report runs)."""
    import pandas as pd

    from brain_topokit.markdown import markdown_table

    rows = carry_over(folder, results)
    if not rows:
        return ""
    frame = pd.DataFrame(rows).astype(object).fillna("the same runs")
    return ("What each row's best trial did on the report's seeds (`report_runs/`, the study's protocol), beside "
            "Table 1's row on the same seeds; paired t, two-sided (`brain_topokit.study.carry_over`). "
            "`tuning_value` is the plan's objective over the tuning seeds (its mean or worst seed); far above `report_mean`, "
            "it is the tuning seeds' optimism about the trial they picked.\n\n"
            + markdown_table(frame))
