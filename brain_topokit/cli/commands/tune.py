"""``topokit tune GRAPH --task --trials --steps --storage``: tune the ARS setting (and policy options)
of one topology or baseline on one task, or PPO's options (``ppo``, ``recurrent-ppo``), with optuna
(:func:`snn.tuning.tune`: TPE, median pruning on the learning curve or successive halving over seeds), resumable from the SQLite file
given by ``--storage``. Tune on seeds you will not report (default 1000); compare families only with
the same trials, steps and seeds.

    topokit tune net46 --task HalfCheetah-v4 --trials 20 --steps 300000 --storage tune.db
    topokit tune ppo --task HalfCheetah-v4 --trials 20 --steps 300000 --storage tune.db   # snn.tuning.SB3_SPACE
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from brain_topokit.topologies import PRESET_NAMES

HELP = "tune the learner (ARS step size, noise, directions; or PPO's options) for a topology on a task with optuna"


def register(subparsers) -> None:
    p = subparsers.add_parser("tune", help=HELP, description=__doc__,
                              formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("graph", metavar="GRAPH", help=f"a preset ({', '.join(PRESET_NAMES)}), a baseline (linear, mlp, "
                   "lstm), an SB3 learner (ppo, recurrent-ppo) or a LayeredGraph .json/.graphml")
    p.add_argument("--task", default="MountainCarContinuous-v0", help="gymnasium task (default MountainCarContinuous-v0)")
    p.add_argument("--trials", type=int, default=20, help="finished trials the study should have (default 20)")
    p.add_argument("--steps", type=int, default=300_000, help="training steps per trial and seed (default 300k)")
    p.add_argument("--seeds", type=int, nargs="+", default=[1000], help="training seeds of every trial (default 1000)")
    p.add_argument("--space", type=Path, default=None, help="JSON search space {name: [low, high] | [low, high, "
                   "\"log\"] | {\"choices\": [...]}} (default snn.tuning.DEFAULT_SPACE; for ppo and recurrent-ppo "
                   "snn.tuning.SB3_SPACE)")
    p.add_argument("--metric", default="final", choices=("final", "auc"), help="trial value (default final reward)")
    p.add_argument("--pruner", default="median", choices=("median", "halving", "none"),
                   help="stop weak trials: median on the learning curve (default), successive halving over seeds, none")
    p.add_argument("--storage", type=storage_file, required=True,
                   help="optuna SQLite file (a path, or its sqlite:///PATH URL); an existing study resumes")
    p.add_argument("--study-name", default=None, help="study name inside the storage (default from graph and task)")
    p.add_argument("--netrand-seed", type=int, default=0, help="seed of the `netrand` preset (default 0)")
    p.add_argument("--quiet", action="store_true", help="no progress")
    p.set_defaults(run=run)


def read_space(path: Path) -> dict:
    from topokit.errors import ConstraintError

    try:
        raw = json.loads(path.read_text())
    except (OSError, ValueError) as exc:
        raise ConstraintError(f"--space {path}: not a readable JSON file ({exc})") from None
    if not isinstance(raw, dict):
        raise ConstraintError(f"--space {path}: needs a JSON object {{name: range or choices}}")
    return {k: (v["choices"] if isinstance(v, dict) and "choices" in v else tuple(v) if isinstance(v, list) else v)
            for k, v in raw.items()}


def storage_file(value: str) -> Path:
    """``--storage``: the SQLite file, given as a path or as optuna's ``sqlite:///PATH`` URL."""
    return Path(value.removeprefix("sqlite:///"))


def run(args) -> int:
    from brain_topokit.cli.checks import at_least, output_file
    from brain_topokit.topologies import resolve
    from snn.tuning import tune

    at_least("--trials", args.trials, 1)
    at_least("--steps", args.steps, 1)
    output_file(args.storage, "--storage")
    entry = resolve(args.graph, args.netrand_seed)
    study = tune(entry, args.task, n_trials=args.trials, steps=args.steps, seeds=args.seeds,
                 space=read_space(args.space) if args.space else None, storage=f"sqlite:///{args.storage}",
                 study_name=args.study_name, metric=args.metric, pruner=args.pruner, progress=not args.quiet)
    best = study.best_trial
    setting = {key: best.user_attrs[key] for key in ("ars", "options") if key in best.user_attrs}
    print(json.dumps({"best_value": best.value, "best_params": best.params, **setting, "trials": len(study.trials)},
                     indent=2))
    return 0
