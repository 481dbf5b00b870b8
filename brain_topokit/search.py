"""Topology search by reward (``topokit search``): race candidate topologies with seeds where they
matter (:func:`snn.racing.race_scores`, OCBA seed allocation with paired tests) and write what it decided.

Candidates are named LayeredGraphs (a ``topokit select`` folder, presets, files; see
:mod:`brain_topokit.topologies`), optionally each with ``nulls`` degree-preserving NET-Rand
rewirings of itself (``<name> null<j>``: same nodes, layers and in/out degrees, seed ``j``), so the
race also says whether a topology beats its own null. Every job goes through :func:`snn.score`'s
cache: a killed search resumes where it was, a larger budget reuses every finished job.

Output contract (``OUT/``): ``ranking.csv`` (candidate, rank, n_seeds, env_steps, final_mean,
ci_low, ci_high, eliminated_round; empty for survivors), ``decision.json`` (winner, separated,
confidence, test, env_steps_total), ``rounds.csv`` (per round and candidate: seeds, mean, interval,
adjusted p), ``curves.csv`` (every learning curve), ``race.png`` and ``report.md``. ``ranking.csv``,
``rounds.csv`` and ``decision.json`` are rewritten after every round.
"""

from __future__ import annotations

import json
from functools import partial
from pathlib import Path

from brain_topokit.markdown import markdown_table, save_figure


def with_nulls(candidates: dict, nulls: int, null_model: str = "degree") -> dict:
    """``candidates`` and, after each, ``nulls`` NET-Rand rewirings of it (seeds 0..nulls-1)."""
    from topokit.netrand import net_rand

    out = {}
    for name, graph in candidates.items():
        out[name] = graph
        if isinstance(graph, str):
            continue
        for j in range(nulls):
            out[f"{name} null{j}"] = net_rand(graph, null_model=null_model, seed=j, name=f"{name} null{j}")
    return out


def check_candidates(candidates: dict) -> None:
    """Every candidate is a baseline name or a LayeredGraph with input and motor nodes."""
    from topokit.errors import ConstraintError

    if len(candidates) < 2:
        raise ConstraintError(f"a search needs at least two candidates, got {len(candidates)} (give more GRAPHs, "
                              "or --nulls K to race a topology against its own rewirings)")
    for name, graph in candidates.items():
        if isinstance(graph, str):
            continue
        missing = [layer for layer in ("input", "motor") if layer not in graph.layers]
        if missing:
            raise ConstraintError(f"candidate {name!r} has no {' and no '.join(missing)} node, so no observation "
                                  "reaches an action; give it nodes in every layer")


def write_state(out: Path, result) -> None:
    """The contract files that change every round."""
    from topokit.files import write_atomic, write_text_atomic

    write_atomic(out / "ranking.csv", partial(result.ranking().to_csv, index=False))
    write_text_atomic(out / "decision.json", json.dumps(result.decision(), indent=2))
    write_atomic(out / "rounds.csv", partial(rounds_frame(result).to_csv, index=False))


def rounds_frame(result):
    """One row per (round, candidate raced in it)."""
    import pandas as pd

    return pd.DataFrame([{"round": r.index, "candidate": n, "n_seeds": r.n_seeds[n], "mean": r.means[n],
                          "ci_low": r.ci[n][0], "ci_high": r.ci[n][1], "p_adjusted_vs_leader": r.p_adjusted[n],
                          "leader": r.leader, "eliminated": n in r.eliminated}
                         for r in result.rounds for n in r.survivors])


def run_search(candidates: dict, task: str, out, *, budget: int, confidence: float = 0.95, min_seeds: int = 2,
               protocol=None, **score_options):
    """Race ``candidates`` on ``task`` and write the output contract into ``out``; returns the RaceResult."""
    import pandas as pd

    from snn.racing import race_scores
    from snn.tasks import Protocol

    check_candidates(candidates)
    protocol = protocol or Protocol()
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    result, runs = race_scores(candidates, task, budget=budget, confidence=confidence, min_seeds=min_seeds,
                               protocol=protocol, cache_dir=score_options.pop("cache_dir", out / "cache"),
                               on_round=lambda state: write_state(out, state), **score_options)
    write_state(out, result)
    curves = pd.concat([r.to_frame().assign(candidate=name, seed=seed) for (name, seed), r in runs.items()],
                       ignore_index=True)
    curves.to_csv(out / "curves.csv", index=False)
    save_figure(result.plot().figure, out / "race.png")
    (out / "report.md").write_text(report(result, task, protocol, budget))
    return result


def report(result, task: str, protocol, budget: int) -> str:
    d = result.decision()
    verdict = (f"**{d['winner']}** is separated from every other candidate at {d['confidence']:.0%} confidence"
               if d["separated"] else
               f"**{d['winner']}** leads, but is not separated from every other candidate at {d['confidence']:.0%} "
               "confidence within the budget (see the intervals below)")
    return "\n".join([
        "# Topology search", "",
        f"{len(result.names)} candidates on {task}, {protocol.steps:,} training steps per job, a budget of "
        f"{budget:,} training steps; {d['env_steps_total']:,} spent in {d['rounds']} rounds.", "",
        f"Decision: {verdict}.", "",
        f"Test: {d['test']}. Seeds are shared by all candidates (paired); the final reward of a job is the mean of "
        f"its last evaluation ({protocol.eval_episodes} noise-free episodes). Intervals: two-sided Student t of the "
        "mean over seeds.", "",
        "![the race: mean reward and interval per candidate after each round](race.png)", "",
        markdown_table(result.ranking().astype(object).fillna("")), "",
        "Files: `ranking.csv`, `decision.json`, `rounds.csv`, `curves.csv`.", ""])
