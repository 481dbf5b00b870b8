"""The public API's docstrings (issue 18): every public function and class of ``topokit``, ``atlas``
and ``snn`` has numpydoc sections (checked by numpydoc's own validator, not by a hand-written parser),
and every Examples section in the three packages runs as a doctest and prints what it says.

Public = named in a package's ``__all__`` (the packages below) and defined in our code; for a public
class, also its public methods (their Parameters and Returns, no Examples required) and properties.
"""

from __future__ import annotations

import doctest
import importlib
import inspect
import os
import pkgutil

import pytest

numpydoc_validate = pytest.importorskip("numpydoc.validate", reason="needs numpydoc (the test extra)")

OURS = ("topokit", "atlas", "snn")
PACKAGES = ("topokit", "topokit.linkcomm", "topokit.motifs", "atlas", "atlas.presets", "atlas.viewer", "snn")

# numpydoc's error codes we hold the API to (numpydoc.validate.ERROR_MSGS has the texts).
FOR_ALL = {"GL08", "SS01", "SS03", "PR01", "PR02", "PR10", "RT01"}
FOR_ENTRY_POINTS = FOR_ALL | {"EX01"}  # functions and classes named in __all__ also show an example
FOR_ERRORS = {"GL08", "SS01"}  # an exception class: what it means is enough


def _ours(obj) -> bool:
    return getattr(obj, "__module__", "").split(".")[0] in OURS


def _qualname(obj) -> str:
    return f"{obj.__module__}.{obj.__qualname__}"


def _public_objects() -> dict[str, set[str]]:
    """{qualified name: the error codes it must not have}, for every public function, class and method."""
    checks: dict[str, set[str]] = {}
    for package in PACKAGES:
        module = importlib.import_module(package)
        for name in module.__all__:
            obj = getattr(module, name)
            if not (inspect.isfunction(inspect.unwrap(obj)) or inspect.isclass(obj)) or not _ours(obj):
                continue
            if inspect.isclass(obj) and issubclass(obj, BaseException):
                checks[_qualname(obj)] = FOR_ERRORS
                continue
            checks[_qualname(obj)] = FOR_ENTRY_POINTS
            if inspect.isclass(obj):
                for member_name, member in vars(obj).items():
                    if member_name.startswith("_"):
                        continue
                    if isinstance(member, property):
                        checks[f"{_qualname(obj)}.{member_name}"] = {"GL08", "SS01"}
                    elif inspect.isfunction(inspect.unwrap(getattr(member, "__func__", member))):
                        checks[f"{_qualname(obj)}.{member_name}"] = FOR_ALL
    return checks


PUBLIC = _public_objects()


@pytest.mark.parametrize("qualname", sorted(PUBLIC))
def test_numpydoc_sections(qualname):
    result = numpydoc_validate.validate(qualname)
    errors = [f"{code}: {message}" for code, message in result["errors"] if code in PUBLIC[qualname]]
    assert not errors, f"{qualname} ({result['file']}:{result['file_line']}):\n  " + "\n  ".join(errors)


def _modules() -> list[str]:
    names = []
    for package in OURS:
        root = importlib.import_module(package)
        names.append(package)
        names += [m.name for m in pkgutil.walk_packages(root.__path__, prefix=f"{package}.")]
    return sorted(names)


NEEDS_EXTRA = {"snn.recurrent_policy": "sb3_contrib", "snn.export": "torch", "snn.export.pytorch": "torch",
               "snn.export.nir": "nir"}  # modules built on an optional extra's classes


@pytest.mark.parametrize("module_name", _modules())
def test_examples_run(module_name, tmp_path, monkeypatch):
    """Every ``>>>`` example of the module prints what its docstring says (run in an empty folder)."""
    if module_name in NEEDS_EXTRA:
        pytest.importorskip(NEEDS_EXTRA[module_name], reason="needs an optional extra (baselines or export)")
    monkeypatch.chdir(tmp_path)
    monkeypatch.setenv("MPLBACKEND", os.environ.get("MPLBACKEND", "Agg"))
    module = importlib.import_module(module_name)
    finder = doctest.DocTestFinder(exclude_empty=True)
    runner = doctest.DocTestRunner(optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE)
    tests = [t for t in finder.find(module, module_name) if t.examples]  # only what the module defines
    for test in tests:
        runner.run(test)
    summary = runner.summarize(verbose=False)
    assert summary.failed == 0, f"{summary.failed} of {summary.attempted} examples of {module_name} failed (output above)"


def test_the_checks_can_fail():
    """numpydoc reports the codes we hold the API to, on a function that lacks the sections."""

    def undocumented(graph, seed=0):
        return graph

    undocumented.__module__ = __name__
    undocumented.__qualname__ = "undocumented"
    globals()["undocumented"] = undocumented
    codes = {code for code, _ in numpydoc_validate.validate(f"{__name__}.undocumented")["errors"]}
    assert "GL08" in codes
    undocumented.__doc__ = "Return the graph."
    codes = {code for code, _ in numpydoc_validate.validate(f"{__name__}.undocumented")["errors"]}
    assert {"PR01", "RT01", "EX01"} <= codes
