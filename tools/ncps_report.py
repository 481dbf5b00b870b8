"""Write docs/export/ncps_report.md and .json (issue 33, part 4): an ncps AutoNCP wiring (Lechner et al.
2020), read by :func:`topokit.from_ncps`, scored by the study's protocol on MountainCarContinuous-v0
(10 seeds, 300k steps, 10 evaluation episodes every 10k; the task's SNN ARS default) beside the
committed study records of NET-46 and NET-Rand (same protocol, same seeds). The AutoNCP has NET-46's
size: 8 sensory inputs, 36 inter and command neurons, 2 motor neurons. Jobs are cached in
docs/export/cache (not committed), so a killed run resumes; about 5-10 minutes on one core.

    python tools/ncps_report.py       # from the repository root, with the export extra installed
"""
from __future__ import annotations

import json
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / "docs" / "export"
STUDY = ROOT / "docs" / "study"
TASK = "MountainCarContinuous-v0"
SEEDS = tuple(range(10))
WIRING = {"units": 38, "output_size": 2, "sparsity_level": 0.5, "seed": 22222, "input_dim": 8}
COMMAND = "python tools/ncps_report.py"


def autoncp():
    from ncps.wirings import AutoNCP

    from topokit.wirings import from_ncps

    wiring = AutoNCP(WIRING["units"], WIRING["output_size"], sparsity_level=WIRING["sparsity_level"],
                     seed=WIRING["seed"])
    wiring.build(WIRING["input_dim"])
    return from_ncps(wiring, name="AutoNCP-46")


def main() -> None:
    import numpy as np
    from scipy import stats

    from brain_topokit.markdown import markdown_table
    from brain_topokit.study.grid import paper_grid
    from brain_topokit.study.report import collect
    from brain_topokit.study.run import score_arguments
    from snn.scoring import score

    graph = autoncp()
    grid = paper_grid(seeds=len(SEEDS), tasks=[TASK], architectures=["NET-46", "NET-Rand"])
    args = {**score_arguments(grid, TASK, "NET-46", SEEDS), "graphs": {graph.name: graph}}
    table = score(**args, cache_dir=OUT / "cache", progress=False)
    rewards = {graph.name: np.array([r.final_mean for r in table.results[0]])}
    study = collect(grid, STUDY)
    for arch in ("NET-46", "NET-Rand"):
        rewards[arch] = np.asarray(study.finals(TASK, arch))
    rows = []
    for name, r in rewards.items():
        row = {"network": name, "n_seeds": len(r), "mean": round(float(r.mean()), 2), "std": round(float(r.std(ddof=1)), 2),
               "seeds_at_least_90": int((r >= 90).sum())}
        if name != graph.name:
            test = stats.ttest_ind(rewards[graph.name], r, equal_var=False)
            row.update(autoncp_minus=round(float(rewards[graph.name].mean() - r.mean()), 2),
                       p_welch=round(float(test.pvalue), 4))
        rows.append(row)
    import pandas as pd

    summary = graph.summary()
    data = {"command": COMMAND, "task": TASK, "seeds": list(SEEDS), "wiring": WIRING, "graph": summary,
            "protocol": {"steps": grid.protocol.steps, "eval_every": grid.protocol.eval_every,
                         "eval_episodes": grid.protocol.eval_episodes}, "ars": str(args["ars"]),
            "rewards": {k: v.tolist() for k, v in rewards.items()}, "table": rows}
    OUT.mkdir(parents=True, exist_ok=True)
    (OUT / "ncps_report.json").write_text(json.dumps(data, indent=1) + "\n")
    (OUT / "ncps_report.md").write_text(f"""# An ncps wiring beside NET-46 and NET-Rand on {TASK}

ncps' `AutoNCP({WIRING['units']}, {WIRING['output_size']}, sparsity_level={WIRING['sparsity_level']}, seed={WIRING['seed']})`
built for {WIRING['input_dim']} inputs, the C. elegans-inspired layered wiring of Lechner et al. (2020):
sensory -> inter -> command -> motor, read by `topokit.from_ncps` ({summary['n_input'] + summary['n_hidden'] + summary['n_motor']} nodes, {summary['n_edges']}
edges, weight 1 each, sign = ncps polarity), trained as a spiking network by the same ARS and protocol as the study
rows (300k steps, 10 noise-free evaluation episodes every 10k, seeds 0-9, `{args['ars']}`). NET-46 and NET-Rand are
the committed study records (docs/study/jobs) of the same protocol and seeds. Score = the last evaluation's mean
reward; mean ± sample std over 10 seeds; Welch's two-sided t-test of AutoNCP against each row, no correction.

{markdown_table(pd.DataFrame(rows))}

Regenerate: `{COMMAND}` (jobs cached in docs/export/cache).
""")


if __name__ == "__main__":
    main()
