"""``topokit train GRAPH --task T --seed S --out run/``: train one network with the defaults of ``topokit score``
and write its policy file (``run/policy.npz``, :func:`snn.save_policy`) and its result (``run/result.json``).

Resumable: the run's checkpoint (``run/train.ckpt.npz``) is written after every ARS iteration, so the
same command after an interrupt continues where it stopped, and after a finished run answers at once.
GRAPH is what ``topokit score`` takes (:func:`brain_topokit.topologies.resolve`), except the SB3 baselines.
"""

from __future__ import annotations

from pathlib import Path

from brain_topokit.cli.training import (
    add_ars_arguments,
    add_network_arguments,
    add_protocol_arguments,
    ars_config,
    check_training_arguments,
    motor_population,
    protocol,
    snn_options,
)
from brain_topokit.topologies import PRESET_NAMES

HELP = "train one spiking network (or ARS baseline) and write its policy file (play it with `topokit play`)"


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "train", help=HELP,
        description="Train one network on GRAPH with Augmented Random Search on a gymnasium task, with the defaults "
        "of `topokit score`, and write OUT/policy.npz (graph, parameters, normaliser, neuron constants, task, "
        "versions, checksum) and OUT/result.json. Resumable from OUT/train.ckpt.npz.")
    p.add_argument("graph", metavar="GRAPH",
                   help=f"preset ({', '.join(PRESET_NAMES)}), ARS baseline (linear, mlp, lstm) or a LayeredGraph .json/.graphml")
    p.add_argument("--seed", type=int, default=0, help="training seed (default 0)")
    p.add_argument("--out", type=Path, required=True, help="run folder: policy.npz, result.json, train.ckpt.npz")
    add_network_arguments(p)
    add_protocol_arguments(p)
    add_ars_arguments(p)
    p.add_argument("--workers", type=int, default=1, help="rollout processes (default 1)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(run=run, jobs=1)


def run(args) -> int:
    from topokit.errors import ConstraintError
    from topokit.files import write_checked_json

    from brain_topokit.cli.checks import at_least, output_folder
    from brain_topokit.topologies import resolve
    from snn.policy_file import save_policy
    from snn.sb3 import SB3_BASELINES
    from snn.scoring import prepare
    from snn.tasks import get_task
    from snn.training import train

    check_training_arguments(args)
    at_least("--seed", args.seed, 0)
    at_least("--unfolds", args.unfolds, 1)
    task = get_task(args.task)
    entry = motor_population(resolve(args.graph, args.netrand_seed), args)
    if isinstance(entry, str) and entry in SB3_BASELINES:
        raise ConstraintError(f"topokit train trains spiking networks and ARS baselines, not the SB3 baseline {entry!r} "
                              f"(no policy file holds it); score it with `topokit score {entry}`")
    out = output_folder(args.out, "--out")
    (prepared,) = prepare([entry], task, ars=ars_config(args),
                          snn_options=snn_options(args))
    result = train(prepared.policy, task, seed=args.seed, protocol=protocol(args), ars=prepared.ars,
                   optimizer=args.optimizer, workers=args.workers, checkpoint=out / "train.ckpt.npz",
                   progress=not args.quiet)
    path = save_policy(result, out / "policy.npz", policy=prepared.policy)
    write_checked_json(out / "result.json", result.to_dict())
    print(f"{prepared.name} on {task.name}, seed {args.seed}: final evaluation {result.final_mean:.4f} +- "
          f"{result.final_std:.4f} over {protocol(args).eval_episodes} episodes ({result.train_steps:,} training steps, "
          f"{result.iterations} updates)")
    print(f"policy: {path} (play it: topokit play {out})")
    return 0
