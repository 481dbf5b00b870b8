"""Structure -> reward (``topokit structure``): does a topology's structure predict how well
its spiking network learns? Scores many topologies (every ``topokit select`` candidate of the shipped
connectome, NET-31/46/49 and a degree-preserving null of each) on short budgets and regresses the
final reward on the topology's features.

Features (:func:`features`): the credible frequency of each of the 13 motifs (1000 G(n, m) nulls, as
the paper's Figure 3G-I), density, excitatory/inhibitory ratio, size (nodes, edges), input and motor
counts, and the shortest input -> motor path (mean over the input-motor pairs that are connected,
and the fraction that are).

Model (:func:`fit`), per task and per feature: OLS of the standardised final reward on the
standardised feature over every (topology, seed) job, with standard errors clustered by topology
(statsmodels, ``cov_type="cluster"``: the seeds of one topology are not independent), a permutation
p-value (the feature shuffled across topologies, seeds kept with their topology; ``permutations``
draws, ``(#|t*| >= |t| + 1) / (draws + 1)``) and Holm's correction over the features of a task. The
paper's claims are read off motifs 5 (the feed-forward loop, "helps": slope > 0) and 9 (the
3-cycle, "hurts": slope < 0).

Results survive a change of machine: ``OUT/rewards.csv`` (one row per finished job) is rewritten
after every chunk of jobs and read back, so a rerun (on any machine) trains only what is missing.
"""

from __future__ import annotations

from functools import partial
from pathlib import Path

import numpy as np

# issue 32's entry point: the variance components of any rewards table (task, topology, family, seed, reward)
from brain_topokit.variance import task_rng
from brain_topokit.variance import variance_components as variance_components

MOTIF_COLUMNS = tuple(f"motif{m}" for m in range(1, 14))
OTHER_FEATURES = ("density", "ei_ratio", "n_nodes", "n_edges", "n_input", "n_motor", "path_mean", "path_connected")
FEATURES = MOTIF_COLUMNS + OTHER_FEATURES


def input_motor_paths(layered) -> tuple[float, float]:
    """Mean shortest directed path (in edges) from input to motor nodes over the connected pairs, and
    the fraction of input-motor pairs that are connected (0 and nan when none is)."""
    import scipy.sparse as sp
    from scipy.sparse.csgraph import shortest_path

    n = layered.n_nodes
    adj = sp.csr_array((np.ones(layered.n_edges), (layered.sources, layered.targets)), shape=(n, n))
    inputs = [i for i, layer in enumerate(layered.layers) if layer == "input"]
    motors = [i for i, layer in enumerate(layered.layers) if layer == "motor"]
    dist = shortest_path(adj, unweighted=True, indices=inputs)[:, motors]
    finite = np.isfinite(dist)
    return (float(dist[finite].mean()) if finite.any() else float("nan")), float(finite.mean())


def features(layered, nulls: int = 1000, seed: int = 0) -> dict:
    """The structural features of one LayeredGraph (see the module docstring)."""
    from topokit.motifs import motif_profile

    s = layered.summary()
    profile = motif_profile(layered.to_graph().without_self_loops(), nulls=nulls, seed=seed)
    path_mean, connected = input_motor_paths(layered)
    n = layered.n_nodes
    return {**dict(zip(MOTIF_COLUMNS, profile.credible_frequency.tolist())),
            "density": layered.n_edges / (n * (n - 1)), "ei_ratio": s["n_excitatory"] / max(s["n_inhibitory"], 1),
            "n_nodes": n, "n_edges": layered.n_edges, "n_input": s["n_input"], "n_motor": s["n_motor"],
            "path_mean": path_mean, "path_connected": connected}


def feature_table(topologies: dict, path: Path):
    """The :func:`features` of every topology (``{name: LayeredGraph}``), one row each with its name in
    ``topology``, kept in the CSV ``path``: the topologies already there are read back, the others
    computed and appended (the file is rewritten whole, atomically). Returns the table."""
    import pandas as pd

    from topokit.files import write_atomic

    path = Path(path)
    have = pd.read_csv(path) if path.is_file() else pd.DataFrame(columns=["topology", *FEATURES])
    missing = [name for name in topologies if name not in set(have.topology)]
    if missing:
        new = pd.DataFrame([{"topology": name, **features(topologies[name])} for name in missing])
        have = new if have.empty else pd.concat([have, new], ignore_index=True)
        write_atomic(path, partial(have.to_csv, index=False))
    return have


def shipped_topologies(select_top: int | None = None, nulls_per_topology: int = 1) -> dict:
    """``{name: LayeredGraph}``: every default ``topokit.select`` candidate of the shipped connectome
    (or the first ``select_top``), NET-31/46/49, and ``nulls_per_topology`` degree-preserving nulls of each."""
    from topokit.selection import select

    from atlas import presets
    from brain_topokit.search import with_nulls

    candidates = select(presets.shipped_connectome()).candidates
    found = {c.layered.name: c.layered for c in candidates[:select_top]}
    found.update({name: presets.preset(name) for name in presets.PRESETS})
    return with_nulls(found, nulls_per_topology)


def settings(tasks, *, seeds: int, protocol, ars_overrides: dict, nulls: int, select_top) -> dict:
    """What makes the jobs of an output folder comparable: protocol, seeds, topologies, and the ARS
    setting every task's SNNs ran with (defaults of :mod:`snn.tasks` with the given overrides)."""
    from dataclasses import asdict, replace

    from snn.tasks import get_task
    from snn.training import ALGORITHM_VERSION

    return {"protocol": asdict(protocol), "seeds": seeds, "nulls_per_topology": nulls, "select_top": select_top,
            "ars_snn": {t: asdict(replace(get_task(t).ars_for("snn"), **ars_overrides)) for t in tasks},
            "algorithm_version": ALGORITHM_VERSION}


def read_rewards(path: Path):
    import pandas as pd

    columns = ["topology", "task", "seed", "final_mean", "auc", "steps"]
    return pd.read_csv(path) if path.is_file() else pd.DataFrame(columns=columns)


def run(topologies: dict, tasks, out, *, seeds: int, protocol, chunk: int = 16, **score_options):
    """Train every (topology, task, seed) not yet in ``OUT/rewards.csv`` and append it there, ``chunk``
    topologies at a time; write ``OUT/features.csv`` once. Returns the rewards table."""
    import pandas as pd

    from topokit.files import write_atomic

    from snn.scoring import score

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    feature_table(topologies, out / "features.csv")
    rewards = read_rewards(out / "rewards.csv")
    done = set(zip(rewards.topology, rewards.task, rewards.seed))
    names = list(topologies)
    for task in tasks:
        missing = [n for n in names if any((n, task, s) not in done for s in range(seeds))]
        for start in range(0, len(missing), chunk):
            part = missing[start:start + chunk]
            table = score({n: topologies[n] for n in part}, task, seeds=seeds, protocol=protocol, **score_options)
            rows = [{"topology": name, "task": task, "seed": seed, "final_mean": r.final_mean, "auc": r.auc,
                     "steps": r.train_steps}
                    for name, runs in zip(table.names, table.results) for seed, r in zip(table.seeds, runs)
                    if (name, task, seed) not in done]
            rewards = pd.concat([rewards, pd.DataFrame(rows)], ignore_index=True)
            done.update((r["topology"], task, r["seed"]) for r in rows)
            write_atomic(out / "rewards.csv", partial(rewards.to_csv, index=False))
    return rewards


def cluster_t(y, x, groups) -> np.ndarray:
    """The t statistic of the slope of ``y ~ 1 + z(x)`` with cluster-robust (CR1, statsmodels'
    ``cov_type="cluster"``) standard errors, for every row of ``x`` (P x N) at once."""
    x = np.atleast_2d(np.asarray(x, float))
    n = x.shape[1]
    codes = np.unique(groups, return_inverse=True)[1]
    g = codes.max() + 1
    member = np.zeros((n, g))
    member[np.arange(n), codes] = 1.0
    xz = (x - x.mean(1, keepdims=True)) / x.std(1, keepdims=True)
    sxx = (xz**2).sum(1)
    b0, b1 = y.mean(), (xz @ y) / sxx  # z(x) has mean 0: the normal equations decouple
    u = y[None, :] - b0 - b1[:, None] * xz
    scores = (u * xz) @ member  # per-cluster score of the slope
    # X'X = diag(n, sxx), so the slope's entry of the sandwich (X'X)^-1 M (X'X)^-1 is M_11 / sxx^2
    correction = g / (g - 1) * (n - 1) / (n - 2)
    return b1 / np.sqrt(correction * (scores**2).sum(1) / sxx**2)


def fit(rewards, feature_table, *, permutations: int = 2000, seed: int = 0, response: str = "final_mean"):
    """One row per (task, feature): standardised slope, cluster-robust SE and p (statsmodels), the
    permutation p-value of the cluster-robust t (:func:`cluster_t`), and Holm over the task's features
    (see the module docstring)."""
    import pandas as pd
    import statsmodels.api as sm
    from statsmodels.stats.multitest import multipletests

    rows = []
    by_topology = feature_table.set_index("topology")
    for task, jobs in rewards.groupby("task", sort=True):
        rng = task_rng(seed, task)  # a task's permutations do not depend on the other tasks
        data = jobs.merge(feature_table, on="topology", how="inner")
        names = data.topology.unique()
        index = data.topology.map({t: i for i, t in enumerate(names)}).to_numpy()
        y = _z(data[response].to_numpy(float))
        block = []
        for name in FEATURES:
            per_topology = by_topology[name].reindex(names).to_numpy(float)
            if not np.isfinite(per_topology).all() or per_topology.std() == 0:
                continue  # e.g. no input -> motor path anywhere, or a feature all topologies share
            x = per_topology[index]
            model = sm.OLS(y, sm.add_constant(_z(x))).fit(cov_type="cluster", cov_kwds={"groups": index})
            shuffled = np.stack([rng.permutation(per_topology)[index] for _ in range(permutations)])
            t_perm = cluster_t(y, shuffled, index)
            hits = int((np.abs(t_perm) >= abs(model.tvalues[1]) - 1e-12).sum())
            block.append({"task": task, "feature": name, "slope_sd": float(model.params[1]),
                          "se_cluster": float(model.bse[1]), "p_cluster": float(model.pvalues[1]),
                          "p_permutation": (hits + 1) / (permutations + 1), "n_jobs": len(y),
                          "n_topologies": len(names)})
        if block:
            holm = multipletests([b["p_permutation"] for b in block], method="holm")[1]
            for b, p in zip(block, holm):
                b["p_holm"] = float(p)
        rows += block
    return pd.DataFrame(rows)


def _z(x):
    x = np.asarray(x, float)
    sd = x.std()
    return (x - x.mean()) / (sd if sd > 0 else 1.0)


def claims(fit_table, alpha: float = 0.05) -> list[str]:
    """What the fit says about the paper's "motif 5 helps" and "motif 9 hurts", per task."""
    lines = []
    for task, block in fit_table.groupby("task", sort=True):
        for motif, sign, claim in (("motif5", 1, "motif 5 helps"), ("motif9", -1, "motif 9 hurts")):
            row = block[block.feature == motif]
            if row.empty:
                lines.append(f"{task}: {claim}: not estimable (no variation)")
                continue
            r = row.iloc[0]
            direction = "agrees in sign" if np.sign(r.slope_sd) == sign else "has the opposite sign"
            verdict = "significant" if r.p_holm < alpha else "not significant"
            lines.append(f"{task}: {claim}: slope {r.slope_sd:+.3f} SD per SD ({direction}), permutation p = "
                         f"{r.p_permutation:.3g}, Holm over {len(block)} features p = {r.p_holm:.3g}: {verdict} "
                         f"at {alpha:g}")
    return lines


def write_report(out, *, permutations: int = 2000, command: str = "") -> Path:
    """``OUT/fit.csv``, ``OUT/structure_reward.png`` and ``OUT/report.md`` from what has finished."""
    import json

    import matplotlib.pyplot as plt
    import pandas as pd

    from brain_topokit.markdown import markdown_table, save_figure

    out = Path(out)
    rewards, table = read_rewards(out / "rewards.csv"), pd.read_csv(out / "features.csv")
    fitted = fit(rewards, table, permutations=permutations)
    fitted.to_csv(out / "fit.csv", index=False)
    tasks = sorted(rewards.task.unique())
    fig, axes = plt.subplots(len(tasks), 2, figsize=(10, 3.6 * len(tasks)), squeeze=False)
    means = rewards.groupby(["task", "topology"], as_index=False).final_mean.mean().merge(table, on="topology")
    for row, task in zip(axes, tasks):
        part = means[means.task == task]
        for ax, motif in zip(row, ("motif5", "motif9")):
            null = part.topology.str.contains(" null")
            ax.scatter(part[motif][~null], part.final_mean[~null], s=14, label="topology")
            ax.scatter(part[motif][null], part.final_mean[null], s=14, marker="x", label="its degree-preserving null")
            ax.set(xlabel=f"credible frequency of {motif.replace('motif', 'motif ')}", ylabel="final reward", title=task)
            ax.legend(fontsize=7)
    save_figure(fig, out / "structure_reward.png")
    n_topo = rewards.topology.nunique()
    run_settings = json.loads((out / "settings.json").read_text()) if (out / "settings.json").is_file() else {}
    commands = run_settings.pop("commands", []) or ([command] if command else [])
    lines = ["# Structure -> reward", "", "Made by (the runs that trained the jobs, in order):", "",
             *[f"    {c}" for c in commands], "",
             f"Settings of every job (`settings.json`): `{json.dumps(run_settings)}`", "",
             f"{n_topo} topologies, {len(rewards)} finished jobs on {', '.join(tasks)} "
             f"(seeds per topology: {rewards.groupby(['task', 'topology']).seed.nunique().min()}-"
             f"{rewards.groupby(['task', 'topology']).seed.nunique().max()}).", "",
             "Model: per task and feature, OLS of the standardised final reward on the standardised feature over every "
             "(topology, seed) job, standard errors clustered by topology; permutation p-values (feature shuffled "
             f"across topologies, {permutations} draws); Holm over the features of a task. See "
             "`brain_topokit/structure.py`.", "", "## The paper's claims", ""]
    lines += [f"- {c}" for c in claims(fitted)]
    lines += ["", "![reward against the credible frequency of motifs 5 and 9](structure_reward.png)", "",
              "## Every feature", "", markdown_table(fitted), ""]
    (out / "report.md").write_text("\n".join(lines))
    return out / "report.md"
