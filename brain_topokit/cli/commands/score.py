"""``topokit score GRAPH... --task --seeds --steps``: train spiking networks on the given topologies
(and baselines) with ARS and print a score table (mean +- std of the final evaluation over seeds,
AUC, steps/s). Finished jobs are cached and unfinished ones resume (see :mod:`snn.scoring`).

GRAPH is a preset name (net31, net46, net49, net46-authors, netrand = NET-Rand of NET-46), an
ARS baseline (linear, mlp, lstm), an SB3 baseline (ppo, recurrent-ppo), a LayeredGraph file (.json /
.graphml, :meth:`LayeredGraph.save`) or a ``topokit select`` candidates folder (:mod:`brain_topokit.topologies`).
"""

from __future__ import annotations

from functools import partial
from pathlib import Path

from brain_topokit.cli.training import (
    add_ars_arguments,
    add_execution_arguments,
    add_network_arguments,
    add_protocol_arguments,
    ars_config,
    check_training_arguments,
    motor_population,
    protocol,
    snn_options,
)
from brain_topokit.topologies import PRESET_NAMES, resolve_many

HELP = "score topologies by the reward their spiking networks reach under ARS (Wang et al. 2024)"


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "score", help=HELP,
        description="Train one SNN per GRAPH and seed with Augmented Random Search on a gymnasium task and "
        "tabulate mean +- std of the final evaluation, AUC and throughput. Cached and resumable.")
    p.add_argument("graphs", nargs="+", metavar="GRAPH",
                   help=f"preset ({', '.join(PRESET_NAMES)}), ARS baseline (linear, mlp, lstm), SB3 baseline "
                   "(ppo, recurrent-ppo; optional extra), LayeredGraph .json/.graphml or a `topokit select` folder")
    p.add_argument("--seeds", type=int, default=10, help="number of seeds 0..n-1 (default 10, the paper's)")
    add_network_arguments(p)
    add_protocol_arguments(p)
    add_ars_arguments(p)
    add_execution_arguments(p)
    p.add_argument("--out", type=Path, default=None, help="write the table (CSV) and curves (<stem>_curves.csv) here")
    p.add_argument("--plot", type=Path, default=None, help="save the learning curves as a PNG")
    p.set_defaults(run=run)


def run(args) -> int:
    from brain_topokit.cli.checks import at_least, output_file
    from snn.scoring import score

    check_training_arguments(args)
    for flag in ("--seeds", "--unfolds"):
        at_least(flag, getattr(args, flag[2:]), 1)
    for flag in ("--out", "--plot"):
        if getattr(args, flag[2:]) is not None:
            output_file(getattr(args, flag[2:]), flag)
    graphs = {name: motor_population(entry, args) for name, entry in resolve_many(args.graphs, args.netrand_seed).items()}
    table = score(graphs, task=args.task, seeds=args.seeds, protocol=protocol(args), ars=ars_config(args),
                  optimizer=args.optimizer,
                  jobs=args.jobs, workers=args.workers, backend=args.backend, cache_dir=args.cache,
                  progress=not args.quiet, snn_options=snn_options(args))
    frame = table.to_frame()
    print(frame.to_string(index=False, float_format=lambda x: f"{x:.2f}"))
    if args.out is not None:
        from topokit.files import write_atomic

        for data, path in ((frame, args.out), (table.curves(), args.out.with_name(args.out.stem + "_curves.csv"))):
            write_atomic(path, partial(data.to_csv, index=False))
    if args.plot is not None:
        import matplotlib.pyplot as plt

        ax = table.plot()
        ax.figure.savefig(args.plot, dpi=110, bbox_inches="tight")
        plt.close(ax.figure)
    return 0
