"""One output folder, one setting: what each contract compares, refuses and records."""

from __future__ import annotations

import json
import warnings

import pytest

from topokit.errors import ConstraintError

from brain_topokit import structure
from brain_topokit.folder_settings import check_same_flags, check_same_settings
from snn.tasks import Protocol

MC = "MountainCarContinuous-v0"


def stored(folder) -> dict:
    return json.loads((folder / "settings.json").read_text())


@pytest.fixture
def first():
    return structure.settings([MC], seeds=2, protocol=Protocol(steps=1000), ars_overrides={}, nulls=1, select_top=None)


def moved_default(settings: dict, noise: float = 0.13) -> dict:
    """``settings`` after MountainCar's default noise changed (the same flags)."""
    return {**settings, "ars_snn": {MC: {**settings["ars_snn"][MC], "noise": noise}}}


def test_the_same_settings_continue_a_folder_and_its_commands_are_kept_in_order(tmp_path, first):
    for command in ("a", "b", "a"):
        check_same_settings(tmp_path, {**first, "commands": [command]})
    assert stored(tmp_path) == {**first, "commands": ["a", "b"]}


def test_a_structure_folder_refuses_every_difference_the_resolved_ars_setting_included(tmp_path, first):
    check_same_settings(tmp_path, first)
    other = structure.settings([MC], seeds=2, protocol=Protocol(steps=1000), ars_overrides={"n_directions": 8},
                               nulls=1, select_top=None)
    with pytest.raises(ConstraintError, match=rf"other settings \(ars_snn\[{MC}\] differ\); give another --out"):
        check_same_settings(tmp_path, other)
    with pytest.raises(ConstraintError, match=r"\(ars_snn\[.*\] differ\)"):   # a changed default too: rows carry no hash
        check_same_settings(tmp_path, moved_default(first))
    with pytest.raises(ConstraintError, match=r"\(nulls_per_topology, seeds differ\)"):
        check_same_settings(tmp_path, {**first, "seeds": 3, "nulls_per_topology": 0})
    assert stored(tmp_path) == first   # nothing refused was written


def test_a_variance_folder_records_a_changed_default_and_refuses_other_flags(tmp_path, first):
    flags = {**first, "ars_overrides": {}}
    check_same_flags(tmp_path, flags)
    with pytest.warns(UserWarning, match=rf"default of {MC} changed .* set aside as \*\.stale and trained again"):
        check_same_flags(tmp_path, moved_default(flags))
    assert stored(tmp_path)["ars_snn"] == moved_default(flags)["ars_snn"]
    with pytest.raises(ConstraintError, match=r"\(ars_overrides differ\)"):
        check_same_flags(tmp_path, {**moved_default(flags), "ars_overrides": {"n_directions": 8}})
    with pytest.raises(ConstraintError, match=r"\(seeds differ\)"):
        check_same_flags(tmp_path, {**moved_default(flags), "seeds": 3})


def test_a_task_new_to_a_folder_is_not_a_change(tmp_path, first):
    cheetah = structure.settings(["HalfCheetah-v4"], seeds=2, protocol=Protocol(steps=1000), ars_overrides={},
                                 nulls=1, select_top=None)
    for check in (check_same_settings, check_same_flags):
        folder = tmp_path / check.__name__
        folder.mkdir()
        check(folder, first)
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            check(folder, cheetah)
        assert set(stored(folder)["ars_snn"]) == {MC, "HalfCheetah-v4"}


@pytest.mark.parametrize("check", [check_same_settings, check_same_flags])
def test_a_check_without_record_refuses_alike_and_writes_nothing(tmp_path, first, check):
    check(tmp_path, {**first, "commands": ["a"]})
    before = (tmp_path / "settings.json").read_text()
    with pytest.raises(ConstraintError, match=r"\(seeds differ\)"):
        check(tmp_path, {**first, "seeds": 3}, record=False)
    check(tmp_path, {**first, "commands": ["b"]}, record=False)
    assert (tmp_path / "settings.json").read_text() == before
    fresh = tmp_path / "fresh"
    fresh.mkdir()
    check(fresh, first, record=False)
    assert list(fresh.iterdir()) == []
