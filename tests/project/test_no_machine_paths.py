"""No tracked file names a path of one machine: a home folder, a Windows user folder, root's home or the
workspace folder a session ran in. A record another machine can rerun names paths relative to the
repository (scripts resolve them from their own file) and the interpreter as ``python``."""

from __future__ import annotations

import re
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]

# An absolute path starts at the beginning of a line, after a character that cannot be part of a path
# or a URL's host, or right after a URL scheme's slashes (file:///..., sqlite:////...); so
# ``https://host/work/x`` and ``docs/work/x`` are not absolute paths.
_START = r"(?<![\w.~/-])|(?<=://)|(?<=:///)"
MACHINE_PATH = re.compile(
    rf"(?:{_START})(?:/(?:work|root)/|/home/[\w.-]+|/Users/[\w.-]+)"
    r"|\b[A-Za-z]:[\\/]+Users[\\/]+",
)


def machine_paths(text: str) -> list[tuple[int, str]]:
    """(line number, the line) of every line of ``text`` that names a machine's absolute path."""
    return [(number, line.strip()) for number, line in enumerate(text.splitlines(), 1) if MACHINE_PATH.search(line)]


def tracked_text_files() -> list[Path]:
    try:
        out = subprocess.run(["git", "ls-files", "-z"], cwd=ROOT, capture_output=True, check=True).stdout
    except (OSError, subprocess.CalledProcessError):
        pytest.skip("not a git checkout (or no git): nothing to list")
    files = []
    for name in out.decode().split("\0"):
        path = ROOT / name
        if not name or not path.is_file():
            continue  # deleted in the work tree, or a submodule
        head = path.read_bytes()[:8192]
        if b"\0" not in head:  # binary files (images, SQLite, numpy) hold no text to read
            files.append(path)
    return files


def test_no_tracked_file_names_a_machine_path():
    offenders = []
    files = tracked_text_files()
    assert len(files) > 50  # the listing worked
    for path in files:
        try:
            text = path.read_text(encoding="utf-8")
        except UnicodeDecodeError:
            continue
        offenders += [f"{path.relative_to(ROOT)}:{number}: {line[:160]}" for number, line in machine_paths(text)]
    assert offenders == [], "absolute paths of one machine (use paths relative to the repository):\n" + "\n".join(offenders)


# the planted examples are built from pieces so that this file itself names none
W, H, U, R = "/" + "work/", "/" + "home/", "/" + "Users/", "/" + "root/"


@pytest.mark.parametrize("text", [
    f"Python `{W}main/.venv/bin/python`",
    f"cd {W}learner && ./run.sh",
    f"PYTHONPATH={W}learner",
    f"storage = 'sqlite:///{W}main/tune.db'",
    f"file://{W}main/docs/index.html",
    f"see {H}alice/project/notes.md",
    f"open('{U}bob/data.csv')",
    f"cache at {R}.cache/pip",
    "C:" + "\\" + "Users" + "\\carol\\repo",
    "C:" + "\\\\" + "Users" + "\\\\carol (as a JSON string)",
    "C:" + "/" + "Users" + "/carol/repo",
])
def test_the_check_finds_a_planted_machine_path(text):
    assert machine_paths(f"first line\n{text}\nlast line") == [(2, text.strip())]


@pytest.mark.parametrize("text", [
    "python -m pytest --basetemp /tmp/pytest-of-me",
    "export TMPDIR=/tmp && make docs",
    "https://github.com/DLR-RM/rl-baselines3-zoo/blob/master/work/hyperparams/ppo.yml",
    "https://example.org/home/index.html and http://example.org/Users/guide",
    "results in experiments/learner/results/ (docs/work/notes.md is relative)",
    "../work/x and ./root/y are relative",
    "the home folder (~) and the user's work",
    "/homework/ is not /home/ with a user",
    "storage=\"sqlite:///tune.db\"",
])
def test_the_check_leaves_ordinary_text_alone(text):
    assert machine_paths(text) == []
