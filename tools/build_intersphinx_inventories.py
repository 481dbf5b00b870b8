"""Write the small intersphinx inventories of docs/_inventories/ (one ``<project>.inv`` per project).

The docs build runs offline (this machine and CI reach PyPI, Debian and npm only), so intersphinx
cannot download numpy's, scipy's, ... ``objects.inv``. Instead docs/conf.py points
``intersphinx_mapping`` at these files: each lists the external objects our docstrings and
numpydoc's default type aliases name, with the URL of the object in that project's real
documentation (relative to the project's base URL, ``$`` standing for the object's name, as in
Sphinx's own inventories). A reference such as ``:class:`numpy.random.Generator``` then becomes a
link to numpy.org.

To link a new external object: add a row to ``OBJECTS`` (its name, ``domain:role``, and its page
on the project's site), run ``python tools/build_intersphinx_inventories.py``, and commit the
changed ``.inv`` file; tests/project/test_doc_inventories.py checks that the committed files are what
this script writes. Written with sphobjinv (the ``docs`` extra).
"""

from __future__ import annotations

import argparse
from pathlib import Path

OUT = Path(__file__).resolve().parents[1] / "docs" / "_inventories"

#: project -> (name shown by Sphinx, base URL of its documentation).
PROJECTS = {
    "python": ("Python", "https://docs.python.org/3/"),
    "numpy": ("NumPy", "https://numpy.org/doc/stable/"),
    "scipy": ("SciPy", "https://docs.scipy.org/doc/scipy/"),
    "networkx": ("NetworkX", "https://networkx.org/documentation/stable/"),
    "igraph": ("python-igraph", "https://python.igraph.org/en/stable/api/"),
    "gymnasium": ("Gymnasium", "https://gymnasium.farama.org/"),
    "pandas": ("pandas", "https://pandas.pydata.org/docs/"),
    "matplotlib": ("Matplotlib", "https://matplotlib.org/stable/"),
}

_EXCEPTIONS = ("Exception", "ValueError", "LookupError", "KeyError", "TypeError", "IndexError", "RuntimeError",
               "FileNotFoundError", "UserWarning", "RuntimeWarning")
_SCIPY_FUNCTIONS = ("scipy.sparse.issparse", "scipy.cluster.hierarchy.linkage", "scipy.cluster.hierarchy.fcluster",
                    "scipy.cluster.hierarchy.dendrogram", "scipy.sparse.csgraph.minimum_spanning_tree",
                    "scipy.stats.ttest_ind", "scipy.stats.ttest_ind_from_stats", "scipy.stats.mannwhitneyu")

#: project -> [(name, "domain:role", URI relative to the base URL; "$" is the name)].
OBJECTS: dict[str, list[tuple[str, str, str]]] = {
    "python": [
        *((name, "py:class", "library/stdtypes.html#$")
          for name in ("dict", "list", "tuple", "str", "set", "frozenset", "bytes", "range")),
        *((name, "py:class", "library/functions.html#$") for name in ("int", "float", "bool", "object")),
        *((name, "py:function", "library/functions.html#$") for name in ("callable", "open", "isinstance")),
        *((name, "py:data", "library/constants.html#$") for name in ("None", "True", "False")),
        *((name, "py:exception", "library/exceptions.html#$") for name in _EXCEPTIONS),
        ("pathlib.Path", "py:class", "library/pathlib.html#$"),
        ("os.PathLike", "py:class", "library/os.html#$"),
        *((f"collections.abc.{name}", "py:class", "library/collections.abc.html#$")
          for name in ("Iterable", "Iterator", "Sequence", "Mapping", "Callable")),
        ("collections.namedtuple", "py:function", "library/collections.html#$"),
        ("contextlib.contextmanager", "py:function", "library/contextlib.html#$"),
        ("concurrent.futures.ProcessPoolExecutor", "py:class", "library/concurrent.futures.html#$"),
        ("json", "py:module", "library/json.html#module-json"),
        # numpydoc's default type aliases (sequence, iterable, generator, bool) point at these
        *((term, "std:term", f"glossary.html#term-{term}") for term in ("sequence", "iterable", "generator",
                                                                         "mapping")),
        ("path-like object", "std:term", "glossary.html#term-path-like-object"),
        ("bltin-boolean-values", "std:label", "library/stdtypes.html#bltin-boolean-values"),
    ],
    "numpy": [
        ("numpy", "py:module", "reference/index.html#module-numpy"),
        ("numpy.ndarray", "py:class", "reference/generated/numpy.ndarray.html#$"),
        ("numpy.dtype", "py:class", "reference/generated/numpy.dtype.html#$"),
        ("numpy.random.Generator", "py:class", "reference/random/generator.html#$"),
        ("numpy.random.default_rng", "py:function", "reference/random/generator.html#$"),
        ("numpy.random.SeedSequence", "py:class",
         "reference/random/bit_generators/generated/numpy.random.SeedSequence.html#$"),
        ("numpy.random.RandomState", "py:class", "reference/random/legacy.html#$"),
        ("numpy.asarray", "py:function", "reference/generated/numpy.asarray.html#$"),
        ("numpy.nan", "py:data", "reference/constants.html#$"),
        ("numpy.inf", "py:data", "reference/constants.html#$"),
        # numpydoc's default aliases array_like and scalar point at these
        ("array_like", "std:term", "glossary.html#term-array_like"),
        ("arrays.scalars", "std:label", "reference/arrays.scalars.html#arrays-scalars"),
    ],
    "scipy": [
        *((f"scipy.sparse.{name}", "py:class", "reference/generated/$.html#$")
          for name in ("csr_array", "csc_array", "coo_array", "sparray", "csr_matrix")),
        *((name, "py:function", "reference/generated/$.html#$") for name in _SCIPY_FUNCTIONS),
        ("scipy.sparse", "py:module", "reference/sparse.html#module-scipy.sparse"),
    ],
    "networkx": [
        ("networkx.Graph", "py:class", "reference/classes/graph.html#$"),
        ("networkx.DiGraph", "py:class", "reference/classes/digraph.html#$"),
        ("networkx.MultiDiGraph", "py:class", "reference/classes/multidigraph.html#$"),
        # our docstrings name the functions as networkx exports them; the pages are the modules'
        ("networkx.read_graphml", "py:function", "reference/readwrite/generated/"
         "networkx.readwrite.graphml.read_graphml.html#networkx.readwrite.graphml.read_graphml"),
        ("networkx.write_graphml", "py:function", "reference/readwrite/generated/"
         "networkx.readwrite.graphml.write_graphml.html#networkx.readwrite.graphml.write_graphml"),
        ("networkx.triadic_census", "py:function", "reference/algorithms/generated/"
         "networkx.algorithms.triads.triadic_census.html#networkx.algorithms.triads.triadic_census"),
        ("networkx.to_scipy_sparse_array", "py:function", "reference/generated/"
         "networkx.convert_matrix.to_scipy_sparse_array.html#networkx.convert_matrix.to_scipy_sparse_array"),
    ],
    "igraph": [
        ("igraph.Graph", "py:class", "igraph.Graph.html"),
    ],
    "gymnasium": [
        ("gymnasium.Env", "py:class", "api/env/#$"),
        ("gymnasium.Wrapper", "py:class", "api/wrappers/#$"),
        ("gymnasium.make", "py:function", "api/registry/#$"),
        ("gymnasium.vector.VectorEnv", "py:class", "api/vector/#$"),
        ("gymnasium.spaces.Box", "py:class", "api/spaces/fundamental/#$"),
        ("gymnasium.spaces.Space", "py:class", "api/spaces/#$"),
    ],
    "pandas": [
        *((f"pandas.{name}", "py:class", "reference/api/$.html#$") for name in ("DataFrame", "Series", "Index")),
        ("pandas.read_csv", "py:function", "reference/api/$.html#$"),
    ],
    "matplotlib": [
        ("matplotlib.axes.Axes", "py:class", "api/_as_gen/$.html#$"),
        ("matplotlib.figure.Figure", "py:class", "api/_as_gen/$.html#$"),
        ("matplotlib.collections.LineCollection", "py:class", "api/collections_api.html#$"),
    ],
}


def inventory_text(project: str) -> bytes:
    """The plain-text (uncompressed) inventory of one project, objects in the order of ``OBJECTS``."""
    import sphobjinv as soi

    inv = soi.Inventory()
    inv.project, inv.version = PROJECTS[project][0], "stable"
    for name, kind, uri in OBJECTS[project]:
        domain, role = kind.split(":")
        head, tail = (uri[:-1], "$") if uri.endswith("$") else (uri, "")  # a final "$" is Sphinx's own shorthand
        uri = head.replace("$", name) + tail
        inv.objects.append(soi.DataObjStr(name=name, domain=domain, role=role, priority="1", uri=uri, dispname="-"))
    return inv.data_file(contract=True)


def write(out: Path = OUT) -> list[Path]:
    """Write every project's ``<project>.inv`` (zlib-compressed, as Sphinx writes them) into ``out``."""
    import sphobjinv as soi

    out.mkdir(parents=True, exist_ok=True)
    paths = []
    for project in PROJECTS:
        path = out / f"{project}.inv"
        soi.writebytes(str(path), soi.compress(inventory_text(project)))
        paths.append(path)
    return paths


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--out", type=Path, default=OUT, help="folder of the .inv files (default docs/_inventories)")
    for path in write(parser.parse_args(argv).out):
        print(path)


if __name__ == "__main__":
    main()
