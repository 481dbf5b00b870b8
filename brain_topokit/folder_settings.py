"""``OUT/settings.json``: one output folder, one setting. A run adds jobs to a folder only if they were
made with the settings its earlier jobs were made with; the file keeps those settings and every command
that added to the folder. Two contracts, by what a folder's records can tell apart:

- :func:`check_same_settings` (``topokit structure``): its rewards table holds no configuration per row,
  so every setting is compared, the ARS setting each task resolves to (``ars_snn``) included.
- :func:`check_same_flags` (``topokit variance``): each job record carries its configuration hash and the
  runner retrains stale ones, so the ARS *flags* given (``ars_overrides``) are compared and a task whose
  resolved setting changed under the same flags (its default in :mod:`snn.tasks` changed) is recorded
  with a warning.
"""

from __future__ import annotations

import json
import warnings
from pathlib import Path

from topokit.errors import ConstraintError

UNCOMPARED = ("ars_snn", "commands")   # compared per task (ars_snn) or collected (commands)


def check_same_settings(out, wanted: dict, *, record: bool = True) -> None:
    """Write ``OUT/settings.json`` (``record=False``: check only), or refuse (:class:`ConstraintError`) to
    add jobs to a folder whose settings differ from ``wanted`` in anything but its ``commands``, a task's
    ``ars_snn`` included."""
    have = _read(out)
    if have is not None:
        _refuse_differences(out, _differences(have, wanted) + [f"ars_snn[{t}]" for t in _changed_tasks(have, wanted)])
    if record:
        _write(out, have, wanted)


def check_same_flags(out, wanted: dict, *, record: bool = True) -> None:
    """Write ``OUT/settings.json`` (``record=False``: check only), or refuse to add jobs to a folder made
    with other settings, ARS flags (``ars_overrides``) included; a task's changed ``ars_snn`` under the
    same flags warns that its jobs are trained again (the runner sets their records aside as ``*.stale``)."""
    have = _read(out)
    if have is not None:
        _refuse_differences(out, _differences(have, wanted))
        for task in _changed_tasks(have, wanted):
            warnings.warn(f"{out}: the SNN default of {task} changed ({have['ars_snn'][task]} -> "
                          f"{wanted['ars_snn'][task]}); its jobs trained with the old one are set aside as "
                          "*.stale and trained again", stacklevel=2)
    if record:
        _write(out, have, wanted)


def _read(out) -> dict | None:
    path = Path(out) / "settings.json"
    return json.loads(path.read_text()) if path.is_file() else None


def _differences(have: dict, wanted: dict) -> list[str]:
    return sorted(k for k in wanted if k not in UNCOMPARED and have.get(k) != wanted[k])


def _changed_tasks(have: dict, wanted: dict) -> list[str]:
    """Tasks of both whose resolved ARS setting differs (a task new to the folder is not a change)."""
    before = have.get("ars_snn", {})
    return [t for t, a in wanted.get("ars_snn", {}).items() if t in before and before[t] != a]


def _refuse_differences(out, differing: list[str]) -> None:
    if differing:
        raise ConstraintError(f"{out} holds results made with other settings ({', '.join(differing)} differ); "
                              "give another --out, or the same settings to continue it")


def _write(out, have: dict | None, wanted: dict) -> None:
    """``wanted`` over ``have``: the tasks' ARS settings joined, the commands kept in the order first given."""
    if have is not None:
        commands = have.get("commands", []) + [c for c in wanted.get("commands", []) if c not in have.get("commands", [])]
        wanted = {**have, **wanted, "ars_snn": {**have.get("ars_snn", {}), **wanted.get("ars_snn", {})},
                  "commands": commands}
    (Path(out) / "settings.json").write_text(json.dumps(wanted, indent=2))
