"""Table 1's efficiency columns: operations and energy per environment step of every finished job
(:mod:`snn.efficiency`), cached beside the report (``efficiency.json``) so the report regenerates from
the job records quickly.

An ARS job is rebuilt from its record (the policy the study trains for the job, :func:`snn.scoring.prepare`
with :func:`~brain_topokit.study.run.score_arguments`, checked against the record's configuration; the
record's final parameters and normaliser) and counted over the first :data:`EPISODES` episodes of its
evaluation (:func:`snn.measure`: deterministic, so counting once is enough). An SB3 job (MLP-PPO,
LSTM-PPO) keeps no parameters in its record; its MACs follow from the architecture alone
(:func:`snn.sb3_layer_macs`) and it has no spikes. The cache is keyed by the job's configuration hash
(the record's ``config_hash``, which fixes its final parameters) and is recomputed whole when
:data:`EPISODES` or :data:`COUNT_VERSION` changes.
"""

from __future__ import annotations

from functools import cache
from pathlib import Path

import numpy as np

from topokit.errors import ConstraintError

from brain_topokit.study.grid import Grid
from brain_topokit.study.run import JobRecord, score_arguments

EPISODES = 2        # evaluation episodes counted per ARS job
COUNT_VERSION = 1   # what snn.efficiency counts; a change recomputes the cache
#: Table 1's efficiency columns: per row, the mean over its seeds of each job's totals per step
EFFICIENCY_COLUMNS = ("spikes_per_step", "synops_per_step", "macs_per_step", "energy_per_step_nj")


def per_step_means(counts) -> dict:
    """Mean over jobs (``snn.Efficiency`` each) of every :data:`EFFICIENCY_COLUMNS` total (NaN without any)."""
    return {c: float(np.mean([np.sum(e.spikes) if c == "spikes_per_step" else getattr(e, c) for e in counts]))
            if counts else np.nan for c in EFFICIENCY_COLUMNS}


@cache
def _study_entry(grid: Grid, task: str, architecture: str):
    """The policy the study trains for ``architecture`` on ``task`` (:func:`snn.scoring.prepare`), built once."""
    from snn.scoring import prepare

    args = score_arguments(grid, task, architecture, [])
    (entry,) = prepare(args["graphs"], task, ars=args["ars"], snn_options=args["snn_options"],
                       baseline_params=args["baseline_params"])
    return entry


def record_policy(record: JobRecord, grid: Grid):
    """The trained policy of an ARS job's record: the policy the study builds for the job, the record's
    final parameters and normaliser (an :class:`snn.TrainedPolicy`)."""
    from snn.policy_file import TrainedPolicy

    job, result = record.job, record.result
    entry = _study_entry(grid, job.task, job.architecture)
    if entry.policy.config() != result.config["policy"]:
        raise ConstraintError(f"{job.label}: the policy this code builds differs from the one its record trained "
                              "(a default or the code changed); rerun the study to retrain the job")
    if result.theta.size != entry.policy.n_params:
        raise ConstraintError(f"{job.label}: its record holds {result.theta.size} parameters, the policy has "
                              f"{entry.policy.n_params}; rerun the study to retrain the job")
    return TrainedPolicy(entry.policy, result.theta, result.obs_mean, result.obs_std, job.task, seed=job.seed,
                         config=result.config)


def job_efficiency(record: JobRecord, grid: Grid):
    """Operations per step of one finished job (an :class:`snn.Efficiency`), or None when its record
    holds no trained policy to count (no ``policy`` in its configuration)."""
    from snn.efficiency import Efficiency, measure, sb3_layer_macs
    from snn.sb3 import SB3_BASELINES
    from snn.tasks import get_task

    policy = record.result.config.get("policy")
    if policy is None:
        return None
    if policy.get("kind") in SB3_BASELINES:
        macs = sb3_layer_macs(policy, *get_task(record.job.task).spaces())
        zeros = [0.0] * len(macs)
        return Efficiency(tuple(macs), zeros, zeros, [float(m) for m in macs.values()])
    return measure(record_policy(record, grid), EPISODES)


def study_efficiency(results, path, *, progress: bool = True) -> dict:
    """``{job: Efficiency}`` of every done job of ``results`` (a :class:`StudyResults`), read from the
    cache at ``path`` or counted (:func:`job_efficiency`) and written back (only the study's jobs kept)."""
    from tqdm.auto import tqdm

    from topokit.files import read_checked_json, write_checked_json

    from snn.efficiency import Efficiency
    from snn.training import config_hash

    path = Path(path)
    stamp = {"count_version": COUNT_VERSION, "episodes": EPISODES}
    try:
        stored = read_checked_json(path)
    except (FileNotFoundError, ValueError):
        stored = {}
    cached = stored.get("jobs", {}) if all(stored.get(k) == v for k, v in stamp.items()) else {}
    done = [r for r in results.records if r.status == "done"]
    out, jobs = {}, {}
    for record in tqdm(done, desc="efficiency", unit="job", disable=not progress):
        key = config_hash(record.result.config)
        if key in cached:
            counts = Efficiency.from_dict(cached[key])
        else:
            counts = job_efficiency(record, results.grid)
            if counts is None:
                continue
        out[record.job] = counts
        jobs[key] = {"job": record.job.label, **counts.to_dict()}
    if jobs != cached:
        write_checked_json(path, {**stamp, "jobs": jobs})
    return out


def _hidden_share(efficiency: dict, task: str, architecture: str) -> float:
    """Mean over seeds of the hidden (conductance) layer's share of a spiking row's MACs."""
    shares = [e.macs[e.layers.index("hidden")] / e.macs_per_step for job, e in efficiency.items()
              if job.task == task and job.architecture == architecture and "hidden" in e.layers]
    return float(sum(shares) / len(shares)) if shares else float("nan")


def _versus(row, ref, share: float, p: float, alpha: float = 0.05) -> str:
    """One task's sentence: NET-46 (``ref``) against MLP-ARS (``row``) at the reward each reaches, the
    reward difference judged by Welch's ``p`` at ``alpha``."""
    energy = ref.energy_per_step_nj / row.energy_per_step_nj
    reward = ref["mean"] / row["mean"]
    higher = p < alpha and ref["mean"] > row["mean"]
    lower = p < alpha and ref["mean"] < row["mean"]
    if energy < 1:
        verdict = ("a trade-off: less energy per step for a significantly lower reward" if lower else
                   "more efficient: less energy per step for no less reward")
    elif higher:
        verdict = (f"a trade-off: more energy per step for a significantly higher reward ({reward:.2f}x the reward for "
                   f"{energy:.2f}x the energy, so {'more' if reward > energy else 'less'} reward per nJ)")
    else:
        verdict = "less efficient: more energy per step for no more reward"
    return (f"{row.task}: NET-46 reaches {ref['mean']:.2f} with {ref.synops_per_step:.0f} synaptic events and "
            f"{ref.macs_per_step:.0f} MACs per step ({ref.energy_per_step_nj:.2f} nJ; {share:.1%} of its MACs are "
            f"the conductance layer's), MLP-ARS {row['mean']:.2f} with {row.macs_per_step:.0f} MACs "
            f"({row.energy_per_step_nj:.2f} nJ): {energy:.2f}x the energy per step, rewards "
            f"{'significantly' if p < alpha else 'not significantly'} different (Welch p = {p:.3g}); {verdict}.")


def efficiency_text(frame, efficiency: dict) -> list[str]:
    """The report's efficiency section (Markdown lines): the columns of every row of Table 1 (``frame``,
    :func:`~brain_topokit.study.report.table1`) and, per task, NET-46 against the same-size MLP-ARS."""
    from brain_topokit.markdown import markdown_table
    from brain_topokit.study.grid import REFERENCE
    from snn.efficiency import E_ADD_PJ, E_MULT_PJ, energy_nj

    counted = frame[np.isfinite(frame.energy_per_step_nj)]
    if counted.empty:
        return []
    lines = ["## Efficiency: operations and energy per environment step", "",
             f"Per job, mean over the steps of its first {EPISODES} noise-free evaluation episodes (the record's final "
             "parameters, `snn.measure`); per row, the mean over its seeds. `synops_per_step`: synaptic events, every "
             "spike of a LIF neuron (in any of the 6 solver unfolds of a step) times the neuron's fan-out, one "
             "accumulate each; `macs_per_step`: dense multiply-accumulates, one per weight used (a synapse out of a "
             "leaky integrator of the conductance layer once per unfold, the SNN's input and readout projections, an "
             "MLP's or LSTM's weight matrices once per step; the PPO rows' actors from their architecture alone, "
             "`snn.sb3_layer_macs`). Energy per step = "
             f"{E_ADD_PJ:g} pJ x synops + {E_ADD_PJ + E_MULT_PJ:g} pJ x MACs: Horowitz (ISSCC 2014, \"Computing's energy "
             f"problem\"), 45 nm, 32-bit float add {E_ADD_PJ:g} pJ and multiply {E_MULT_PJ:g} pJ, an event one add, a "
             "MAC a multiply and an add. Biases, nonlinearities, neuron state updates and memory access are not "
             "counted for any row. Per job and layer: `efficiency.json`, keyed by the job's configuration hash; a job "
             "missing from it is counted when the report is written (`topokit study paper --report-only`), and "
             "deleting it counts every job again.", "",
             markdown_table(counted[["task", "architecture", "rule", "mean", *EFFICIENCY_COLUMNS]]
                            .rename(columns={"mean": "final_reward"}), digits=2), ""]
    versus, ratios, events = [], [], 0.0
    for task, cells in counted.groupby("task", sort=False):
        cells = cells.set_index("architecture")
        if REFERENCE in cells.index and "MLP-ARS" in cells.index:
            ref, row = cells.loc[REFERENCE], cells.loc["MLP-ARS"]
            ratios.append(ref.energy_per_step_nj / row.energy_per_step_nj)
            events = max(events, float(energy_nj(ref.synops_per_step, 0)))
            versus.append(_versus(row, ref, _hidden_share(efficiency, task, REFERENCE), row[f"p_vs_{REFERENCE}_welch"]))
    if versus:
        more = sum(r > 1 for r in ratios)
        lines += [f"Is {REFERENCE} more efficient than the MLP of its parameter count trained by the same ARS "
                  "(MLP-ARS), at the reward each reaches? Per task:", "", *(f"- {v}" for v in versus), "",
                  f"{REFERENCE} spends more energy per step than MLP-ARS on {more} of {len(ratios)} tasks "
                  f"({min(ratios):.2f}x to {max(ratios):.2f}x). Its spikes are cheap (at most {events:.2f} nJ of "
                  "synaptic events per step), but its hidden layer of leaky integrators is not event-driven: each "
                  "synapse out of it conducts a graded current in every solver unfold, one MAC per synapse and unfold, "
                  "where the MLP spends one MAC per weight and step. A network spiking throughout (no graded layer) would "
                  "pay for its events alone.", ""]
    return lines
