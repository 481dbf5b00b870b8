"""``topokit study paper``: the paper's experiments (Wang et al. 2024, Table 1, Figures 5-7) as one
resumable study with a Markdown report.

    topokit study paper --out results/study                         # the full grid: 10 architectures x 4 tasks x 10 seeds
    topokit study paper --seeds 3 --steps 50000 --tasks HalfCheetah --architectures NET-46 NET-Rand MLP-ARS
    topokit study paper --report-only --out results/study           # regenerate the report from finished jobs
    RAY_ADDRESS=auto topokit study paper --backend ray              # jobs as Ray tasks on a cluster

Every (architecture x task x seed) job is cached by its configuration hash in OUT/cache and recorded
in OUT/jobs; running the same command again skips finished jobs and resumes interrupted ones. A job
that fails is recorded with its error (and retried next time); the study goes on. The report
(OUT/report/report.md, PNGs, table1.csv) is rewritten at the end, from whatever has finished.

Architectures: the SNNs and the -ARS baselines are trained by ARS with each task's per-family
defaults (snn.tasks; at least 30 updates in 300k steps); MLP-PPO and LSTM-PPO (RecurrentPPO) by
stable-baselines3, as the paper trained its MLP and LSTM (needs the baselines extra: see the README).
Commit OUT/jobs (small JSON records) to continue a study on another machine.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from brain_topokit.cli.training import add_ars_arguments, ars_overrides

TUNE_DOC = """``topokit study tune``: tune every row of Table 1 on a task by one protocol
(brain_topokit.study.tuning): the same search space per optimiser family, the same trials, the
paper's 300k steps per trial, three tuning seeds (1000-1002, never reported), the mean final reward
as the objective, successive halving over seeds. Resumable: the records are OUT/<task>.db and
OUT/<task>/<row>.json, rewritten after every trial (commit them to continue on another machine).

    topokit study tune --tasks MountainCarContinuous --architectures NET-46 NET-Rand MLP-ARS
"""
CONFIRM_DOC = """``topokit study confirm``: the confirmation stage of a finished tuning plan
(brain_topokit.study.confirm). Per policy family of the given rows (snn: NET-31/46/49, NET-Rand;
mlp: MLP-ARS; lstm: LSTM-ARS), its current default and its best trials (round robin over its rows)
train again on every row of the family, on seeds that chose none of them (default 1100-1102),
racing by successive halving over seeds; the best score after the last seed is the family's new
default (snn/tasks.py takes it by hand, with its provenance). The score weighs the kinds of topology
equally (--weighting kinds: brain-derived rows and random rows, so the default of three brain rows and
NET-Rand is not the one the brain rows like best), or every row (--weighting rows). Resumable: study
job records in OUT/confirm/jobs, summaries in OUT/confirm/<task>/<family>.json (<family>-kinds.json
for a race weighted by kind; commit them).

    topokit study confirm --tasks HalfCheetah --architectures NET-31 NET-46 NET-49 NET-Rand MLP-ARS LSTM-ARS --out docs/study/tuning
"""
HELP = "reproduce the paper's experiments (Table 1, Figures 5-7) as a resumable study"


def register(subparsers) -> None:
    from brain_topokit.study.confirm import CONFIRM_SEEDS, N_CHALLENGERS, WEIGHTINGS
    from brain_topokit.study.grid import DEFAULT_SELECT_TOP, GYM_VERSIONS, PAPER_ARCHITECTURES, PAPER_TASKS, TUNED_SOURCES
    from brain_topokit.study.tuning import DIRECTIONS, N_TRIALS, TUNING_SEEDS
    from snn.jobs import JOB_BACKENDS

    p = subparsers.add_parser("study", help=HELP,
                              description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    which = p.add_subparsers(dest="study", metavar="STUDY", required=True)
    q = which.add_parser("paper", help="Wang et al. 2024: NET-31/46/49, NET-Rand, MLP, LSTM and selected candidates",
                         description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    q.add_argument("--seeds", type=int, default=10, help="seeds 0..N-1 per job (default 10, the paper's)")
    q.add_argument("--steps", type=int, default=300_000, help="training steps per job (default 300k, the paper's)")
    q.add_argument("--eval-every", type=int, default=10_000, help="evaluate every N training steps (default 10k)")
    q.add_argument("--eval-episodes", type=int, default=10, help="noise-free episodes per evaluation (default 10)")
    q.add_argument("--max-episode-steps", type=int, default=1000, help="episode length cap (default 1000)")
    q.add_argument("--tasks", nargs="+", metavar="TASK", default=None,
                   help=f"paper task names ({', '.join(PAPER_TASKS)}) or gymnasium ids (default: all four)")
    q.add_argument("--architectures", nargs="+", metavar="NAME", default=None,
                   help=f"{', '.join(PAPER_ARCHITECTURES)}, NET-46-authors, SELECT-k (k-th topokit.select candidate); "
                   f"default: the paper's six plus SELECT-1..{DEFAULT_SELECT_TOP}")
    q.add_argument("--select-top", type=int, default=DEFAULT_SELECT_TOP,
                   help=f"selected candidates in the default architectures (default {DEFAULT_SELECT_TOP})")
    q.add_argument("--gym-version", default="v4", choices=GYM_VERSIONS,
                   help="gymnasium MuJoCo version (default v4, closest to the paper's mujoco-py v2; see the report)")
    q.add_argument("--netrand-seed", type=int, default=0, help="seed of the NET-Rand topology (default 0)")
    q.add_argument("--tuned", type=Path, nargs="+", default=None, metavar="DIR",
                   help="train each row with its own tuned ARS setting from `topokit study tune --out DIR` (rows "
                   "whose tuning is complete; the others keep their family default); several folders: each (task, "
                   "row) from the one that has it")
    q.add_argument("--tuned-by", default=TUNED_SOURCES[0], choices=TUNED_SOURCES,
                   help="with --tuned: plan, each row's best trial of its plan (default); race, each row's pick in its "
                   "family's race of `topokit study confirm --out DIR` (the finalist with its best mean; raced rows only)")
    q.add_argument("--reuse", nargs="+", type=Path, default=(), metavar="DIR",
                   help="other study folders: a done record there whose job configuration equals one of this study's "
                   "is copied into --out instead of training it again (e.g. Table 1's rows under --tuned; with "
                   "--report-only: copied, nothing trained)")
    add_ars_arguments(q)
    q.add_argument("--out", type=Path, default=Path("results/study"), help="study folder (default results/study)")
    q.add_argument("--backend", default="processes", choices=JOB_BACKENDS,
                   help="processes: --jobs worker processes of this machine; ray: every job a Ray task ($RAY_ADDRESS for a cluster)")
    q.add_argument("--jobs", type=int, default=1, help="jobs in parallel with the processes backend (default 1)")
    q.add_argument("--workers", type=int, default=1, help="rollout worker processes per job (default 1)")
    q.add_argument("--report-dir", type=Path, default=None, help="where report.md and its figures go (default OUT/report)")
    q.add_argument("--report-only", action="store_true", help="do not train: rewrite the report from finished jobs")
    q.add_argument("--dry-run", action="store_true",
                   help="train nothing, write nothing: say how many jobs are done and what the rest cost in core-hours")
    q.add_argument("--no-retry", action="store_true", help="leave failed jobs failed instead of retrying them")
    q.add_argument("--nulls", type=int, default=1000, help="null graphs per motif profile in the report (default 1000)")
    q.add_argument("--quiet", action="store_true", help="no progress bars")
    q.set_defaults(run=run)
    t = which.add_parser("tune", help="tune every row of Table 1 by one protocol (same space, trials, budget, seeds)",
                         description=TUNE_DOC, formatter_class=argparse.RawDescriptionHelpFormatter)
    t.add_argument("--tasks", nargs="+", metavar="TASK", required=True,
                   help=f"paper task names ({', '.join(PAPER_TASKS)}) or gymnasium ids")
    t.add_argument("--architectures", nargs="+", metavar="NAME", default=list(PAPER_ARCHITECTURES),
                   help=f"the rows to tune (default the paper's: {', '.join(PAPER_ARCHITECTURES)})")
    t.add_argument("--trials", type=int, default=N_TRIALS, help=f"finished trials per row (default {N_TRIALS})")
    t.add_argument("--steps", type=int, default=300_000, help="training steps per trial and seed (default 300k)")
    t.add_argument("--seeds", type=int, nargs="+", default=list(TUNING_SEEDS),
                   help=f"tuning seeds of every trial (default {' '.join(map(str, TUNING_SEEDS))}; never report them)")
    t.add_argument("--directions", type=int, nargs="+", default=list(DIRECTIONS), metavar="N",
                   help=f"ARS's choices of N, the directions per update (default {' '.join(map(str, DIRECTIONS))}: "
                   ">= 37 updates in 300k steps of 1000-step episodes; more where episodes end early)")
    t.add_argument("--noise", type=float, nargs=2, metavar=("LOW", "HIGH"),
                   help="ARS's noise range, log-uniform (default: the task's)")
    t.add_argument("--objective", default="mean", choices=("mean", "min"),
                   help="a trial's value over its seeds: mean (default) or min, the worst seed (sparse rewards)")
    t.add_argument("--gym-version", default="v4", choices=GYM_VERSIONS, help="gymnasium MuJoCo version (default v4)")
    t.add_argument("--out", type=Path, default=Path("results/study/tuning"),
                   help="tuning folder: OUT/<task>.db and OUT/<task>/<row>.json (default results/study/tuning, where "
                   "`study paper --out results/study` reports it, as it does every results/study/tuning-* folder of another "
                   "plan; the committed records are docs/study/tuning and docs/study/tuning-*)")
    t.add_argument("--quiet", action="store_true", help="no progress")
    t.add_argument("--dry-run", action="store_true",
                   help="train nothing, write nothing: say each row's finished trials and what the rest cost in core-hours")
    t.set_defaults(run=run_tune)
    c = which.add_parser("confirm", help="race a finished plan's best trials against each family's default on fresh seeds",
                         description=CONFIRM_DOC, formatter_class=argparse.RawDescriptionHelpFormatter)
    c.add_argument("--tasks", nargs="+", metavar="TASK", required=True,
                   help=f"paper task names ({', '.join(PAPER_TASKS)}) or gymnasium ids")
    c.add_argument("--architectures", nargs="+", metavar="NAME", required=True,
                   help="the ARS rows whose plans are finished; grouped by policy family, one race per family")
    c.add_argument("--seeds", type=int, nargs="+", default=list(CONFIRM_SEEDS),
                   help=f"confirmation seeds, one rung each (default {' '.join(map(str, CONFIRM_SEEDS))}: >= 1000, "
                   "none of the plan's; never report them)")
    c.add_argument("--challengers", type=int, default=N_CHALLENGERS,
                   help=f"best trials raced against each family's default (default {N_CHALLENGERS})")
    c.add_argument("--weighting", default=WEIGHTINGS[0], choices=WEIGHTINGS,
                   help="a candidate's score: the mean over kinds of topology (brain-derived, random) of each kind's "
                   "mean (default kinds), or the mean over every row's runs (rows); the same for a family of one kind")
    c.add_argument("--gym-version", default="v4", choices=GYM_VERSIONS, help="gymnasium MuJoCo version (default v4)")
    c.add_argument("--out", type=Path, default=Path("results/study/tuning"), help="the plan's folder (`study tune --out`)")
    c.add_argument("--jobs", type=int, default=1,
                   help="jobs in parallel: a rung's runs, every candidate on every row, share them (default 1)")
    c.add_argument("--quiet", action="store_true", help="no progress")
    c.add_argument("--dry-run", action="store_true",
                   help="race nothing, write nothing: say each family's candidates, jobs and core-hours at most")
    c.set_defaults(run=run_confirm)


def run_tune(args) -> int:
    from topokit.errors import ConstraintError

    from brain_topokit.cli.checks import at_least, output_folder
    from brain_topokit.study.grid import check_architecture, task_id
    from brain_topokit.study.tuning import check_not_shrunk, read_summaries, tune_row

    for flag in ("--trials", "--steps"):
        at_least(flag, getattr(args, flag[2:]), 1)
    for seed in args.seeds:
        at_least("--seeds", seed, 0)
    for n in args.directions:
        at_least("--directions", n, 1)
    if len(set(args.directions)) < len(args.directions):
        raise ConstraintError(f"--directions {' '.join(map(str, args.directions))} repeats a value; give distinct N")
    if args.noise is not None and not 0 < args.noise[0] < args.noise[1]:
        raise ConstraintError(f"--noise {args.noise[0]:g} {args.noise[1]:g}: give LOW HIGH with 0 < LOW < HIGH")
    tasks = [task_id(t, args.gym_version) for t in args.tasks]
    for name in args.architectures:
        check_architecture(name)
    output_folder(args.out, create=not args.dry_run)
    stored = read_summaries(args.out)
    for task in tasks:   # every row before any work: a refused row must not stop a run halfway
        for name in args.architectures:
            check_not_shrunk(stored.get((task, name)), args.trials, task, name)
    for task in tasks:
        for name in args.architectures:
            print(_plan_line(read_summaries(args.out), task, name, args.trials), flush=True)
            if args.dry_run:
                continue
            study = tune_row(task, name, args.out, n_trials=args.trials, steps=args.steps, seeds=args.seeds,
                             objective=args.objective, directions=args.directions, noise=args.noise,
                             progress=not args.quiet)
            summary = read_summaries(args.out)[task, name]   # the plan's trials (brain_topokit.study.tuning.write_summary)
            best = summary["best"] or {"value": float("nan"), "params": None}
            running = sum(t.state.name == "RUNNING" for t in study.get_trials(deepcopy=False))
            print(f"{task} {name}: best {best['value']:.2f} {best['params']} ({summary['n_finished']} trials"
                  + (f"; {len(summary['beyond_plan'])} beyond the plan, not counted" if "beyond_plan" in summary else "")
                  + (f"; {running} running in another process" if running else "") + ")")
    return 0


def _plan_line(summaries: dict, task: str, name: str, n_trials: int) -> str:
    """Where a row's plan stands before this process works on it, and what the rest costs."""
    from brain_topokit.study.tuning import trial_seconds

    done = summaries.get((task, name), {}).get("n_finished", 0)
    left = max(0, n_trials - done)
    line = f"{task} {name}: {done} of {n_trials} trials finished"
    per_trial = trial_seconds(summaries, task, name) if left else None
    if per_trial is not None:
        seconds, whose = per_trial
        line += (f"; the other {left} (any running in another process among them) take about "
                 f"{left * seconds / 3600:.1f} core-hours at the median wall time of {whose} finished trials "
                 f"({seconds / 60:.0f} min)")
    return line


def run_confirm(args) -> int:
    from topokit.errors import ConstraintError

    from brain_topokit.cli.checks import at_least
    from brain_topokit.study.confirm import FIRST_TUNING_SEED, confirm_family, race_line
    from brain_topokit.study.grid import check_architecture, policy_family, rule, task_id
    from brain_topokit.study.tuning import read_summaries

    for flag in ("--challengers", "--jobs"):
        at_least(flag, getattr(args, flag[2:]), 1)
    for seed in args.seeds:
        at_least("--seeds", seed, FIRST_TUNING_SEED)
    if len(set(args.seeds)) < len(args.seeds):
        raise ConstraintError(f"--seeds {' '.join(map(str, args.seeds))} repeats a seed; give distinct seeds")
    if not args.out.is_dir():
        raise ConstraintError(f"--out {args.out}: no such folder; give the --out folder of `topokit study tune`")
    families: dict[str, list[str]] = {}
    for name in args.architectures:
        check_architecture(name)
        if rule(name) != "ARS":
            raise ConstraintError(f"--architectures {name}: trained by {rule(name)}, not ARS; the stage races ARS settings")
        families.setdefault(policy_family(name), []).append(name)
    plans = read_summaries(args.out)
    for task in (task_id(t, args.gym_version) for t in args.tasks):
        used = sorted({s for row in args.architectures if (task, row) in plans for s in plans[task, row]["plan"]["seeds"]})
        if set(used) & set(args.seeds):
            raise ConstraintError(f"--seeds {' '.join(map(str, args.seeds))} share seeds with the plan's tuning seeds "
                                  f"{' '.join(map(str, used))}, which chose the candidates; give others (default "
                                  "1100 1101 1102)")
        for family, rows in families.items():
            if args.dry_run:
                print(race_line(task, rows, args.out, seeds=args.seeds, n_challengers=args.challengers,
                                weighting=args.weighting))
                continue
            s = confirm_family(task, rows, args.out, seeds=args.seeds, n_challengers=args.challengers, jobs=args.jobs,
                               weighting=args.weighting, progress=not args.quiet)
            win, vs = s["candidates"][s["winner"]], s["versus_default"]
            head = (f"{task} {family}: winner {win['source']} {win['ars']}, mean {win['mean']:.2f}"
                    + (f", score by kind {win['score']:.2f}" if s["weighting"] == "kinds" else ""))
            if s["winner"] == 0:
                print(f"{head}: the default stays")
                continue
            print(f"{head}; minus the default {vs['difference']:.2f}" + (
                f" (95% CI {vs['ci_low']:.2f} to {vs['ci_high']:.2f}, p {vs['p']:.2g}, n {vs['n']})" if vs["p"] is not None else ""))
    return 0


def run(args) -> int:
    from brain_topokit.cli.checks import at_least, output_folder
    from brain_topokit.cli.training import check_ars_arguments
    from brain_topokit.study.grid import paper_grid

    for flag, low in (("--seeds", 1), ("--steps", 1), ("--eval-every", 1), ("--eval-episodes", 1),
                      ("--max-episode-steps", 1), ("--select-top", 0), ("--netrand-seed", 0), ("--jobs", 1),
                      ("--workers", 1)):
        at_least(flag, getattr(args, flag[2:].replace("-", "_")), low)
    check_ars_arguments(args)
    tuned = _tuned(args)
    for folder in args.reuse:
        if not (folder / "jobs").is_dir():
            from topokit.errors import ConstraintError

            raise ConstraintError(f"--reuse {folder}: no study folder there (no {folder / 'jobs'}); give the --out "
                                  "folder of another `topokit study paper` run")
    output_folder(args.out, create=not args.dry_run)
    if args.report_dir is not None:
        output_folder(args.report_dir, flag="--report-dir", create=not args.dry_run)
    from brain_topokit.study.report import write_report
    from brain_topokit.study.run import adopt_records, current_records, pending_line, run_study

    grid = paper_grid(seeds=args.seeds, steps=args.steps, tasks=args.tasks, architectures=args.architectures,
                      eval_every=args.eval_every, eval_episodes=args.eval_episodes,
                      max_episode_steps=args.max_episode_steps, gym_version=args.gym_version,
                      select_top=args.select_top, netrand_seed=args.netrand_seed,
                      ars=ars_overrides(args), tuned=tuned, tuned_by=args.tuned_by)
    if args.reuse:   # also with --report-only: a study assembled from other folders' records, nothing trained
        found = adopt_records(grid, args.out, args.reuse, copy=not args.dry_run)
        verb = "would be copied" if args.dry_run else "copied"
        print(f"{len(found)} done records of the same configuration {verb} from --reuse "
              f"{' '.join(map(str, args.reuse))}", flush=True)
    if args.dry_run or not args.report_only:
        records = current_records(grid, args.out)   # read once: for the plan line and for the run
        print(pending_line(grid, args.out, records), flush=True)
    if args.dry_run:
        return 0
    status = 0
    if not args.report_only:
        done = run_study(grid, args.out, backend=args.backend, jobs=args.jobs, workers=args.workers,
                         progress=not args.quiet, retry_failed=not args.no_retry, records=records)
        print(f"{len(done.records) - len(done.failed)} of {len(grid.jobs())} jobs done ({done.executed} run now, "
              f"{len(done.failed)} failed)")
        status = 1 if done.failed else 0
    path = write_report(grid, args.out, report_dir=args.report_dir, nulls=args.nulls)
    print(f"report: {path}")
    return status


def _tuned(args) -> dict | None:
    """``--tuned DIR ...``'s settings per (task, row) of the study's tasks and rows: each row's best plan trial, or with
    ``--tuned-by race`` its race pick; None without ``--tuned``. A (task, row) that two folders give is refused."""
    from topokit.errors import ConstraintError

    from brain_topokit.study.grid import PAPER_ARCHITECTURES, PAPER_TASKS, task_id, tuning_row

    if args.tuned is None:
        if args.tuned_by != "plan":
            raise ConstraintError("--tuned-by says where --tuned DIR's settings come from: give --tuned DIR as well")
        return None
    if args.tuned_by == "plan":
        from brain_topokit.study.tuning import tuned_settings as settings
    else:
        from brain_topokit.study.confirm import race_picks as settings
    tasks = {task_id(t, args.gym_version) for t in args.tasks or PAPER_TASKS}
    rows = {tuning_row(a) for a in args.architectures or PAPER_ARCHITECTURES}
    merged: dict = {}
    for folder in args.tuned:
        if not folder.is_dir():
            raise ConstraintError(f"--tuned {folder}: no such folder; give the --out folder of `topokit study tune`")
        found = {(t, a): value for (t, a), value in settings(folder).items() if t in tasks and a in rows}
        if args.tuned_by == "race" and not found:
            raise ConstraintError(f"--tuned {folder} --tuned-by race: no race there decided a default of snn.tasks "
                                  "for these --tasks and --architectures; "
                                  f"run `topokit study confirm --out {folder}` first, or give --tuned-by plan")
        both = sorted(set(found) & set(merged))
        if both:
            raise ConstraintError(f"--tuned: {' '.join(map(str, args.tuned))} give {both[0][1]} on {both[0][0]} more "
                                  "than once; give each task's rows from one folder (or fewer --tasks)")
        merged.update(found)
    return merged
