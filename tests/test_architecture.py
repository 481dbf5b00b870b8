"""The floors of DESIGN.md, checked on the source with ast (every import, function bodies included):

    floor 3   brain_topokit   (the CLI, the pipeline, the study)  imports anything; no library imports it
    floor 2   atlas, snn      each imports topokit only, never each other
    floor 1   topokit         imports none of ours

plus, as a second opinion, what importing each library really loads in a fresh interpreter, and the
import cost of ``import topokit`` and ``topokit --help`` counted in modules (not in seconds)."""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
OURS = ("topokit", "atlas", "snn", "brain_topokit")
ALLOWED = {"topokit": {"topokit"}, "atlas": {"atlas", "topokit"}, "snn": {"snn", "topokit"},
           "brain_topokit": set(OURS)}
SOURCES = {pkg: sorted((ROOT / pkg).rglob("*.py")) for pkg in OURS}
EVERY_FILE = [p for pkg in OURS for p in SOURCES[pkg]]


def imported_packages(path: Path) -> set[str]:
    """Top-level package names imported anywhere in a file (relative imports stay inside it and are skipped)."""
    found: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text(), filename=str(path))):
        if isinstance(node, ast.Import):
            found.update(alias.name.split(".")[0] for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            found.add(node.module.split(".")[0])
    return found


def package_of(path: Path) -> str:
    return path.relative_to(ROOT).parts[0]


def test_the_scanner_sees_every_import(tmp_path):
    src = tmp_path / "m.py"
    src.write_text("import os.path\nfrom atlas.meshes import x\nfrom . import y\nclass C:\n    import snn\n"
                   "try:\n    import numpy\nexcept ImportError:\n    pass\ndef f():\n    def g():\n        import scipy\n")
    assert imported_packages(src) == {"os", "atlas", "snn", "numpy", "scipy"}


def test_there_is_code_to_check():
    assert all(len(files) >= 3 for files in SOURCES.values())
    assert ROOT / "topokit" / "graph.py" in SOURCES["topokit"]
    assert ROOT / "brain_topokit" / "cli" / "main.py" in SOURCES["brain_topokit"]


@pytest.mark.parametrize("path", EVERY_FILE, ids=lambda p: str(p.relative_to(ROOT)))
def test_each_floor_imports_only_the_floors_below(path):
    ours = imported_packages(path) & set(OURS)
    assert ours <= ALLOWED[package_of(path)], f"{path.relative_to(ROOT)} imports {sorted(ours - ALLOWED[package_of(path)])}"


def loaded_by(code: str) -> set[str]:
    out = subprocess.run([sys.executable, "-c", code + "\nimport sys\nprint('\\n'.join(sorted(sys.modules)))"],
                         capture_output=True, text=True, cwd=ROOT, check=True)
    return set(out.stdout.split())


@pytest.mark.parametrize("package", ["topokit", "atlas", "snn"])
def test_importing_a_library_loads_no_floor_above_it(package):
    loaded = {m.split(".")[0] for m in loaded_by(f"import {package}")}
    assert loaded & set(OURS) <= ALLOWED[package]


HEAVY = ("pandas", "matplotlib", "scipy", "numba", "tqdm", "gymnasium", "mujoco", "viser", "networkx", "igraph",
         "trimesh", "ray")


def heavy_in(modules: set[str]) -> set[str]:
    return {m.split(".")[0] for m in modules} & set(HEAVY)


@pytest.mark.parametrize("package", ["topokit", "atlas", "snn"])
def test_importing_a_library_is_light(package):
    """Public names are re-exported lazily: importing a package loads numpy at most."""
    assert heavy_in(loaded_by(f"import {package}")) == set()


def test_lazy_exports_resolve_to_the_real_objects():
    import atlas
    import snn
    import topokit

    for pkg in (topokit, atlas, snn):
        for name in pkg.__all__:
            assert getattr(pkg, name) is not None, f"{pkg.__name__}.{name}"
        assert set(pkg.__all__) <= set(dir(pkg))
        with pytest.raises(AttributeError, match="no_such_name"):
            getattr(pkg, "no_such_name")
    from topokit.linkcomm.communities import link_communities

    assert topokit.link_communities is link_communities


@pytest.mark.parametrize("argv", [["--help"], ["--version"]])
def test_the_command_line_help_loads_no_heavy_dependency(argv):
    code = f"import sys\nsys.argv = ['topokit', *{argv!r}]\nfrom brain_topokit.cli.main import main\ntry:\n    main()\nexcept SystemExit:\n    pass"
    loaded = loaded_by(code)
    assert heavy_in(loaded) == set(), sorted(heavy_in(loaded))
    assert not {m for m in loaded if m.startswith(("snn.", "atlas."))} - {"snn.errors", "atlas.errors"}


def test_library_code_never_switches_the_matplotlib_backend():
    """Not even the command line calls ``matplotlib.use`` (it sets ``MPLBACKEND``, which a user's own
    setting overrides); in a notebook a library call would switch the user's backend."""
    offenders = []
    for path in EVERY_FILE:
        for node in ast.walk(ast.parse(path.read_text())):
            if (isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute) and node.func.attr == "use"
                    and isinstance(node.func.value, ast.Name) and node.func.value.id == "matplotlib"):
                offenders.append(str(path.relative_to(ROOT)))
    assert offenders == []
