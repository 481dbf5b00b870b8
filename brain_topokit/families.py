"""How much does topology matter? The three-family design of issue 32 (``topokit variance``).

Families of topologies, every one trained with the same seeds (paired):

- ``brain``: every default ``topokit.select`` candidate of the shipped connectome (or the first
  ``select_top``) and NET-31/46/49, or the topologies a user gives;
- ``degree``: one degree-preserving rewiring of each (``net_rand(g, null_model="degree")``, seed
  :data:`NULL_SEED`), named ``<name> degree``;
- ``uniform``: one uniform NET-Rand draw of each (``net_rand(g)``: G(n, m) with the same layers and
  edge count), named ``<name> uniform``.

Protocol: the paper's 300k training steps with a lighter evaluation schedule during training
(default: 2 noise-free episodes every 50k steps, the learning curve of the record), then a final
evaluation of ``final_episodes`` (default 10) noise-free episodes of the final policy
(:func:`snn.play`: the final parameters and normaliser, the training evaluation's seeds). Its mean is
the job's ``reward``.

Records: each finished job leaves ``OUT/jobs/<task>/<topology>/seed<k>-<fingerprint>.json``
(:func:`brain_topokit.study.run.record_path`, written by ``write_job_record``, read back by
``read_job_record``, checksummed): the reward and the final returns, the learning curve, the
configuration with its hash (:func:`snn.training.config_hash`, the key of :func:`snn.score`'s cache),
the versions; not the parameters (those stay with the checkpoints in the job cache, ``OUT/cache`` by
default), so a record is ~3 kB and meant to be committed. The same command on any machine reuses every
record trained under the configuration the job has now (a record of another configuration, e.g. after
a default changed, is moved aside as ``*.stale`` and the job reruns) and trains the rest; jobs run
seed-major, so a run stopped early holds the whole design with fewer seeds.

Report (:func:`write_report`), from the records alone: ``OUT/rewards.csv`` (``task, topology, family,
seed, reward``), ``OUT/variance.json`` (per task the keys of :data:`VARIANCE_KEYS`, from
:func:`brain_topokit.variance.variance_components`), ``OUT/profiles.png`` (performance profiles,
:func:`brain_topokit.aggregate.performance_profiles`), ``OUT/fit.csv`` (the structure -> reward regression
of :func:`brain_topokit.structure.fit` on these jobs, from the features in ``OUT/features.csv`` that the
training command writes once per topology), ``OUT/paired.json`` (brain minus each null paired by the
brain topology it was drawn from, :func:`brain_topokit.paired.paired_contrasts`: the check that leans on
neither normality nor the mixed model) and ``OUT/report.md``.
"""

from __future__ import annotations

import json
import time
import traceback
import warnings
from dataclasses import asdict, dataclass, replace
from functools import partial
from pathlib import Path

import numpy as np

from topokit.errors import ConstraintError

from brain_topokit.paired import null_name, paired_contrasts
from brain_topokit.study.grid import Job
from brain_topokit.study.run import read_job_record, record_path, set_aside_stale, write_job_record
from snn.tasks import Protocol
from snn.training import ALGORITHM_VERSION, config_hash

FAMILIES = ("brain", "degree", "uniform")
NULL_SEED = 0            # net_rand seed of every null
FINAL_EPISODES = 10      # the paper's evaluation: 10 noise-free episodes
#: the paper's budget with the lighter evaluation schedule during training (2 episodes every 50k steps)
PROTOCOL = Protocol(steps=300_000, eval_every=50_000, eval_episodes=2)
#: what ``OUT/variance.json`` holds per task (issue 32's contract)
VARIANCE_KEYS = ("between_topology_sd", "between_topology_sd_ci", "icc", "icc_ci", "contrasts",
                 "seeds_for_80pct_power", "n_topologies", "n_seeds", "method")
#: one NET-46 job's wall time on one core at the paper's protocol (300k steps, 10 evaluation episodes
#: every 10k: more evaluation than this design's), docs/study/report.md "Wall time per job"
SECONDS_PER_JOB = {"MountainCarContinuous-v0": 31.1, "HalfCheetah-v4": 60.1, "Humanoid-v4": 229.2,
                   "HumanoidStandup-v4": 532.1}


def brain_topologies(select_top: int | None = None) -> dict:
    """``{name: LayeredGraph}``: the default ``topokit.select`` candidates of the shipped connectome
    (the first ``select_top``, default all) and NET-31/46/49."""
    from topokit.selection import select

    from atlas import presets

    candidates = select(presets.shipped_connectome()).candidates[:select_top]
    return {**{c.layered.name: c.layered for c in candidates}, **{n: presets.preset(n) for n in presets.PRESETS}}


def family_topologies(brain: dict) -> dict:
    """``{name: (family, LayeredGraph)}``: each brain topology, its degree-preserving rewiring and its
    uniform NET-Rand draw (see the module docstring)."""
    from topokit.netrand import net_rand

    out = {}
    for name, graph in brain.items():
        out[name] = ("brain", graph)
        for family, model in (("degree", "degree"), ("uniform", "erdos_renyi")):
            label = null_name(name, family)
            out[label] = (family, net_rand(graph, null_model=model, seed=NULL_SEED, name=label))
    return out


@dataclass(frozen=True)
class FamilyDesign:
    """Topologies (``{name: (family, LayeredGraph)}``) x tasks x paired seeds under one protocol."""

    topologies: dict
    tasks: tuple[str, ...]
    seeds: tuple[int, ...]
    protocol: Protocol = PROTOCOL
    final_episodes: int = FINAL_EPISODES
    ars: tuple[tuple[str, float], ...] = ()   # ARSConfig fields overriding each task's default

    def fingerprint(self) -> str:
        """Short hash of what makes a record reusable beyond its configuration: protocol, final episodes, ARS overrides."""
        return config_hash({"protocol": asdict(self.protocol), "final_episodes": self.final_episodes,
                            "ars": sorted(self.ars), "null_seed": NULL_SEED})[:10]

    def jobs(self) -> tuple[Job, ...]:
        """Every job, seed-major (seed 0 of every task and topology first)."""
        return tuple(Job(t, name, s) for s in self.seeds for t in self.tasks for name in self.topologies)

    def settings(self) -> dict:
        """What ``OUT/settings.json`` guards (:func:`brain_topokit.folder_settings.check_same_flags`): one folder, one setting."""
        from snn.tasks import get_task

        return {"protocol": asdict(self.protocol), "final_episodes": self.final_episodes, "null_seed": NULL_SEED,
                "algorithm_version": ALGORITHM_VERSION, "ars_overrides": dict(sorted(self.ars)),
                "ars_snn": {t: asdict(replace(get_task(t).ars_for("snn"), **dict(self.ars))) for t in self.tasks}}


def core_hours(jobs, seconds_per_job: dict | None = None) -> float | None:
    """Core-hours of ``jobs`` at ``seconds_per_job[task]`` (e.g. :func:`measured_seconds_per_job`), else at
    one NET-46 job's measured wall time (:data:`SECONDS_PER_JOB`); None when a task has neither."""
    seconds = {**SECONDS_PER_JOB, **(seconds_per_job or {})}
    if any(j.task not in seconds for j in jobs):
        return None
    return sum(seconds[j.task] for j in jobs) / 3600


def measured_seconds_per_job(records, at_least: int = 5) -> dict[str, float]:
    """``{task: median wall seconds}`` of the done ``records`` (``JobRecord``, e.g. :attr:`DesignState.done`)
    of every task with at least ``at_least`` of them: what a design's next jobs will cost on this machine,
    roughly."""
    walls: dict[str, list[float]] = {}
    for r in records:
        walls.setdefault(r.job.task, []).append(float(r.wall_s))
    return {task: float(np.median(w)) for task, w in walls.items() if len(w) >= at_least}


def _prepare(design: FamilyDesign, task: str) -> dict:
    """``{name: snn.scoring.Entry}``: every topology's policy on ``task``, built once."""
    from snn.scoring import prepare

    entries = prepare({n: g for n, (_, g) in design.topologies.items()}, task, ars=dict(design.ars) or None)
    return {e.name: e for e in entries}


def _record(job: Job, family: str, protocol: Protocol, final_episodes: int, **fields) -> dict:
    from snn.policy_file import software_versions

    return {"job": asdict(job), "family": family, "protocol": asdict(protocol), "final_episodes": final_episodes, "algorithm_version": ALGORITHM_VERSION, "versions": software_versions(),
            "finished_at": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()), "error": None, "traceback": None,
            "result": None, "config_hash": None, **fields}


def run_job(item) -> dict:
    """One job: train it through :func:`snn.score`'s cache, then the final evaluation; its record."""
    from snn.playback import play
    from snn.policy_file import TrainedPolicy
    from snn.scoring import run_planned

    job, family, entry, protocol, final_episodes, cache_dir, workers = item
    start = time.perf_counter()
    try:
        result = run_planned((entry,), job.task, {entry.name: [job.seed]}, protocol=protocol, workers=workers,
                             cache_dir=cache_dir, progress=False)[entry.name, job.seed]
        eval_start = time.perf_counter()
        final = play(TrainedPolicy(entry.policy, result.theta, result.obs_mean, result.obs_std, job.task,
                                   seed=job.seed, config=result.config), final_episodes).returns
    except Exception as exc:  # a job's failure is data: recorded, the run goes on, a rerun retries it
        return _record(job, family, protocol, final_episodes, status="failed", wall_s=time.perf_counter() - start,
                       error=f"{type(exc).__name__}: {exc}", traceback=traceback.format_exc())
    return _record(job, family, protocol, final_episodes, status="done", wall_s=result.wall_s + time.perf_counter() - eval_start,
                   reward=float(np.mean(final)), final_returns=[float(r) for r in final],
                   result={**result.to_dict(), "theta": None}, n_params=int(result.theta.size),
                   config_hash=config_hash(result.config))


@dataclass(frozen=True)
class DesignState:
    """Where a design stands in an output folder (:func:`design_state`): ``pending`` jobs (no current done
    record), each ``(job, family, entry)``; ``stale`` record paths (done, but under another configuration
    than the job has now: a default or the code changed; :func:`run_design` sets them aside and retrains
    them); ``done``, every readable done record, stale ones included (for :func:`measured_seconds_per_job`)."""

    total: int
    pending: tuple
    stale: tuple[Path, ...]
    done: tuple

    @property
    def current(self) -> int:
        """Jobs with a done record of the configuration they have now."""
        return self.total - len(self.pending)


def design_state(design: FamilyDesign, out) -> DesignState:
    """Read every record of ``design`` in ``out`` once and sort its jobs (see :class:`DesignState`);
    moves nothing but damaged records (``*.corrupt``)."""
    out, pending, stale, done = Path(out), [], [], []
    for task in design.tasks:
        entries = _prepare(design, task)
        for job in (j for j in design.jobs() if j.task == task):
            entry, path = entries[job.architecture], record_path(out, design, job)
            record = read_job_record(path)
            if record is not None and record.status == "done":
                done.append(record)
                if config_hash(record.result.config) == config_hash(_job_config(entry, task, job.seed, design)):
                    continue
                stale.append(path)
            pending.append((job, design.topologies[job.architecture][0], entry))
    return DesignState(len(design.jobs()), tuple(pending), tuple(stale), tuple(done))


def run_design(design: FamilyDesign, out, *, state: DesignState | None = None, jobs: int = 1, workers: int = 1,
               backend: str = "processes", cache_dir=None, progress: bool = True) -> dict:
    """Train every job of ``design`` without a current record in ``out`` (``state``, default
    :func:`design_state`; stale records are set aside as ``*.stale``, with one warning); returns
    ``{"done": n, "trained": n, "failed": [error, ...]}`` of this call."""
    from tqdm.auto import tqdm

    from snn.jobs import run_jobs

    out = Path(out)
    state = state or design_state(design, out)
    set_aside_stale(state.stale, out / "jobs")
    cache_dir = str(cache_dir or out / "cache")
    pending = [(job, family, entry, design.protocol, design.final_episodes, cache_dir, workers)
               for job, family, entry in state.pending]
    failed = []
    with tqdm(total=state.total, initial=state.current, desc="variance", unit="job", disable=not progress) as bar:
        for index, data, error in run_jobs(run_job, pending, backend=backend, jobs=jobs, cpus_per_job=workers):
            job, family = pending[index][:2]
            if error is not None:
                data = _record(job, family, design.protocol, design.final_episodes, status="failed", wall_s=0.0,
                               error=f"{error.message}; rerun the same command to retry")
            write_job_record(record_path(out, design, job), data)
            if data["status"] == "failed":
                failed.append(f"{job.label}: {data['error']}")
                bar.write(f"FAILED {failed[-1]}")
            bar.update()
    return {"done": state.total - len(failed), "trained": len(pending) - len(failed), "failed": failed}


def _job_config(entry, task: str, seed: int, design: FamilyDesign) -> dict:
    from snn.scoring import job_config
    from snn.tasks import get_task

    return job_config(entry, get_task(task), seed, design.protocol, "ars", {})


# --- the report, from the records alone -------------------------------------------------------------

def read_records(out) -> list[dict]:
    """Every done record under ``OUT/jobs`` (``*.stale`` and ``*.corrupt`` ones set aside are not read)."""
    from topokit.files import read_checked_json

    records = []
    for path in sorted((Path(out) / "jobs").glob("*/*/seed*.json")):
        try:
            data = read_checked_json(path)
        except ValueError as exc:  # DamagedFileError: the training command moves it aside and retrains it
            raise ConstraintError(f"{exc}; run the training command again (it sets the record aside and retrains "
                                  "the job)") from None
        if data.get("status") == "done":
            records.append(data)
    return records


def rewards_table(records):
    """``task, topology, family, seed, reward``: one row per done record, sorted."""
    import pandas as pd

    rows = [(r["job"]["task"], r["job"]["architecture"], r["family"], r["job"]["seed"], r["reward"]) for r in records]
    frame = pd.DataFrame(rows, columns=["task", "topology", "family", "seed", "reward"])
    return frame.sort_values(["task", "family", "topology", "seed"], ignore_index=True)


def headline(task: str, c: dict) -> str:
    """The task's sentence: ``topology explains X% (95% CI a-b%) of the reward variance; brain-derived
    minus degree-preserving: d (CI)``, from its :func:`~brain_topokit.variance.variance_components` entry."""
    lo, hi = (100 * v for v in c["icc_ci"])
    line = f"{task}: topology explains {100 * c['icc']:.0f}% (95% CI {lo:.0f}-{hi:.0f}%) of the reward variance"
    d = c["contrasts"].get("brain-degree")
    if d is not None:
        line += (f"; brain-derived minus degree-preserving: {d['estimate']:.4g} "
                 f"(95% CI {d['ci_low']:.4g} to {d['ci_high']:.4g})")
    return line


def paper_contrast(task: str) -> float | None:
    """The paper's NET-46 minus NET-Rand final reward on ``task`` (Table 1), None where it has no row."""
    from brain_topokit.study.paper import TABLE1

    name = task.rsplit("-", 1)[0]
    if (name, "NET-46") not in TABLE1 or (name, "NET-Rand") not in TABLE1:
        return None
    return TABLE1[name, "NET-46"].mean - TABLE1[name, "NET-Rand"].mean


def power_rows(frame, components: dict) -> list[dict]:
    """Per task and effect (the paper's NET-46 - NET-Rand contrast; a between-topology SD of 10% of the
    mean reward): seeds per topology and topologies per family for 80% power, this design's power."""
    from brain_topokit.variance import power

    rows = []
    for task, c in components.items():
        effects = [("SD = 10% of the mean reward", {"sd_fraction": 0.1})]
        if paper_contrast(task) is not None:
            effects.insert(0, ("the paper's NET-46 - NET-Rand", {"contrast": paper_contrast(task)}))
        for label, effect in effects:
            p = power(frame, components={task: c}, **effect)[task]
            rows.append({"task": task, "effect": label, "size": next(iter(p["effect"].values())),
                         "seeds_per_topology": p["seeds_per_topology"],
                         "topologies_per_family": p["topologies_per_family"], "power_of_this_design": p["power_of_pilot"]})
    return rows


def _profile_figure(frame, path: Path) -> Path:
    import matplotlib.pyplot as plt

    from brain_topokit.aggregate import performance_profiles
    from brain_topokit.markdown import save_figure

    fig, ax = plt.subplots(figsize=(5.5, 3.6))
    for family, part in performance_profiles(frame).groupby("family"):
        ax.plot(part.tau, part.fraction, label=family)
    ax.set(xlabel="normalised score tau (min-max per task)", ylabel="fraction of topologies with score > tau",
           title="performance profiles, all tasks", ylim=(0, 1.02))
    ax.legend()
    return save_figure(fig, path)


def write_report(out, *, draws: int = 300, seed: int = 0) -> Path:
    """``OUT/rewards.csv``, ``OUT/variance.json``, ``OUT/profiles.png`` and ``OUT/report.md`` from the
    records in ``OUT/jobs`` (``draws`` bootstrap draws of the variance intervals). ``variance.json`` is
    :func:`~brain_topokit.variance.variance_components` of ``rewards.csv`` (same ``draws`` and ``seed``)
    over the tasks whose model is identified; the others are named in the report with the reason."""
    import pandas as pd

    from topokit.files import write_atomic, write_text_atomic

    from brain_topokit.aggregate import aggregate_metrics
    from brain_topokit.markdown import markdown_table
    from brain_topokit.variance import VarianceWarning, check_table, design, variance_components

    out = Path(out)
    records = read_records(out)
    if not records:
        raise ConstraintError(f"{out / 'jobs'} holds no finished job; train some first (the same command without "
                              "--report-only)")
    frame = rewards_table(records)
    write_atomic(out / "rewards.csv", partial(frame.to_csv, index=False))
    unfitted = {}
    for task in sorted(frame.task.unique()):
        try:  # is the model identified? (its warnings come from variance_components below)
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", VarianceWarning)
                design(check_table(frame), task)
        except ConstraintError as exc:
            unfitted[task] = str(exc)
    fitted = frame[~frame.task.isin(unfitted)]
    components = variance_components(fitted, draws=draws, seed=seed) if len(fitted) else {}
    write_text_atomic(out / "variance.json", json.dumps(
        {t: {k: c[k] for k in VARIANCE_KEYS} for t, c in components.items()}, indent=2))
    settings_path = out / "settings.json"
    settings = json.loads(settings_path.read_text()) if settings_path.is_file() else {}
    commands = settings.pop("commands", [])
    protocol = settings.get("protocol") or records[0]["protocol"]
    wall = sum(r["wall_s"] for r in records) / 3600
    lines = ["# How much does topology matter?", "",
             "Made by (the commands that trained the jobs, in order):", "", *[f"    {c}" for c in commands], "",
             f"Regenerate from the records alone: `topokit variance --out {out} --report-only`.", "",
             f"Design: families {', '.join(FAMILIES)} (each brain topology, one degree-preserving rewiring of it, one "
             f"uniform NET-Rand draw of it; `brain_topokit/families.py`), the same seeds for every topology. Protocol: "
             f"{protocol['steps']:,} training steps, {protocol['eval_episodes']} noise-free evaluation episodes every "
             f"{protocol['eval_every']:,} steps during training, then a final evaluation of "
             f"{records[0]['final_episodes']} noise-free episodes whose mean is the job's reward. "
             f"{len(records)} finished jobs, {wall:.1f} core-hours of training and evaluation.", "",
             "## Headline", "", *[f"- {headline(t, c)}" for t, c in components.items()],
             *[f"- {t}: not estimable yet ({why})" for t, why in unfitted.items()], ""]
    if components:
        table = pd.DataFrame([{"task": t, "topologies": c["n_topologies"], "seeds": c["n_seeds"],
                               "between_topology_sd": c["between_topology_sd"],
                               "sd_ci": "{:.4g}-{:.4g}".format(*c["between_topology_sd_ci"]), "icc": c["icc"],
                               "icc_ci": "{:.3f}-{:.3f}".format(*c["icc_ci"]),
                               **{f"{k} (CI; p)": f"{v['estimate']:.4g} ({v['ci_low']:.4g} to {v['ci_high']:.4g}; "
                                  f"p {v['p']:.3g})" for k, v in c["contrasts"].items()},
                               "seeds_for_80pct_power": c["seeds_for_80pct_power"]} for t, c in components.items()])
        lines += ["## Variance components", "", markdown_table(table.astype(object).fillna("")), "",
                  *[f"- {t}: {c['method']}." for t, c in components.items()], "",
                  "## Power", "", "Seeds per topology (at this design's topologies per family) and topologies per "
                  "family (at its seeds) for 80% power at the 5% level; None: not reachable that way.", "",
                  markdown_table(pd.DataFrame(power_rows(frame, components)).astype(object).fillna("None")), "",
                  "Smallest effects this run rules out at 95%: "
                  + "; ".join(f"{t}: a between-topology SD above {c['between_topology_sd_ci'][1]:.4g}, "
                              + ", ".join(f"{k} outside [{v['ci_low']:.4g}, {v['ci_high']:.4g}]"
                                          for k, v in c["contrasts"].items())
                              for t, c in components.items()) + ".", ""]
    paired = paired_contrasts(frame, seed=seed)
    write_text_atomic(out / "paired.json", json.dumps(paired, indent=2))
    if paired:
        rows = [{"task": t, "contrast": k, "pairs": v["pairs"], "mean (95% CI)":
                 f"{v['mean']:.4g} ({v['ci_low']:.4g} to {v['ci_high']:.4g})", "median": v["median"],
                 "brain wins": f"{v['wins']} of {v['pairs']}", "p (Wilcoxon)": v["p_wilcoxon"]}
                for t, by in paired.items() for k, v in by.items()]
        lines += ["## Paired by brain topology (no normality, no mixed model)", "",
                  "Each null is drawn from one brain topology and trained on the same seeds: per pair, the brain "
                  "topology's mean reward minus its null's over the seeds both have (`brain_topokit.paired`, "
                  "`paired.json`); the mean over pairs with a 95% BCa bootstrap interval over pairs (10,000 "
                  "resamples), the two-sided Wilcoxon signed-rank test of the pair differences.", "",
                  markdown_table(pd.DataFrame(rows)), ""]
    if "brain" in set(frame.family):
        agg = aggregate_metrics(frame, seed=seed)
        rows = [{"metric": f"IQM {f}", **v} for f, v in agg["iqm"].items()]
        rows += [{"metric": f"P(improvement) {k}", **v} for k, v in agg["probability_of_improvement"].items()]
        _profile_figure(frame, out / "profiles.png")
        lines += ["## Across tasks (rliable's aggregate metrics)", "",
                  f"Scores: {agg['normalisation']}; 95% stratified-bootstrap intervals ({agg['draws']} draws, topologies "
                  "resampled within task and family).", "", markdown_table(pd.DataFrame(rows)), "",
                  "![performance profiles](profiles.png)", ""]
    lines += feature_regression_lines(frame, out)
    write_text_atomic(out / "report.md", "\n".join(lines))
    return out / "report.md"


def feature_regression_lines(frame, out: Path, *, permutations: int = 2000) -> list[str]:
    """The report's "Structure -> reward" section: :func:`brain_topokit.structure.fit` (reward on each
    feature, cluster-robust by topology, permutation p, Holm per task) over every job of the rewards
    table, the features from ``OUT/features.csv`` (written by the training command); ``OUT/fit.csv``.
    No section when the features file is missing."""
    import pandas as pd

    from topokit.files import write_atomic

    from brain_topokit import structure
    from brain_topokit.markdown import markdown_table

    path = out / "features.csv"
    if not path.is_file():
        return []
    fitted = structure.fit(frame, pd.read_csv(path), permutations=permutations, response="reward")
    write_atomic(out / "fit.csv", partial(fitted.to_csv, index=False))
    if fitted.empty:
        return []
    shown = fitted[["task", "feature", "slope_sd", "p_permutation", "p_holm", "n_jobs", "n_topologies"]]
    return ["## Structure -> reward at this budget", "",
            "The regression of `topokit structure` on these jobs (`brain_topokit.structure.fit`): per task and "
            "feature, OLS of the standardised reward on the standardised feature over every job of every family, "
            f"standard errors clustered by topology, a permutation p ({permutations} shuffles of the feature across "
            "topologies, seeds kept with their topology) and Holm's correction over the task's features. Features "
            "(`features.csv`): the credible frequency of each of the 13 motifs against 1000 G(n, m) nulls, "
            "density, E/I ratio, sizes, input and motor counts, input -> motor path lengths.", "",
            *[f"- {line}" for line in structure.claims(fitted)], "",
            markdown_table(shown.sort_values(["task", "p_permutation"])), "", "(all columns: [fit.csv](fit.csv))", ""]
