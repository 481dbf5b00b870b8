"""The learner study's run sequences, in the order they ran (they were the shell scripts final_all.sh,
diag_all.sh, round2.sh, round3.sh and round4.sh; the screens 1-2 and the HumanoidStandup study were run by
hand, their commands read back from their result files and docs/learner/findings.md).

    python experiments/learner/rounds.py STEP [STEP ...] [--dry-run] [--results DIR]

Run from the repository root with the package installed. Each step runs the drivers next to this file
with this interpreter; every driver skips what its results file already holds (a report run's
(tag, task, steps, seed), a screen's (variant, steps, seed), a tuning study's trials, an ablation's
(variant, seed)), so on the committed results every step is already done and a killed run resumes.
``--results DIR`` writes everything to DIR instead of experiments/learner/results/ (a fresh rerun to
compare with the committed record); ``--dry-run`` prints the commands without running them.
"""
from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[1]
ARCHS = ("NET-46", "mlp", "NET-Rand", "linear")

# Screen 3, around the round-1 tuned setting T (diag_all.sh)
DIAGNOSIS = ("base", "T", "T+readout_all", "T+train_lsm", "T+train_bias", "T+unfolds3", "T+unfolds12", "T+input3",
             "T+wnorm_none", "T+nocal", "T+motor_li")


def script(name: str, *args) -> list[str]:
    return [name, *map(str, args)]


def tuning(task: str, n_trials: int, archs, results_file: str, *extra) -> list[list[str]]:
    """tune_study.py for the architectures whose study in ``results_file`` has fewer than ``n_trials`` trials."""
    path = results_dir() / results_file
    have = json.loads(path.read_text()) if path.exists() else {}
    missing = [a for a in archs if have.get(a, {}).get("n_trials", 0) < n_trials]
    return [script("tune_study.py", task, n_trials, 300_000, *missing, *extra)] if missing else []


def report_runs(prefix: str, task: str, results_file: str, archs=ARCHS) -> list[list[str]]:
    """final.py at each architecture's best ARS setting in ``results_file`` (read when the step runs)."""
    cmds = []
    for arch in archs:
        path = results_dir() / results_file
        if path.exists() and arch in json.loads(path.read_text()):
            a = json.loads(path.read_text())[arch]["ars"]
            ars = (a["n_directions"], a["top_directions"], a["step_size"], a["noise"])
        else:
            ars = (f"<N, b, alpha, nu of {arch} in {results_file}>",)
        cmds.append(script("final.py", f"{prefix}-{arch}", arch, task, *ars))
    return cmds


# Each step: stages run one after the other, each a function returning its commands, called when the
# stage starts (so the report runs read the tuning result the stage before wrote).
STEPS = {
    "screen1": (lambda: [script("screen.py", "screen1.jsonl", "base", "readout_all", "mlp", "linear", "gain3",
                                "motor_li", "train_bias", "unfolds3", "input3", "nu.1")],),
    "screen2": (lambda: [script("screen.py", "screen2.jsonl", "--steps", 300_000, "N4b2", "N4b2a.05", "N2b1",
                                "mlp+N4b2", "readout_all+N4b2", "N4b4")],),
    "probe": (lambda: [script("probe.py")],),
    # tuning round 1 (6 trials), then final_all.sh: report runs at the round-1 best (NET-46 and mlp were run)
    "round1": (lambda: tuning("HalfCheetah-v4", 6, ARCHS, "tune_HalfCheetah-v4.json"),
               lambda: report_runs("tuned", "HalfCheetah-v4", "tune_HalfCheetah-v4.json", ("NET-46", "mlp"))),
    # final_all.sh / round2.sh: MountainCar at the new default N=4, b=2, alpha 0.02, nu 0.3
    "mc-default": (lambda: [script("final.py", "default-N4b2", "NET-46", "MountainCarContinuous-v0", 4, 2, 0.02, 0.3)],),
    "diagnosis": (lambda: [script("screen.py", "screen3.jsonl", "--steps", 300_000, *DIAGNOSIS)],),  # diag_all.sh
    # round2.sh / round4.sh: tuning round 2 (8 trials, N up to 8), report runs at each best
    "round2": (lambda: tuning("HalfCheetah-v4", 8, ARCHS, "tune_HalfCheetah-v4-r2.json", "--round", 2),
               lambda: report_runs("tuned-r2", "HalfCheetah-v4", "tune_HalfCheetah-v4-r2.json")),
    # round3.sh: MountainCar tuning of all four (8 trials, seeds 1000-1001), report runs at each best
    "mountaincar": (lambda: tuning("MountainCarContinuous-v0", 8, ARCHS, "tune_MountainCarContinuous-v0-mc.json"),
                    lambda: report_runs("tuned-mc", "MountainCarContinuous-v0", "tune_MountainCarContinuous-v0-mc.json")),
    "output-gain": (lambda: [script("mc_output_gain_screen.py"), script("mc_output_gain_report.py")],),
    "ablations": (lambda: [script("ablations.py", "HalfCheetah-v4", "MountainCarContinuous-v0")],),
    # HumanoidStandup ARS study, 20 trials each (mlp and NET-Rand unfinished in the committed tune.db)
    "standup": (lambda: tuning("HumanoidStandup-v4", 20, ("NET-46", "mlp", "NET-Rand"),
                               "tune_HumanoidStandup-v4-standup.json"),),
}
_results: Path | None = None


def results_dir() -> Path:
    return _results or HERE / "results"


def shown(cmd: list[str]) -> str:
    return " ".join(["python", f"experiments/learner/{cmd[0]}", *cmd[1:]])


def main(argv=None) -> int:
    global _results
    p = argparse.ArgumentParser(description="Rerun the learner study's sequences (see the module docstring).")
    p.add_argument("steps", nargs="+", metavar="STEP", choices=[*STEPS, "all"], help=", ".join([*STEPS, "all"]))
    p.add_argument("--dry-run", action="store_true", help="print the commands, run nothing")
    p.add_argument("--results", type=Path, help="results folder (default experiments/learner/results)")
    a = p.parse_args(argv)
    env = dict(os.environ)
    if a.results:
        _results = a.results.resolve()
        env["LEARNER_RESULTS"] = str(_results)
    names = list(STEPS) if "all" in a.steps else a.steps
    for name in names:
        print(f"# {name}", flush=True)
        for stage in STEPS[name]:
            for cmd in stage():
                print(shown(cmd), flush=True)
                if not a.dry_run:
                    subprocess.run([sys.executable, str(HERE / cmd[0]), *cmd[1:]], cwd=ROOT, env=env, check=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
