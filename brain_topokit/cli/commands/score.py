"""``topokit score GRAPH... --task --seeds --steps``: train spiking networks on the given topologies
(and baselines) with ARS and print a score table (mean +- std of the final evaluation over seeds,
AUC, steps/s). Finished jobs are cached and unfinished ones resume (see :mod:`snn.score`).

GRAPH is a preset name (net31, net46, net49, net46-authors, netrand = NET-Rand of NET-46), an
ARS baseline (linear, mlp, lstm), an SB3 baseline (ppo, recurrent-ppo) or a LayeredGraph file (.json / .graphml, :meth:`LayeredGraph.save`).
"""

from __future__ import annotations

from pathlib import Path

HELP = "score topologies by the reward their spiking networks reach under ARS (Wang et al. 2024)"

PRESET_NAMES = ("net31", "net46", "net49", "net46-authors", "netrand")


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "score", help=HELP,
        description="Train one SNN per GRAPH and seed with Augmented Random Search on a gymnasium task and "
        "tabulate mean +- std of the final evaluation, AUC and throughput. Cached and resumable.")
    p.add_argument("graphs", nargs="+", metavar="GRAPH",
                   help=f"preset ({', '.join(PRESET_NAMES)}), ARS baseline (linear, mlp, lstm), SB3 baseline "
                   "(ppo, recurrent-ppo; optional extra) or LayeredGraph .json/.graphml")
    p.add_argument("--task", default="MountainCarContinuous-v0", help="gymnasium task (default MountainCarContinuous-v0)")
    p.add_argument("--seeds", type=int, default=10, help="number of seeds 0..n-1 (default 10, the paper's)")
    p.add_argument("--steps", type=int, default=300_000, help="training environment steps per job (default 300k)")
    p.add_argument("--eval-every", type=int, default=10_000, help="evaluate every this many steps (default 10k)")
    p.add_argument("--eval-episodes", type=int, default=10, help="noise-free episodes per evaluation (default 10)")
    p.add_argument("--optimizer", default="ars", choices=("ars", "hillclimb"), help="ARS V2-t or the authors' hill-climber")
    p.add_argument("--jobs", type=int, default=1, help="training jobs in parallel processes (default 1)")
    p.add_argument("--workers", type=int, default=1, help="rollout workers per job (default 1)")
    p.add_argument("--backend", default="local", choices=("local", "process", "ray"), help="rollout backend")
    p.add_argument("--train", nargs="+", default=[], choices=("leak", "sigma", "mu"),
                   help="also train these SNN neuron/synapse parameters (default: weights and projections only)")
    p.add_argument("--unfolds", type=int, default=6, help="ODE unfolds per environment step (default 6)")
    p.add_argument("--netrand-seed", type=int, default=0, help="seed of the NET-Rand topology (default 0)")
    p.add_argument("--cache", type=Path, default=None, help="cache folder (default $SNN_CACHE or ~/.cache/topokit/score)")
    p.add_argument("--out", type=Path, default=None, help="write the table (CSV) and curves (<stem>_curves.csv) here")
    p.add_argument("--plot", type=Path, default=None, help="save the learning curves as a PNG")
    p.add_argument("--quiet", action="store_true", help="no progress bars")
    p.set_defaults(run=run)


def resolve_graph(spec: str, netrand_seed: int = 0):
    """A LayeredGraph or baseline name for one GRAPH argument."""
    from atlas import presets
    from topokit.errors import UnknownNameError
    from topokit.layered import LayeredGraph
    from topokit.netrand import net_rand

    from snn.policies import BASELINES
    from snn.sb3 import SB3_BASELINES

    key = spec.lower()
    if key in BASELINES + SB3_BASELINES:
        return key
    if key in ("net31", "net46", "net49"):
        return getattr(presets, key)()
    if key == "net46-authors":
        return presets.net46(edges="authors")
    if key == "netrand":
        return net_rand(presets.net46(), seed=netrand_seed, name="NET-Rand")
    path = Path(spec)
    if path.suffix.lower() in (".json", ".graphml") or path.exists():
        return LayeredGraph.load(path)
    raise UnknownNameError("graph", spec, PRESET_NAMES + BASELINES + SB3_BASELINES)


def run(args) -> int:
    from brain_topokit.cli.checks import at_least, output_file, output_folder
    from snn.score import score
    from snn.tasks import Protocol

    for flag in ("--seeds", "--steps", "--eval-every", "--eval-episodes", "--jobs", "--workers", "--unfolds"):
        at_least(flag, getattr(args, flag[2:].replace("-", "_")), 1)
    for flag in ("--out", "--plot"):
        if getattr(args, flag[2:]) is not None:
            output_file(getattr(args, flag[2:]), flag)
    if args.cache is not None:
        output_folder(args.cache, "--cache")
    graphs = {}
    for spec in args.graphs:
        entry = resolve_graph(spec, args.netrand_seed)
        graphs[entry if isinstance(entry, str) else (entry.name or spec)] = entry
    protocol = Protocol(steps=args.steps, eval_every=min(args.eval_every, args.steps), eval_episodes=args.eval_episodes)
    table = score(graphs, task=args.task, seeds=args.seeds, protocol=protocol, optimizer=args.optimizer,
                  jobs=args.jobs, workers=args.workers, backend=args.backend, cache_dir=args.cache,
                  progress=not args.quiet, snn_options={"train": tuple(args.train), "unfolds": args.unfolds})
    frame = table.to_frame()
    print(frame.to_string(index=False, float_format=lambda x: f"{x:.2f}"))
    if args.out is not None:
        from topokit.io import atomic_path

        for data, path in ((frame, args.out), (table.curves(), args.out.with_name(args.out.stem + "_curves.csv"))):
            with atomic_path(path) as tmp:
                data.to_csv(tmp, index=False)
    if args.plot is not None:
        import matplotlib.pyplot as plt

        ax = table.plot()
        ax.figure.savefig(args.plot, dpi=110, bbox_inches="tight")
        plt.close(ax.figure)
    return 0
