"""The docs' offline intersphinx inventories (docs/_inventories, written by
tools/build_intersphinx_inventories.py): the committed files are what the script writes, every
entry expands to an absolute https URL under its project's documentation. The built HTML's links are checked in
tests/project/test_docs.py (docs/conf.py's ``intersphinx_mapping`` is built from the script's ``PROJECTS``)."""

import importlib.util
import zlib
from pathlib import Path

import pytest

from tests.support.paths import ROOT

soi = pytest.importorskip("sphobjinv", reason="needs sphobjinv (the docs and test extras)")

SCRIPT = ROOT / "tools" / "build_intersphinx_inventories.py"


def _script():
    spec = importlib.util.spec_from_file_location("build_intersphinx_inventories", SCRIPT)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _plain(path: Path) -> bytes:
    """An inventory's text: the four header lines, then the zlib-compressed body inflated."""
    data = path.read_bytes()
    header_end = 0
    for _ in range(4):
        header_end = data.index(b"\n", header_end) + 1
    return data[:header_end] + zlib.decompress(data[header_end:])


def test_committed_inventories_are_what_the_script_writes(tmp_path):
    script = _script()
    written = script.write(tmp_path)
    assert sorted(p.name for p in written) == sorted(p.name for p in script.OUT.glob("*.inv"))
    for path in written:
        assert _plain(script.OUT / path.name) == _plain(path), (
            f"docs/_inventories/{path.name} differs from what {SCRIPT.name} writes; rerun it and commit the file")


def test_every_entry_is_a_url_of_its_project():
    script = _script()
    for project, (_, base) in script.PROJECTS.items():
        inventory = soi.Inventory(str(script.OUT / f"{project}.inv"))
        names = [(o.name, o.domain, o.role) for o in inventory.objects]
        assert len(names) == len(set(names)) == len(script.OBJECTS[project]), f"{project}: a repeated entry"
        for obj in inventory.objects:
            url = base + obj.uri_expanded
            assert url.startswith("https://") and "$" not in url and " " not in url, f"{project}: {url}"
    # the references the issue asks for, to the pages that document them
    numpy = {o.name: o.uri_expanded for o in soi.Inventory(str(script.OUT / "numpy.inv")).objects}
    assert numpy["numpy.random.Generator"] == "reference/random/generator.html#numpy.random.Generator"
    networkx = {o.name: o.uri_expanded for o in soi.Inventory(str(script.OUT / "networkx.inv")).objects}
    assert networkx["networkx.DiGraph"] == "reference/classes/digraph.html#networkx.DiGraph"
    assert {"python", "numpy", "scipy", "networkx", "igraph", "gymnasium"} <= set(script.PROJECTS)
