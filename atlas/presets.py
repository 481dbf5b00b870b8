"""The paper's three hand-picked topologies NET-31, NET-46 and NET-49 (Wang et al. 2024, Section 3.3,
Figure 3A-C, Table 1) as :class:`~topokit.layered.LayeredGraph` presets.

Regions and layers come from the authors' tables (``atlas/data/bt_snn/Circuit-*_regions.csv``: input,
intermediate (hidden) and output (motor) flags). Two quirks of those tables, resolved here so the
layer counts match the paper's own (6/23/2, 8/36/2, 10/37/2):

- NET-31 flags MGd both input and hidden: it is taken as **input** (the paper counts 6 inputs and 23
  hidden; with MGd hidden too there would be 24).
- NET-49 lists MOB and SSp-bfd as **hidden**, though they are sensory by the atlas role rule: they
  stay hidden, as the paper counts 10 inputs and 37 hidden. Pass ``layers="roles"`` to layer every
  preset by the connectome's roles instead (sensory -> input, motor -> motor, the rest hidden).

Edges: ``edges="connectome"`` (default) takes every edge of the connectome among the preset's regions
(the node-induced subgraph of the shipped ipsilateral matrix, all non-zero cells, as the paper used).
For NET-46 the authors' own networks are offered too, with their ex/inh signs and all their 16
self-loops, weights from the connectome (the files' initial weights are the same cells rounded to 4
decimals):

- ``net46(edges="authors")``: the initial 720-edge NET-46 (``Halfcheetah_46_edges.csv``, a link
  cluster: 720 of the 888 cells among the 46 regions), 515 excitatory / 205 inhibitory;
- ``net46(edges="authors_trained")``: the topology of the authors' trained HalfCheetah network
  (``Halfcheetah_46-optimized_edges.csv``): those 720 plus 82 more connectome edges among the 46
  regions, 802 edges, 575 / 227, exactly the paper's NET-46 counts (so the paper reported the trained
  file; its trained weights, 222 of them 0, are not used here).

When no ``connectome`` graph is passed, the shipped connectome is used
(:func:`atlas.load_connectome`, ipsilateral, all non-zero cells). Pass ``connectome=`` (any
:class:`~topokit.graph.Graph` whose nodes are the Allen acronyms) to use another matrix.

Counts next to the paper's (default seed 0, per-edge signs at 70% excitatory; see
:func:`compare_to_paper`): the layers match exactly; the edges:

=========  ================  ========================================  ============================================
preset     paper             ours                                      why different
=========  ================  ========================================  ============================================
NET-31     450 (361 / 89)    448 (314 / 134); 460 with 12 loops        the paper's edge set is unpublished: no
                                                                       subset rule we tried gives 450
NET-46     802 (575 / 227)   872 (610 / 262); authors 720 (515 /       the paper counted the authors' trained file:
                             205); authors_trained 802 (575 / 227)     authors_trained matches exactly
NET-49     904 (713 / 191)   1021 (715 / 306); 1053 with 32 loops      unpublished, as NET-31 (likely a link
                                                                       cluster of a trained network too)
=========  ================  ========================================  ============================================

The paper's E/I splits (80%, 72%, 79% excitatory) are not the 70% it states for NET-31 and NET-49;
ours are exactly 70% (``excitatory_fraction``) unless the authors' signs are used.
"""

from __future__ import annotations

from functools import lru_cache
from importlib.resources import files

import numpy as np

from topokit.errors import ConstraintError, LabelMismatchError, UnknownNameError
from topokit.graph import Graph
from topokit.layered import ROLE_TO_LAYER, LayeredGraph, draw_signs
from topokit.validation import check_choice

from atlas.connectome import load_connectome

PRESETS = ("NET-31", "NET-46", "NET-49")
EDGE_SOURCES = ("connectome", "authors", "authors_trained")
LAYER_SOURCES = ("paper", "roles")
PAPER_COUNTS = {  # Wang et al. 2024, Figure 3 / Section 3.3
    "NET-31": {"n_input": 6, "n_hidden": 23, "n_motor": 2, "n_edges": 450, "n_excitatory": 361, "n_inhibitory": 89},
    "NET-46": {"n_input": 8, "n_hidden": 36, "n_motor": 2, "n_edges": 802, "n_excitatory": 575, "n_inhibitory": 227},
    "NET-49": {"n_input": 10, "n_hidden": 37, "n_motor": 2, "n_edges": 904, "n_excitatory": 713, "n_inhibitory": 191},
}
AUTHORS_FILES = {"authors": "Halfcheetah_46_edges.csv", "authors_trained": "Halfcheetah_46-optimized_edges.csv"}


def _bt_snn_file(name: str):
    return files("atlas") / "data" / "bt_snn" / name


@lru_cache(maxsize=None)
def region_layers(preset: str) -> tuple[tuple[str, str], ...]:
    """``((acronym, layer), ...)`` of a preset in the authors' row order, quirks resolved as in
    the module docstring (a region flagged input wins over hidden)."""
    import pandas as pd

    check_choice("preset", preset, PRESETS)
    with _bt_snn_file(f"Circuit-{preset[4:]}_regions.csv").open("r") as fh:
        table = pd.read_csv(fh)
    flags = table[["input", "intermediate", "output"]].fillna(0).astype(int).to_numpy()
    out = []
    for acronym, (is_in, is_hidden, is_out) in zip(table.acronym, flags):
        layer = "motor" if is_out else "input" if is_in else "hidden" if is_hidden else None
        if layer is None:
            raise ConstraintError(f"{preset}: region {acronym} has no layer flag in the authors' table")
        out.append((str(acronym), layer))
    return tuple(out)


@lru_cache(maxsize=None)
def _authors_edges(edges: str) -> tuple[tuple[str, str, int], ...]:
    import pandas as pd

    with _bt_snn_file(AUTHORS_FILES[edges]).open("r") as fh:
        table = pd.read_csv(fh)
    signs = np.where(table.type == "ex", 1, -1)
    return tuple(zip(table.src_region.astype(str), table.dst_region.astype(str), signs.tolist()))


def shipped_connectome() -> Graph:
    """The shipped Oh 2014 ipsilateral connectome, all non-zero cells (the paper's graph)."""
    return load_connectome("ipsi", "nonzero").graph


def _as_connectome(connectome) -> Graph:
    if connectome is None:
        return shipped_connectome()
    graph = getattr(connectome, "graph", connectome)  # accept an atlas.Connectome too
    if not isinstance(graph, Graph):
        raise ConstraintError(f"connectome must be a topokit.Graph (or atlas.Connectome), got {type(connectome).__name__}")
    return graph


def _require_regions(graph: Graph, regions, preset: str) -> None:
    known = set(graph.nodes)
    missing = [r for r in regions if r not in known]
    if missing:
        raise UnknownNameError(f"{preset} region (missing from the connectome {graph.name!r})", missing[0], graph.nodes)


def preset(name: str, connectome=None, *, edges: str = "connectome", layers: str = "paper",
           sign_rule: str | None = None, excitatory_fraction: float = 0.7, seed=0,
           self_loops: bool | None = None) -> LayeredGraph:
    """One of ``NET-31``, ``NET-46``, ``NET-49`` as a LayeredGraph (see the module docstring).

    ``sign_rule``: ``edge`` or ``dale`` (:func:`~topokit.layered.draw_signs`, seeded), or ``authors``
    (the signs of the authors' file; the default with the authors' edges, else ``edge``).
    ``self_loops``: keep the diagonal cells (default: no for connectome edges, yes for the authors').
    """
    check_choice("edge source", edges, EDGE_SOURCES)
    check_choice("layer source", layers, LAYER_SOURCES)
    table = region_layers(name)
    by_authors = edges in AUTHORS_FILES
    if by_authors and name != "NET-46":
        raise ConstraintError(f"the authors published their edge list for NET-46 only, not {name}; use edges='connectome'")
    sign_rule = sign_rule or ("authors" if by_authors else "edge")
    if sign_rule == "authors" and not by_authors:
        raise ConstraintError("sign_rule='authors' needs edges='authors' or 'authors_trained' (only those files carry signs)")
    self_loops = by_authors if self_loops is None else self_loops
    graph = _as_connectome(connectome)
    regions = [a for a, _ in table]
    _require_regions(graph, regions, name)
    if layers == "paper":
        layer_of = dict(table)
    else:
        if graph.roles is None:
            raise ConstraintError("layers='roles' needs a connectome with node roles")
        layer_of = {a: ROLE_TO_LAYER[graph.role_of(a)] for a in regions}
    sub = graph.subgraph(regions)
    if edges == "connectome":
        return LayeredGraph.from_graph(sub, layer_of, sign_rule=sign_rule, excitatory_fraction=excitatory_fraction,
                                       seed=seed, name=name, self_loops=self_loops)
    authors = [e for e in _authors_edges(edges) if self_loops or e[0] != e[1]]
    src, dst = sub.indices([e[0] for e in authors]), sub.indices([e[1] for e in authors])
    weights = np.asarray(sub.adjacency[src, dst]).ravel()
    absent = np.flatnonzero(weights <= 0)
    if len(absent):
        s, t, _ = authors[absent[0]]
        raise LabelMismatchError(f"the connectome {graph.name!r} has no edge {s} -> {t}, which the authors' NET-46 uses "
                                 f"({len(absent)} such edges); use edges='connectome'")
    signs = (np.array([e[2] for e in authors], dtype=np.int8) if sign_rule == "authors"
             else draw_signs(src, sub.n_nodes, sign_rule, excitatory_fraction, seed))
    return LayeredGraph(sub.nodes, tuple(layer_of[a] for a in sub.nodes), src, dst, weights, signs,
                        name=f"{name} ({edges.replace('_', ' ')})")


def net31(connectome=None, **kwargs) -> LayeredGraph:
    """NET-31 (6 input / 23 hidden / 2 motor); keywords as :func:`preset`."""
    return preset("NET-31", connectome, **kwargs)


def net46(connectome=None, *, edges: str = "connectome", **kwargs) -> LayeredGraph:
    """NET-46 (8 / 36 / 2); ``edges="authors"`` gives the authors' exact 720-edge network,
    ``edges="authors_trained"`` the 802-edge topology of their trained one (the paper's counts)."""
    return preset("NET-46", connectome, edges=edges, **kwargs)


def net49(connectome=None, **kwargs) -> LayeredGraph:
    """NET-49 (10 / 37 / 2); keywords as :func:`preset`."""
    return preset("NET-49", connectome, **kwargs)


def compare_to_paper(connectome=None, seed=0):
    """A table of each preset's counts (ours) next to the paper's, one row per preset and edge source."""
    import pandas as pd

    rows = []
    variants = [(p, "connectome") for p in PRESETS] + [("NET-46", "authors"), ("NET-46", "authors_trained")]
    for name, edges in variants:
        ours = preset(name, connectome, edges=edges, seed=seed).summary()
        paper = PAPER_COUNTS[name]
        rows.append({"preset": name, "edges": edges,
                     **{f"{k}": ours[k] for k in paper}, **{f"paper_{k}": v for k, v in paper.items()}})
    return pd.DataFrame(rows)


__all__ = ["shipped_connectome", "PRESETS", "PAPER_COUNTS", "preset", "net31", "net46", "net49", "region_layers", "compare_to_paper"]
