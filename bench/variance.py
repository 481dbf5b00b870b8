"""Coverage and bias of brain_topokit.variance.variance_components on simulated rewards tables with
planted components (issue 32's target: 95% intervals cover the truth in >= 90% of draws, estimates
unbiased within their Monte Carlo error).

    python -m bench.variance [--tables 200] [--draws 200]

Designs: three families (brain 10, degree 9, uniform 8: contrasts brain-degree 1, brain-uniform 2),
seed SD 2, between-topology SD 0, 1 and 2 at several sizes. Per design: coverage of the SD, ICC and
brain-uniform intervals, mean estimates with their Monte Carlo SE, the share of boundary fits, and
seconds per table (engine='profile': the exact profile REML, the same optimum as MixedLM). Writes
results/variance.json.
"""

from __future__ import annotations

import argparse
import time

from bench._common import write_results

DESIGNS = [(10, 3, 0.0), (10, 3, 1.0), (20, 3, 0.5), (20, 3, 2.0), (40, 2, 1.0), (25, 2, 2.0)]


def main(argv=None) -> dict:
    import numpy as np
    import pandas as pd

    from brain_topokit.variance import variance_components

    p = argparse.ArgumentParser(prog="python -m bench.variance", description=__doc__)
    p.add_argument("--tables", type=int, default=200)
    p.add_argument("--draws", type=int, default=200)
    args = p.parse_args(argv)
    effects = {"brain": 10.0, "degree": 9.0, "uniform": 8.0}
    rows = []
    for k, seeds, sd in DESIGNS:
        rng = np.random.default_rng(1000 + k + int(10 * sd))
        hits, sds, variances, iccs, contrasts, boundary = np.zeros(3), [], [], [], [], 0
        truth_icc = sd**2 / (sd**2 + 4.0)
        t0 = time.perf_counter()
        for i in range(args.tables):
            table = pd.DataFrame([{"task": "T", "topology": f"{f}{j}", "family": f, "seed": s, "reward": m + u + rng.normal(0, 2.0)}
                                  for f, m in effects.items() for j in range(k) for u in [rng.normal(0, sd)]
                                  for s in range(seeds)])
            r = variance_components(table, draws=args.draws, seed=i, engine="profile")["T"]
            c = r["contrasts"]["brain-uniform"]
            hits += [r["between_topology_sd_ci"][0] <= sd <= r["between_topology_sd_ci"][1],
                     r["icc_ci"][0] <= truth_icc <= r["icc_ci"][1], c["ci_low"] <= 2.0 <= c["ci_high"]]
            sds.append(r["between_topology_sd"])
            variances.append(r["between_topology_sd"] ** 2)
            iccs.append(r["icc"])
            contrasts.append(c["estimate"])
            boundary += r["boundary"]
        seconds = (time.perf_counter() - t0) / args.tables
        mc = lambda x: float(np.std(x) / np.sqrt(len(x)))
        rows.append({"topologies_per_family": k, "seeds": seeds, "sd_topology": sd, "sd_seed": 2.0,
                     "coverage_sd": hits[0] / args.tables, "coverage_icc": hits[1] / args.tables,
                     "coverage_contrast": hits[2] / args.tables,
                     "mean_sd": float(np.mean(sds)), "mc_se_sd": mc(sds),
                     "mean_variance": float(np.mean(variances)), "mc_se_variance": mc(variances), "true_variance": sd**2,
                     "mean_icc": float(np.mean(iccs)), "true_icc": truth_icc,
                     "mean_contrast": float(np.mean(contrasts)), "mc_se_contrast": mc(contrasts), "true_contrast": 2.0,
                     "boundary_share": boundary / args.tables, "seconds_per_table": seconds})
    return write_results("variance", {"tables_per_design": args.tables, "draws": args.draws, "designs": rows})


if __name__ == "__main__":
    main()
