"""The floors of DESIGN.md, checked on the source with ast (every import, function bodies included):

    floor 3   brain_topokit   (the CLI, the pipeline, the study)  imports anything; no library imports it
    floor 2   atlas, snn      each imports topokit only, never each other
    floor 1   topokit         imports none of ours

plus, as a second opinion, what importing each library really loads in a fresh interpreter, and the
import cost of ``import topokit`` and ``topokit --help`` counted in modules (not in seconds)."""

from __future__ import annotations

import argparse
import ast
import re
import subprocess
import sys
from pathlib import Path

import pytest

from tests.support.paths import ROOT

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
    import topokit

    import atlas
    import snn

    for pkg in (topokit, atlas, snn):
        for name in pkg.__all__:
            assert getattr(pkg, name) is not None, f"{pkg.__name__}.{name}"
        assert set(pkg.__all__) <= set(dir(pkg))
        with pytest.raises(AttributeError, match="no_such_name"):
            _ = pkg.no_such_name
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


def _lazy_maps() -> dict[str, dict[str, list[str]]]:
    """``{package: {submodule: [names]}}`` of each ``lazy_loader.attach`` call in a package ``__init__``."""
    maps = {}
    for init in (p for pkg in OURS for p in SOURCES[pkg] if p.name == "__init__.py"):
        for node in ast.walk(ast.parse(init.read_text())):
            if isinstance(node, ast.Call) and getattr(node.func, "attr", "") == "attach":
                attrs = next((k.value for k in node.keywords if k.arg == "submod_attrs"), None)
                if attrs is not None:
                    package = ".".join(init.relative_to(ROOT).parent.parts)
                    maps[package] = ast.literal_eval(attrs)
    return maps


def test_no_lazily_exported_name_is_the_name_of_its_module():
    """``snn.score`` the function and ``snn/score.py`` the module cannot both be reached: the lazy map
    binds the function over the module (and lazy_loader < 0.6 binds the module over the function)."""
    maps = _lazy_maps()
    assert {"topokit", "snn", "atlas"} <= set(maps)
    clashes = [f"{pkg}.{name}" for pkg, attrs in maps.items() for module, names in attrs.items()
               for name in names if name == module or name in attrs]
    assert clashes == []


def _module_name(path: Path) -> str:
    parts = path.relative_to(ROOT).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def import_graph():
    """Our modules and who imports whom (every import, function bodies included); ``from a import b``
    points at the module ``a.b`` when there is one, else at ``a``."""
    import networkx as nx

    modules = {_module_name(p): p for p in EVERY_FILE}
    graph = nx.DiGraph()
    graph.add_nodes_from(modules)
    for name, path in modules.items():
        package = name if path.name == "__init__.py" else name.rpartition(".")[0]
        for node in ast.walk(ast.parse(path.read_text())):
            targets = []
            if isinstance(node, ast.Import):
                targets = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom):
                base = node.module or ""
                if node.level:
                    anchor = package.split(".")[: len(package.split(".")) - node.level + 1]
                    base = ".".join([*anchor, *([base] if base else [])])
                targets = [f"{base}.{a.name}" if f"{base}.{a.name}" in modules else base for a in node.names]
            graph.add_edges_from((name, t) for t in targets if t in modules and t != name)
    return graph


def test_no_package_has_an_import_circle():
    import networkx as nx

    graph = import_graph()
    assert graph.has_edge("topokit.selection", "topokit.layered")  # the scanner sees what it should
    circles = [sorted(c) for c in nx.strongly_connected_components(graph) if len(c) > 1]
    assert circles == []


def test_the_circle_check_can_fail(tmp_path, monkeypatch):
    import networkx as nx

    a, b = tmp_path / "topokit" / "a.py", tmp_path / "topokit" / "b.py"
    a.parent.mkdir()
    a.write_text("def f():\n    from topokit import b\n")
    b.write_text("from .a import f\n")
    monkeypatch.setattr(sys.modules[__name__], "ROOT", tmp_path)
    monkeypatch.setattr(sys.modules[__name__], "EVERY_FILE", [a, b])
    assert [sorted(c) for c in nx.strongly_connected_components(import_graph()) if len(c) > 1] == [["topokit.a", "topokit.b"]]


DOTTED = re.compile(r"(?<![\w./-])(?:topokit|snn|atlas|brain_topokit)(?:\.[A-Za-z_]\w*)+")
DOCUMENTED = [ROOT / "README.md", *sorted((ROOT / "docs").rglob("*.md")), *sorted((ROOT / "notebooks").glob("*.ipynb"))]


def _resolves(dotted: str) -> bool:
    """Whether ``a.b.c`` is reachable as written: the longest importable module prefix, then attributes.
    A module of ours that needs an optional extra not installed here (torch, stable-baselines3) counts
    as reachable: only a missing module or attribute of ours is a broken path."""
    import importlib

    parts = dotted.split(".")
    for cut in range(len(parts), 0, -1):
        try:
            obj = importlib.import_module(".".join(parts[:cut]))
        except ModuleNotFoundError as exc:
            if exc.name and exc.name.split(".")[0] not in OURS:
                return True  # exists, but its extra is not installed
            continue
        except ImportError:
            continue
        try:
            for attr in parts[cut:]:
                obj = getattr(obj, attr)
        except AttributeError:
            return False
        return True
    return False


def documented_paths() -> dict[str, set[str]]:
    """Every dotted ``topokit.*`` / ``snn.*`` / ``atlas.*`` / ``brain_topokit.*`` path written in the
    README, the docs pages, the notebooks, the library's strings (docstrings and error messages) and
    ``--help`` of every command, with where it was written."""
    found: dict[str, set[str]] = {}

    def scan(text: str, where: str) -> None:
        for match in DOTTED.findall(text):
            found.setdefault(match.rstrip("."), set()).add(where)

    for path in DOCUMENTED:
        if "study/jobs" not in str(path):
            scan(path.read_text(), str(path.relative_to(ROOT)))
    for path in EVERY_FILE:
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Constant) and isinstance(node.value, str):
                scan(node.value, str(path.relative_to(ROOT)))
    return found


def test_every_documented_module_attribute_path_works_as_written():
    """``snn.tuning.DEFAULT_SPACE`` written in a docstring, a page or a message is reachable exactly as
    written (an attribute of an importable module)."""
    paths = documented_paths()
    assert "snn.tuning.DEFAULT_SPACE" in paths and "topokit.link_communities" in paths
    broken = {p: sorted(where)[:3] for p, where in paths.items() if not _resolves(p)}
    assert broken == {}


def test_the_documented_path_check_can_fail():
    assert not _resolves("snn.tune.DEFAULT_SPACE") and not _resolves("topokit.no_such_module.x")
    assert _resolves("snn.tuning.DEFAULT_SPACE") and _resolves("topokit.LayeredGraph.to_graph")


def _help_texts(parser: argparse.ArgumentParser):
    yield parser.format_help()
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for sub in action.choices.values():
                yield from _help_texts(sub)


def test_every_help_text_names_only_paths_that_work():
    """``topokit COMMAND [SUBCOMMAND] --help`` of every command: each dotted path it prints resolves."""
    from brain_topokit.cli.main import build_parser

    texts = list(_help_texts(build_parser()))
    assert len(texts) > 10 and any("snn.tuning.DEFAULT_SPACE" in t for t in texts)
    broken = sorted({m.rstrip(".") for t in texts for m in DOTTED.findall(t) if not _resolves(m.rstrip("."))})
    assert broken == []
