"""The main job (``topokit pipeline --out DIR``), end to end on the shipped connectome.

connectome -> link communities (Figure 2) -> select (Figure 3 style candidates) -> the paper's
NET-31/46/49 and NET-Rand -> motif profiles -> RL scores (short ARS budget) -> ``DIR/report.md``
with its PNGs and tables.

The pipeline is the list :data:`STAGES` of ``(title, function)``; each function takes the shared
:class:`PipelineRun`, reads what earlier stages left in ``run.data``, writes its files and appends
one Markdown section. A later stage (e.g. reinforcement-learning scores) is one more entry. The
report is rewritten (atomically) after every stage, so an interrupted run keeps what it finished.
"""

from __future__ import annotations

import argparse
import sys
import time
import warnings
from dataclasses import dataclass, field, replace
from functools import partial
from pathlib import Path

from topokit.files import write_atomic, write_text_atomic

from brain_topokit.cli.commands.select import run_selection
from brain_topokit.cli.graphs import load_graph, uses_shipped_connectome
from brain_topokit.markdown import markdown_table, save_figure


@dataclass
class PipelineRun:
    """The state one pipeline run passes from stage to stage: output folder, options, results
    (``data``) and the report's Markdown sections; helpers write figures and tables atomically."""

    out: Path
    args: argparse.Namespace
    data: dict = field(default_factory=dict)
    sections: list = field(default_factory=list)

    def section(self, title: str, body: str) -> None:
        self.sections.append(f"## {title}\n\n{body.strip()}\n")

    def figure(self, fig, name: str, caption: str) -> str:
        """Save a matplotlib figure as ``DIR/name`` (atomically) and return its Markdown."""
        save_figure(fig, self.out / name)
        return f"![{caption}]({name})\n\n*{caption}*\n"

    def csv(self, frame, name: str) -> str:
        """Write ``DIR/name`` (CSV, atomically) and return a Markdown link to it."""
        write_atomic(self.out / name, partial(frame.to_csv, index=False))
        return f"[{name}]({name})"

    def table(self, frame, name: str) -> str:
        """Write ``DIR/name`` (CSV) and return the frame as a Markdown table with a link to it."""
        return markdown_table(frame) + f"\n\n(table: {self.csv(frame, name)})\n"

    def write_report(self) -> Path:
        options = {k: v for k, v in vars(self.args).items() if k not in ("run", "command")}
        head = ("# topokit pipeline report\n\nWang et al. 2024 (Front. Neurosci. 18:1325062), "
                f"`topokit pipeline` with options `{options}`.\n")
        path = self.out / "report.md"
        return write_text_atomic(path, "\n".join([head, *self.sections]))


# -- stages --------------------------------------------------------------------------------------
def stage_connectome(run: PipelineRun) -> None:
    graph, shipped = load_graph(run.args), uses_shipped_connectome(run.args)
    run.data["graph"], run.data["shipped"] = graph, shipped
    roles = {r: graph.roles.count(r) for r in ("sensory", "memory", "motor", "other")} if graph.roles else {}
    source = f"shipped Oh 2014 ipsilateral matrix, edge rule `{run.args.edge_rule}`" if shipped else f"`{run.args.graph}`"
    run.section("Connectome", f"{source}: {graph.n_nodes} regions, {graph.n_edges} edges "
                f"({graph.n_self_loops} self-loops), density {graph.density:.3f}; roles {roles}.")


def _figure2(run: PipelineRun, lc, height: float) -> str:
    return run.figure(lc.plot(height=height), "figure2_link_communities.png",
                      f"Figure 2 style: link communities, cut at {height:g}")


def stage_link_communities(run: PipelineRun) -> None:
    import numpy as np
    import pandas as pd

    from topokit.linkcomm import link_communities

    a = run.args
    t0 = time.perf_counter()
    lc = link_communities(run.data["graph"], a.settings, linkage=a.linkage, mode=a.mode, diagonal=a.diagonal)
    seconds = time.perf_counter() - t0
    run.data["lc"] = lc
    heights = np.round(np.arange(0.05, 1.0001, 0.05), 4)
    cuts = [lc.cut(h) for h in heights]
    frame = pd.DataFrame({"height": heights, "clusters": [c.n_clusters for c in cuts],
                          "clusters_with_2_links": [len(c.nontrivial()) for c in cuts],
                          "partition_density": [lc.density_at(h) for h in heights]})
    at = cuts[int(np.argmin(np.abs(heights - 0.8)))]
    sizes = np.array([len(s) for s in at.node_sets])
    bands = {"< 10": int((sizes < 10).sum()), "10-29": int(((sizes >= 10) & (sizes < 30)).sum()),
             "30-60": int(((sizes >= 30) & (sizes <= 60)).sum()), "61-100": int(((sizes > 60) & (sizes <= 100)).sum()),
             "> 100": int((sizes > 100).sum())}
    settings = ", ".join(f"{k} `{v}`" for k, v in lc.settings.items())
    body = (f"Settings `{a.settings}`: {settings}. {lc.n_links} links clustered in {seconds:.1f} s; max-D cut at "
            f"height {lc.best_height:.3g} (D = {lc.best_density:.3f}). At height 0.8 (the paper's cut; the paper "
            f"reports 71 clusters): {at.n_clusters} clusters, {len(at.nontrivial())} with >= 2 links; clusters "
            f"by node count {bands}.\n\n" + _figure2(run, lc, 0.8) + "\n" + run.table(frame, "link_communities.csv"))
    run.section("Link communities (Figure 2)", body)


def stage_select(run: PipelineRun) -> None:
    from topokit.errors import ConstraintError

    try:
        selection = run_selection(run.args, run.data["graph"], link_communities=run.data["lc"])
    except ConstraintError as exc:
        run.data["selection"] = None
        run.section("Selected candidates (Figure 3 style)", f"No candidate: {exc}")
        return
    run.data["selection"] = selection
    selection.save(run.out / "candidates")
    body = [f"Rules: {selection.rules}; ranking `{selection.ranking}` (see `topokit.select`).\n",
            run.table(selection.report_frame(), "candidates/rules.csv"), "",
            run.table(selection.to_frame(), "candidates/summary.csv"), ""]
    import matplotlib.pyplot as plt

    for c in selection.candidates[:3]:
        fig, ax = plt.subplots(figsize=(10, 5.5))
        c.layered.plot(ax=ax)
        body.append(run.figure(fig, f"figure3_{c.layered.name}.png", f"candidate {c.rank}: {c.layered!r}"))
    if run.data["shipped"]:
        from atlas.presets import paper_networks

        overlap = selection.overlap(paper_networks())
        best = overlap.loc[overlap.groupby("reference", sort=False).edge_jaccard.idxmax()]
        body += ["How close the automatic search comes to the paper's picks (best candidate per network; "
                 "Jaccard of region sets and of edge sets, self-loops left out):\n", run.table(best, "overlap_with_presets.csv")]
    run.section("Selected candidates (Figure 3 style)", "\n".join(body))


def stage_presets(run: PipelineRun) -> None:
    import pandas as pd

    from topokit.netrand import net_rand

    from atlas import presets

    nets = presets.paper_networks()
    nets["NET-Rand (erdos_renyi, of NET-46)"] = net_rand(nets["NET-46"], seed=run.args.seed, name="NET-Rand")
    nets["NET-Rand (degree, of NET-46)"] = net_rand(nets["NET-46"], null_model="degree", seed=run.args.seed,
                                                     name="NET-Rand-degree")
    run.data["references"] = nets
    rows = []
    for label, lg in nets.items():
        key = label.split(" ")[0]
        paper = presets.PAPER_COUNTS.get(key, {}) if not label.startswith("NET-Rand") else {}
        rows.append({"network": label, **{k: v for k, v in lg.summary().items() if k != "name"},
                     "paper_edges": paper.get("n_edges", ""), "paper_exc_inh": f"{paper['n_excitatory']}/{paper['n_inhibitory']}"
                     if paper else ""})
    body = ["Node-induced on the connectome unless marked authors (their 720-edge NET-46); differences to the "
            "paper's counts are explained in `atlas.presets`.\n", run.table(pd.DataFrame(rows), "presets.csv"), ""]
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(3, 1, figsize=(10, 15))
    for ax, name in zip(axes, presets.PRESETS):
        nets[name].plot(ax=ax)
    body.append(run.figure(fig, "figure3_presets.png", "Figure 3A-C style: NET-31, NET-46, NET-49"))
    run.section("The paper's networks and NET-Rand", "\n".join(body))


def stage_motifs(run: PipelineRun) -> None:
    import pandas as pd
    from tqdm.auto import tqdm

    from topokit.motifs import compare_profiles, motif_profile

    graphs = {}
    if run.data.get("selection") is not None:
        graphs.update({c.layered.name: c.layered for c in run.data["selection"].candidates[:3]})
    refs = run.data["references"]
    for key in ("NET-46", "NET-46 (authors)", "NET-Rand (erdos_renyi, of NET-46)"):
        graphs[key] = refs[key]
    a = run.args
    profiles = []
    for name, lg in tqdm(graphs.items(), desc="motif profiles", unit="graph"):
        graph = lg.to_graph().without_self_loops()
        profiles.append(motif_profile(replace(graph, name=name), nulls=a.nulls, null_model=a.null_model, seed=a.seed))
    comparison = compare_profiles(profiles)
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(12, 4.5))
    comparison.plot(ax=ax)
    long = pd.concat([p.to_frame().reset_index().assign(graph=p.name) for p in profiles], ignore_index=True)
    body = [f"{a.nulls} `{a.null_model}` null graphs per network (seed {a.seed}); credible frequency = "
            "frequency x (1 - P), as the paper's Figure 3G-I.\n",
            run.figure(fig, "figure3_motifs.png", "credible frequency of the 13 connected 3-node motifs"),
            run.table(comparison.to_frame().reset_index(), "motifs_credible_frequency.csv"), "",
            f"(every statistic of every network: {run.csv(long, 'motifs.csv')})"]
    run.section("Motif profiles", "\n".join(body))


def stage_scores(run: PipelineRun) -> None:
    """NET-46, NET-Rand, the top selected candidates and an MLP baseline scored by ARS on a short
    budget (about a minute on two cores with the defaults); ``--score-steps 0`` skips."""
    if run.args.score_steps <= 0:
        run.section("Reinforcement-learning scores", "Skipped (`--score-steps 0`).")
        return
    from snn.errors import FewUpdatesWarning
    from snn.scoring import score
    from snn.tasks import WARN_UPDATES, Protocol, get_task, updates_within

    opt = {k: getattr(run.args, k) for k in ("score_task", "score_steps", "score_seeds", "score_eval_episodes")}
    graphs = {}
    selection = run.data.get("selection")
    if selection is not None:
        graphs.update({c.layered.name: c.layered for c in selection.candidates[:2]})
    references = run.data["references"]
    graphs.update({key: references[key] for key in ("NET-46", "NET-Rand (erdos_renyi, of NET-46)") if key in references})
    graphs["mlp"] = "mlp"
    steps = int(opt["score_steps"])
    protocol = Protocol(steps=steps, eval_every=min(10_000, steps), eval_episodes=int(opt["score_eval_episodes"]))
    with warnings.catch_warnings():  # the short budget is the point of this stage: said once below, not per job
        warnings.simplefilter("ignore", FewUpdatesWarning)
        table = score(graphs, task=opt["score_task"], seeds=int(opt["score_seeds"]), protocol=protocol,
                      cache_dir=run.out / "score_cache")
    task = get_task(opt["score_task"])
    updates = updates_within(task.ars, steps, min(protocol.max_episode_steps, task.max_episode_steps))
    smoke = (f"A smoke run: {steps} steps allow about {updates:.0f} ARS updates per job, fewer than the "
             f"{WARN_UPDATES} a network needs to learn; it shows the mechanics, not the scores. "
             if updates < WARN_UPDATES else "")
    if smoke:
        print(f"scores: {smoke}The paper's budget: topokit study paper (300k steps, 10 seeds).")
    body = [f"ARS V2-t on {opt['score_task']}, {steps} training steps, {opt['score_seeds']} seeds, evaluation of "
            f"{protocol.eval_episodes} noise-free episodes every {protocol.eval_every} steps. {smoke}(The paper: 300k "
            "steps, 10 seeds; run `topokit score` or `topokit study paper` for that.)\n",
            run.table(table.to_frame(), "scores.csv"), ""]
    body.append(run.figure(table.plot().figure, "scores.png", f"learning curves on {opt['score_task']}"))
    run.section("Reinforcement-learning scores", "\n".join(body))


STAGES = [
    ("connectome", stage_connectome),
    ("link communities", stage_link_communities),
    ("select", stage_select),
    ("presets and NET-Rand", stage_presets),
    ("motif profiles", stage_motifs),
    ("RL scores", stage_scores),
]


def run_pipeline(args) -> int:
    """Run every stage of :data:`STAGES` with the options of ``topokit pipeline`` (``args``)."""
    from tqdm.auto import tqdm

    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    state = PipelineRun(out, args)
    bar = tqdm(STAGES, desc="pipeline", unit="stage")
    for title, stage in bar:
        bar.set_postfix_str(title)
        stage(state)
        state.write_report()
    print(f"report: {out / 'report.md'}", file=sys.stderr)
    return 0
