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

from functools import cache
from importlib.resources import files

import numpy as np

from topokit.errors import ConstraintError, LabelMismatchError, UnknownNameError, named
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


@cache
def region_layers(preset: str) -> tuple[tuple[str, str], ...]:
    """Return the regions of a preset with their layers, as the authors' tables give them.

    Quirks resolved as in the module docstring: a region flagged both input and hidden (MGd of
    NET-31) is an input.

    Parameters
    ----------
    preset : {'NET-31', 'NET-46', 'NET-49'}
        The preset.

    Returns
    -------
    tuple of (str, str)
        ``((acronym, layer), ...)`` in the authors' row order, layer ``input``, ``hidden`` or
        ``motor``.

    Raises
    ------
    topokit.errors.UnknownNameError
        An unknown preset name.

    Examples
    --------
    >>> from collections import Counter
    >>> from atlas.presets import region_layers
    >>> Counter(layer for _, layer in region_layers("NET-31"))
    Counter({'hidden': 23, 'input': 6, 'motor': 2})
    >>> [acronym for acronym, layer in region_layers("NET-46") if layer == "motor"]
    ['MOp', 'MOs']
    """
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


@cache
def _authors_edges(edges: str) -> tuple[tuple[str, str, int], ...]:
    import pandas as pd

    with _bt_snn_file(AUTHORS_FILES[edges]).open("r") as fh:
        table = pd.read_csv(fh)
    signs = np.where(table.type == "ex", 1, -1)
    return tuple(zip(table.src_region.astype(str), table.dst_region.astype(str), signs.tolist()))


def shipped_connectome() -> Graph:
    """Return the graph the presets are cut from: the shipped ipsilateral connectome, all non-zero cells.

    This is the graph Wang et al. 2024 used (Oh et al. 2014, right -> right, every non-zero cell an
    edge, self-loops included, default roles).

    Returns
    -------
    topokit.Graph
        213 nodes (Allen acronyms, with roles), 16954 weighted directed edges.

    See Also
    --------
    atlas.load_connectome : The same graph under other hemispheres and edge rules.

    References
    ----------
    .. [1] Wang, Y. et al. (2024). Brain topology improved spiking neural network for efficient
       reinforcement learning of continuous control. Front. Neurosci. 18:1325062.
       https://doi.org/10.3389/fnins.2024.1325062
    .. [2] Oh, S. W. et al. (2014). A mesoscale connectome of the mouse brain. Nature 508,
       207-214. https://doi.org/10.1038/nature13186

    Examples
    --------
    >>> from atlas.presets import shipped_connectome
    >>> shipped_connectome()
    Graph('oh2014-ipsi-nonzero', 213 nodes, 16954 edges, directed)
    """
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
        raise UnknownNameError(f"{preset} region (missing from {named('the connectome', graph.name)})", missing[0], graph.nodes)


def preset(name: str, connectome=None, *, edges: str = "connectome", layers: str = "paper",
           sign_rule: str | None = None, excitatory_fraction: float = 0.7, seed=0,
           self_loops: bool | None = None) -> LayeredGraph:
    """Return one of the paper's topologies NET-31, NET-46 or NET-49 as a LayeredGraph.

    Regions and layers come from the authors' tables (:func:`region_layers`); the edges, by
    default, are every edge of ``connectome`` among those regions (the node-induced subgraph), with
    the connectome's weights. For NET-46 the authors' own edge lists are offered too (see the module
    docstring for the counts next to the paper's Figure 3 and Table 1).

    Parameters
    ----------
    name : {'NET-31', 'NET-46', 'NET-49'}
        The preset.
    connectome : topokit.Graph or atlas.Connectome, optional
        The graph the edges and weights come from; its nodes must include the preset's Allen
        acronyms. Default: :func:`shipped_connectome`.
    edges : {'connectome', 'authors', 'authors_trained'}, default 'connectome'
        ``connectome``: every edge among the regions; ``authors``: the authors' initial 720-edge
        NET-46; ``authors_trained``: the 802-edge topology of their trained NET-46 (the paper's
        counts). The last two exist for NET-46 only.
    layers : {'paper', 'roles'}, default 'paper'
        ``paper``: the authors' input/hidden/motor flags; ``roles``: the connectome's node roles
        (sensory -> input, motor -> motor, the rest hidden).
    sign_rule : {'edge', 'dale', 'authors'}, optional
        ``edge`` (each edge excitatory with probability ``excitatory_fraction``) or ``dale`` (one
        sign per source neuron), both seeded (:func:`topokit.layered.draw_signs`); ``authors``: the
        signs of the authors' file. Default: ``authors`` with the authors' edges, else ``edge``.
    excitatory_fraction : float, default 0.7
        Fraction of excitatory edges (or neurons, for ``dale``); the paper's 70%.
    seed : int or numpy.random.Generator, default 0
        Seed of the signs.
    self_loops : bool, optional
        Keep the diagonal cells. Default: no for connectome edges, yes for the authors' (their
        files have 16 self-loops).

    Returns
    -------
    topokit.LayeredGraph
        The preset's regions (in the authors' row order), layers, edges, weights and signs.

    Raises
    ------
    topokit.errors.UnknownNameError
        An unknown ``name``, ``edges`` or ``layers`` choice, or a preset region missing from
        ``connectome`` (the message names the closest nodes).
    topokit.errors.ConstraintError
        The authors' edges for a preset other than NET-46, ``sign_rule="authors"`` with connectome
        edges, ``layers="roles"`` on a graph without roles, or a ``connectome`` that is not a graph.
    topokit.errors.LabelMismatchError
        ``edges="authors"`` on a connectome that lacks some of the authors' edges.

    See Also
    --------
    compare_to_paper : The counts of every preset next to the paper's.

    References
    ----------
    .. [1] Wang, Y. et al. (2024). Brain topology improved spiking neural network for efficient
       reinforcement learning of continuous control. Front. Neurosci. 18:1325062.
       https://doi.org/10.3389/fnins.2024.1325062

    Examples
    --------
    >>> from atlas.presets import preset
    >>> preset("NET-31")
    LayeredGraph('NET-31', 6 input / 23 hidden / 2 motor, 448 edges, 314 exc / 134 inh)
    >>> preset("NET-46", edges="authors_trained")
    LayeredGraph('NET-46 (authors trained)', 8 input / 36 hidden / 2 motor, 802 edges, 575 exc / 227 inh)
    >>> preset("NET-31", sign_rule="dale").summary()["n_edges"]
    448
    >>> preset("NET-31", edges="authors")
    Traceback (most recent call last):
    ...
    topokit.errors.ConstraintError: the authors published their edge list for NET-46 only, not NET-31;
    use edges='connectome'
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
        raise LabelMismatchError(f"{named('the connectome', graph.name)} has no edge {s} -> {t}, which the authors' NET-46 uses "
                                 f"({len(absent)} such edges); use edges='connectome'")
    signs = (np.array([e[2] for e in authors], dtype=np.int8) if sign_rule == "authors"
             else draw_signs(src, sub.n_nodes, sign_rule, excitatory_fraction, seed))
    return LayeredGraph(sub.nodes, tuple(layer_of[a] for a in sub.nodes), src, dst, weights, signs,
                        name=f"{name} ({edges.replace('_', ' ')})")


def net31(connectome=None, **kwargs) -> LayeredGraph:
    """Return NET-31 (6 input / 23 hidden / 2 motor regions), as ``preset("NET-31", ...)``.

    Parameters
    ----------
    connectome : topokit.Graph or atlas.Connectome, optional
        The graph the edges and weights come from; its nodes must include the preset's Allen
        acronyms. Default: :func:`shipped_connectome`.
    **kwargs
        Keywords of :func:`preset` (``layers``, ``sign_rule``, ``excitatory_fraction``, ``seed``,
        ``self_loops``).

    Returns
    -------
    topokit.LayeredGraph
        The preset's regions (in the authors' row order), layers, edges, weights and signs.

    References
    ----------
    .. [1] Wang, Y. et al. (2024). Brain topology improved spiking neural network for efficient
       reinforcement learning of continuous control. Front. Neurosci. 18:1325062.
       https://doi.org/10.3389/fnins.2024.1325062

    Examples
    --------
    >>> from atlas.presets import net31
    >>> net31()
    LayeredGraph('NET-31', 6 input / 23 hidden / 2 motor, 448 edges, 314 exc / 134 inh)
    >>> net31(self_loops=True).n_edges
    460
    """
    return preset("NET-31", connectome, **kwargs)


def net46(connectome=None, *, edges: str = "connectome", **kwargs) -> LayeredGraph:
    """Return NET-46 (8 input / 36 hidden / 2 motor regions), as ``preset("NET-46", ...)``.

    ``edges="authors"`` gives the authors' exact 720-edge network with their signs,
    ``edges="authors_trained"`` the 802-edge topology of their trained one (the paper's counts).

    Parameters
    ----------
    connectome : topokit.Graph or atlas.Connectome, optional
        The graph the edges and weights come from. Default: :func:`shipped_connectome`.
    edges : {'connectome', 'authors', 'authors_trained'}, default 'connectome'
        Where the edges come from (see :func:`preset`).
    **kwargs
        Keywords of :func:`preset` (``layers``, ``sign_rule``, ``excitatory_fraction``, ``seed``,
        ``self_loops``).

    Returns
    -------
    topokit.LayeredGraph
        The preset's regions (in the authors' row order), layers, edges, weights and signs.

    References
    ----------
    .. [1] Wang, Y. et al. (2024). Brain topology improved spiking neural network for efficient
       reinforcement learning of continuous control. Front. Neurosci. 18:1325062.
       https://doi.org/10.3389/fnins.2024.1325062

    Examples
    --------
    >>> from atlas.presets import net46
    >>> net46()
    LayeredGraph('NET-46', 8 input / 36 hidden / 2 motor, 872 edges, 610 exc / 262 inh)
    >>> net46(edges="authors")
    LayeredGraph('NET-46 (authors)', 8 input / 36 hidden / 2 motor, 720 edges, 515 exc / 205 inh)
    """
    return preset("NET-46", connectome, edges=edges, **kwargs)


def net49(connectome=None, **kwargs) -> LayeredGraph:
    """Return NET-49 (10 input / 37 hidden / 2 motor regions), as ``preset("NET-49", ...)``.

    Parameters
    ----------
    connectome : topokit.Graph or atlas.Connectome, optional
        The graph the edges and weights come from; its nodes must include the preset's Allen
        acronyms. Default: :func:`shipped_connectome`.
    **kwargs
        Keywords of :func:`preset` (``layers``, ``sign_rule``, ``excitatory_fraction``, ``seed``,
        ``self_loops``).

    Returns
    -------
    topokit.LayeredGraph
        The preset's regions (in the authors' row order), layers, edges, weights and signs.

    References
    ----------
    .. [1] Wang, Y. et al. (2024). Brain topology improved spiking neural network for efficient
       reinforcement learning of continuous control. Front. Neurosci. 18:1325062.
       https://doi.org/10.3389/fnins.2024.1325062

    Examples
    --------
    >>> from atlas.presets import net49
    >>> net49()
    LayeredGraph('NET-49', 10 input / 37 hidden / 2 motor, 1021 edges, 715 exc / 306 inh)
    """
    return preset("NET-49", connectome, **kwargs)


def paper_networks(connectome=None) -> dict:
    """The paper's picks as LayeredGraphs, by name: NET-31, NET-46 and NET-49 with connectome edges,
    and NET-46 with the authors' initial and trained edges (the references of overlap tables).

    Examples
    --------
    >>> from atlas.presets import paper_networks
    >>> {name: net.n_edges for name, net in paper_networks().items()}
    {'NET-31': 448, 'NET-46': 872, 'NET-49': 1021, 'NET-46 (authors)': 720, 'NET-46 (authors trained)': 802}
    """
    nets = {name: preset(name, connectome) for name in PRESETS}
    nets["NET-46 (authors)"] = net46(connectome, edges="authors")
    nets["NET-46 (authors trained)"] = net46(connectome, edges="authors_trained")
    return nets


def compare_to_paper(connectome=None, seed=0):
    """Tabulate each preset's layer and edge counts next to the paper's.

    One row per preset and edge source: the three presets with connectome edges, then NET-46 with
    the authors' initial and trained edges. The paper's counts are Wang et al. 2024, Figure 3 and
    Section 3.3 (``PAPER_COUNTS``).

    Parameters
    ----------
    connectome : topokit.Graph or atlas.Connectome, optional
        The graph the edges come from. Default: :func:`shipped_connectome`.
    seed : int or numpy.random.Generator, default 0
        Seed of the signs (the excitatory / inhibitory counts depend on it).

    Returns
    -------
    pandas.DataFrame
        Columns ``preset``, ``edges``, ours (``n_input``, ``n_hidden``, ``n_motor``, ``n_edges``,
        ``n_excitatory``, ``n_inhibitory``) and the paper's (the same names prefixed ``paper_``).

    References
    ----------
    .. [1] Wang, Y. et al. (2024). Brain topology improved spiking neural network for efficient
       reinforcement learning of continuous control. Front. Neurosci. 18:1325062.
       https://doi.org/10.3389/fnins.2024.1325062

    Examples
    --------
    >>> from atlas.presets import compare_to_paper
    >>> compare_to_paper()[["preset", "edges", "n_hidden", "paper_n_hidden", "n_edges", "paper_n_edges"]]
       preset            edges  n_hidden  paper_n_hidden  n_edges  paper_n_edges
    0  NET-31       connectome        23              23      448            450
    1  NET-46       connectome        36              36      872            802
    2  NET-49       connectome        37              37     1021            904
    3  NET-46          authors        36              36      720            802
    4  NET-46  authors_trained        36              36      802            802
    """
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
