"""Write docs/learner/report.md (issue 12): tuning history and parameter importances (optuna), the
chosen defaults, the report runs, the ablations with effect sizes and confidence intervals, learning
curves. Reads only committed files: experiments/learner/results/ (tune.db, final.jsonl,
ablations/*.jsonl) and bench/results/snn*.json. The fANOVA importances need scikit-learn (optuna's
FanovaImportanceEvaluator imports it).

    python tools/learner_report.py            # from the repository root, with the package installed
"""
from __future__ import annotations

import json
import sys
import warnings
from collections import defaultdict
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / "experiments" / "learner" / "results"
DOCS = ROOT / "docs" / "learner"
COMMAND = "python tools/learner_report.py"
ABLATION_ORDER = ("NET-46", "shuffled", "degree", "uniform", "dense")
ABLATION_TEXT = {
    "NET-46": "NET-46 (the paper's model, every connectome edge among its 46 regions)",
    "shuffled": "NET-46's edges and signs, weights permuted over its edges (`topokit.shuffle_weights`)",
    "degree": "degree-preserving NET-Rand: every node's in/out-degree kept (`net_rand(null_model=\"degree\")`)",
    "uniform": "uniform NET-Rand, the paper's: G(n, m) on NET-46's nodes (`net_rand(null_model=\"erdos_renyi\")`)",
    "dense": "a complete digraph, 8 input + 20 hidden + 2 motor neurons, 870 synapses (`topokit.dense_like`)",
}


def _lines(path: Path) -> list[dict]:
    return [json.loads(line) for line in path.read_text().splitlines() if line.strip()] if path.exists() else []


def _fmt(x: float, digits: int = 1) -> str:
    return f"{x:.{digits}f}" if np.isfinite(x) else "n/a"


def _table(header: list[str], rows: list[list]) -> str:
    import pandas as pd

    from brain_topokit.markdown import markdown_table

    return markdown_table(pd.DataFrame(rows, columns=header))


# --- statistics -------------------------------------------------------------------------------------

def compare(a: np.ndarray, b: np.ndarray) -> dict:
    """``a`` against ``b`` (independent seeds): difference of means with Welch's 95% CI and p (scipy),
    Hedges' g with a 95% BCa bootstrap CI (scipy.stats.bootstrap, 2000 resamples, seed 0), Mann-Whitney p."""
    from scipy import stats

    welch = stats.ttest_ind(a, b, equal_var=False)
    ci = welch.confidence_interval(0.95)

    def hedges_g(x, y, axis=-1):
        nx, ny = x.shape[axis], y.shape[axis]
        pooled = np.sqrt(((nx - 1) * x.var(axis=axis, ddof=1) + (ny - 1) * y.var(axis=axis, ddof=1)) / (nx + ny - 2))
        return (x.mean(axis=axis) - y.mean(axis=axis)) / pooled * (1 - 3 / (4 * (nx + ny) - 9))

    boot = stats.bootstrap((a, b), hedges_g, n_resamples=2000, method="BCa", random_state=0, vectorized=True)
    return {"diff": a.mean() - b.mean(), "ci": (ci.low, ci.high), "p_welch": welch.pvalue,
            "g": hedges_g(a, b), "g_ci": (boot.confidence_interval.low, boot.confidence_interval.high),
            "p_mw": stats.mannwhitneyu(a, b, alternative="two-sided").pvalue}


# --- sections ---------------------------------------------------------------------------------------

def tuning_section() -> list[str]:
    import optuna

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    storage = f"sqlite:///{RESULTS / 'tune.db'}"
    parts = ["## Tuning history (optuna)", "",
             "Studies in `experiments/learner/results/tune.db` (TPE, sampler seed 0, median pruning on the learning curve; "
             "every architecture of a round got the same space, trials and budget per trial; tuning seeds 1000+, "
             "never the report seeds 0-9; see `docs/learner/findings.md` for the spaces). Importance: optuna's "
             "fANOVA (`optuna.importance.get_param_importances`, evaluator seed 0) over the completed trials "
             f"(optuna {optuna.__version__}, scikit-learn {_version('scikit-learn')}: fANOVA's random forest differs "
             "between scikit-learn releases, so do the importances). **With 3-8 completed "
             "trials per study these importances are indicative only.**", ""]
    rows = []
    for name in optuna.get_all_study_names(storage):
        study = optuna.load_study(study_name=name, storage=storage)
        complete = [t for t in study.trials if t.state == optuna.trial.TrialState.COMPLETE]
        pruned = sum(t.state == optuna.trial.TrialState.PRUNED for t in study.trials)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            importance = (optuna.importance.get_param_importances(
                study, evaluator=optuna.importance.FanovaImportanceEvaluator(seed=0)) if len(complete) >= 2 else {})
        best = study.best_trial if complete else None
        rows.append([f"`{name}`", len(study.trials), len(complete), pruned,
                     _fmt(best.value) if best else "n/a",
                     ", ".join(f"{k}={v:.3g}" if isinstance(v, float) else f"{k}={v}" for k, v in sorted(best.params.items())) if best else "",
                     ", ".join(f"{k} {v:.2f}" for k, v in importance.items())])
    parts += [_table(["study", "trials", "complete", "pruned", "best (tuning seeds)", "best parameters", "importance"], rows), ""]
    return parts


def defaults_section() -> list[str]:
    from snn.tasks import TASKS, get_task, updates_within

    labels = {"snn": "SNN", "mlp": "MLP", "lstm": "LSTM", "linear": "linear"}
    rows = []
    for task_id in TASKS:
        task = get_task(task_id)
        groups = defaultdict(list)   # families sharing one default and its provenance share a row
        for family in labels:
            groups[task.ars_for(family), task.provenance_of(family)].append(labels[family])
        for (a, provenance), families in groups.items():
            rows.append([task_id, " / ".join(families), a.n_directions, a.top_directions,
                         f"{a.step_size:g}", f"{a.noise:g}", f"{a.reward_shift:g}",
                         f"{updates_within(a, 300_000, task.max_episode_steps):.1f}",
                         provenance or "never tuned (`snn.errors.UntunedDefaultWarning`)"])
    return ["## Chosen defaults (`snn.tasks`, per task and policy family)", "",
            _table(["task", "family", "N", "b", "step size α", "noise ν", "reward shift", "updates in 300k steps",
                    "provenance (`Task.provenance_of`)"], rows), "",
            "Updates = 300k / (2 N × the episode limit): at least 30 everywhere (`tests/snn/test_defaults.py`); "
            "`snn.train` warns (`FewUpdatesWarning`) below 10.", ""]


def report_runs_section() -> list[str]:
    runs = defaultdict(list)
    for r in _lines(RESULTS / "final.jsonl"):
        runs[r["task"], r["tag"], r["arch"]].append(r)
    rows = []
    for (task, tag, arch), rs in sorted(runs.items()):
        finals = np.array([r["final"] for r in sorted(rs, key=lambda r: r["seed"])])
        a = rs[0]["ars"]
        rows.append([task, f"`{tag}`", arch, f"N={a['n_directions']}, b={a['top_directions']}, α={a['step_size']:.3g}, ν={a['noise']:.3g}",
                     len(finals), f"{finals.mean():.1f} ± {finals.std(ddof=1):.1f}", f"{finals.std(ddof=1) / abs(finals.mean()):.2f}",
                     f"{(finals >= 90).sum()}/{len(finals)}" if task.startswith("Mountain") else ""])
    return ["## Report runs (the paper's protocol, seeds 0-9; `experiments/learner/results/final.jsonl`)", "",
            "300k steps, 10 noise-free evaluation episodes every 10k, score = the last evaluation; mean ± sample "
            "std over seeds. The NET-Rand rows predate the shared rewiring engine (its bits changed since; the "
            "ablations below use the current one).", "",
            _table(["task", "run", "architecture", "ARS", "n", "final", "std / mean", "seeds ≥ 90"], rows), ""]


def ablation_section(task: str, figure_name: str) -> list[str]:
    from statsmodels.stats.multitest import multipletests

    records = _lines(RESULTS / "ablations" / f"{task}.jsonl")
    if not records:
        return [f"### {task}", "", "No ablation run yet (`python experiments/learner/ablations.py " + task + "`).", ""]
    by_variant = defaultdict(dict)
    for r in records:
        by_variant[r["variant"]][r["seed"]] = r
    ref = by_variant.get("NET-46", {})
    ref_finals = np.array([ref[s]["final"] for s in sorted(ref)])
    rows, comparisons = [], []
    for variant in ABLATION_ORDER:
        runs = by_variant.get(variant, {})
        if not runs:
            continue
        finals = np.array([runs[s]["final"] for s in sorted(runs)])
        row = [variant, ABLATION_TEXT[variant], len(finals), f"{finals.mean():.1f} ± {finals.std(ddof=1):.1f}" if len(finals) > 1 else _fmt(finals.mean())]
        if variant != "NET-46" and len(finals) >= 3 and len(ref_finals) >= 3:
            c = compare(ref_finals, finals)
            comparisons.append((len(rows), c))
            row += [f"{c['diff']:+.1f} [{c['ci'][0]:+.1f}, {c['ci'][1]:+.1f}]", f"{c['g']:+.2f} [{c['g_ci'][0]:+.2f}, {c['g_ci'][1]:+.2f}]",
                    f"{c['p_welch']:.3g}", f"{c['p_mw']:.3g}", ""]
        else:
            row += ["", "", "", "", ""]
        rows.append(row)
    if comparisons:
        holm = multipletests([c["p_welch"] for _, c in comparisons], method="holm")[1]
        for (index, _), p in zip(comparisons, holm):
            rows[index][-1] = f"{p:.3g}"
    seeds = sorted({r["seed"] for r in records})
    ars = records[0]["ars"]
    power = ""
    if len(ref_finals) >= 3:
        from statsmodels.stats.power import TTestIndPower

        n = len(ref_finals)
        d = TTestIndPower().solve_power(nobs1=n, alpha=0.05, power=0.8, ratio=1.0)
        pooled = np.sqrt(np.mean([np.var([r["final"] for r in runs.values()], ddof=1) for runs in by_variant.values()
                                  if len(runs) > 1]))
        power = (f" What these seeds can resolve: with n = {n} a side, a two-sided t-test at 0.05 has 80% power only "
                 f"for d >= {d:.2f} (statsmodels `TTestIndPower`), about {d * pooled:.0f} reward at the variants' "
                 f"pooled std ({pooled:.0f}).")
    parts = [f"### {task}", "",
             f"Seeds {seeds[0]}-{seeds[-1]} (n per row in the table); every variant trained by the same ARS, the task's SNN "
             f"default (N={ars['n_directions']}, b={ars['top_directions']}, α={ars['step_size']:g}, ν={ars['noise']:g}); "
             "control k drawn with seed k and trained with seed k. Difference = NET-46 minus the control, with "
             "Welch's 95% CI; Hedges' g with a 95% BCa bootstrap CI (2000 resamples); p: Welch's t-test and the "
             "two-sided Mann-Whitney U test; Holm: Welch p adjusted over this task's four comparisons (statsmodels)."
             + power, "",
             _table(["variant", "what it is", "n", "final (mean ± std)", "NET-46 − variant [95% CI]", "Hedges' g [95% CI]",
                     "p (Welch)", "p (Mann-Whitney)", "p (Holm)"], rows), "",
             f"![learning curves of the ablations on {task}]({figure_name})", ""]
    _plot_curves(by_variant, task, DOCS / figure_name)
    return parts


def _plot_curves(by_variant, task: str, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")  # a script, not library code: it owns its backend
    import matplotlib.pyplot as plt
    from scipy import stats

    fig, ax = plt.subplots(figsize=(7, 4))
    for variant in ABLATION_ORDER:
        runs = by_variant.get(variant, {})
        curves = [runs[s]["curve"] for s in sorted(runs)]
        if not curves:
            continue
        length = min(map(len, curves))
        y = np.array([c[:length] for c in curves])
        x = np.array(runs[min(runs)]["eval_steps"][:length]) / 1000
        mean = y.mean(axis=0)
        ax.plot(x, mean, label=f"{variant} (n={len(curves)})")
        if len(curves) > 1:
            half = stats.t.ppf(0.975, len(curves) - 1) * y.std(axis=0, ddof=1) / np.sqrt(len(curves))
            ax.fill_between(x, mean - half, mean + half, alpha=0.15)
    ax.set(xlabel="training steps (thousands)", ylabel="evaluation reward", title=f"{task}: mean over seeds, 95% t-interval")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def throughput_section() -> list[str]:
    found = [json.loads(p.read_text()) for p in (ROOT / "bench" / "results").glob("snn*.json")]
    found = [d for d in found if "throughput" in d]
    if not found:
        return []
    data = max(found, key=lambda d: d["machine"]["date"])  # the latest of python -m bench.snn [--perf-only]
    t = data["throughput"]
    return ["## Training throughput (`python -m bench.snn [--perf-only]`, `bench/results/snn*.json`)", "",
            f"HalfCheetah NET-46 ARS rollouts {t['ars_rollout_steps_per_s']:.0f} steps/s vs raw `env.step` "
            f"{t['raw_env_steps_per_s']:.0f} steps/s measured side by side: ratio {t['ratio']:.2f} (median over "
            f"{t['rounds']} rounds, min {t['ratio_per_round']['min']:.2f}), measured {data['machine']['date']}.", ""]


def _version(distribution: str) -> str:
    from importlib.metadata import version

    return version(distribution)


def main() -> int:
    DOCS.mkdir(parents=True, exist_ok=True)
    parts = ["# The spiking learner: tuning, defaults, ablations (issue 12)", "",
             f"Made by `{COMMAND}` from the committed results; the measurements and what limits the learner "
             "are in [findings.md](findings.md). Statistics: n seeds per row as stated; every confidence "
             "interval is 95%.", ""]
    parts += tuning_section() + defaults_section() + report_runs_section()
    parts += ["## Can the topology matter at all? Ablations", ""]
    for task in ("HalfCheetah-v4", "MountainCarContinuous-v0"):
        parts += ablation_section(task, f"ablations_{task}.png")
    parts += throughput_section()
    (DOCS / "report.md").write_text("\n".join(parts) + "\n")
    print((DOCS / "report.md").relative_to(ROOT))
    return 0


if __name__ == "__main__":
    sys.exit(main())
