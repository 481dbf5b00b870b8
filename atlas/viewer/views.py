"""What the browser can show: a :class:`View` is a set of regions with weighted edges, signed
only where the source carries signs (a :class:`~topokit.LayeredGraph`).

Sources: the whole shipped connectome (the right hemisphere, or both), the paper's presets NET-31/46/49 (``atlas.presets``; also
the authors' own 720-edge NET-46 with their signs), NET-Rand (``topokit.netrand``), one link
community at a cut height (``topokit.link_communities``), a ``topokit.select`` candidate, or any
graph file (:data:`SOURCES`). A graph whose nodes are not Allen regions is placed by hand
(:func:`positioned`: node positions given, no brain meshes).

A view of a :class:`~topokit.LayeredGraph` colours its regions by layer as the paper's Figure 3D-F
(input as sensory, hidden as memory, motor as motor); a view of a graph by the regions' roles.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cache, cached_property, lru_cache
from pathlib import Path

import numpy as np
import pandas as pd

from topokit.errors import ConstraintError, InvalidGraphError, UnknownNameError, closest_names
from topokit.graph import Graph
from topokit.io import read_graph
from topokit.layered import LayeredGraph
from topokit.validation import check_number

from atlas import presets
from atlas.connectome import load_connectome, regions
from atlas.viewer import scene

PRESETS = {"net31": "NET-31", "net46": "NET-46", "net49": "NET-49", "net46-authors": "NET-46"}
SOURCES = ("connectome", "both-hemispheres", *PRESETS, "netrand", "community", "candidate")  # and "file" with a path
LAYER_ROLE = {"input": "sensory", "hidden": "memory", "motor": "motor"}
LEFT_SUFFIX = "_L"  # atlas.load_connectome(hemisphere="both") names left-hemisphere nodes ACAd_L


@dataclass(frozen=True, eq=False)
class View:
    """What one view of the browser draws: a set of regions and their weighted, directed edges.

    ``graph`` is a :class:`topokit.LayeredGraph` (its own signs and layers; ``signs_from`` says
    where they come from) or a :class:`topokit.Graph` (unsigned; self-loops not drawn, e.g. the
    mouse connectome [1]_), whose nodes are Allen acronyms (``X_L`` = left hemisphere) unless
    ``positions`` places them by hand.
    ``clusters`` maps a region to the link communities it belongs to, where known; ``context`` is a
    view drawn greyed beneath (the whole connectome under one of its link communities). A view of a
    LayeredGraph colours its regions by layer as the paper's Figure 3D-F [2]_ (input as sensory,
    hidden as memory, motor as motor). Frozen; build one with :func:`view_of` or
    :func:`positioned`, or take one of the sources of :mod:`atlas.viewer.views`.

    Parameters
    ----------
    name : str
        The name the panel and the status line show.
    graph : topokit.Graph or topokit.LayeredGraph
        What is drawn. The node names are checked against the Allen regions only when the view is
        laid out (:meth:`atlas.viewer.app.Viewer.show`), not here.
    clusters : dict of str to tuple of int, optional
        Node name -> the (1-based) link communities that contain it; default none known.
    note : str, optional
        A remark the panel shows with the view (e.g. ``"16 self-loops not drawn"``); default ``""``.
    signs_from : str, optional
        Where the signs come from, for the legend (:attr:`signs_legend`); default
        ``"the LayeredGraph's own signs"``. Unused for an unsigned Graph.
    context : View or None, optional
        A view drawn thin and grey beneath this one; default None (none).
    positions : numpy.ndarray of shape (n_nodes, 3) or None, optional
        World coordinates (mm) of a graph placed by hand, no brain meshes; default None: each node
        at its Allen region's centroid.

    See Also
    --------
    view_of : A view of a graph, with its name defaulted.
    positioned : A view of a graph whose nodes are not Allen regions.

    References
    ----------
    .. [1] Oh, S. W. et al. (2014). A mesoscale connectome of the mouse brain. Nature 508,
       207-214. https://doi.org/10.1038/nature13186
    .. [2] Wang, Y. et al. (2024). Brain topology improved spiking neural network for efficient
       reinforcement learning of continuous control. Front. Neurosci. 18:1325062.

    Examples
    --------
    >>> import numpy as np, topokit
    >>> g = topokit.from_numpy(np.array([[0.5, 1.0, 0], [0, 0, 2.0], [0, 0, 0]]), nodes=["MOp", "MOs", "CP"])
    >>> v = View("motor loop", g)
    >>> v.n_nodes, v.n_edges, v.layered  # the self-loop MOp -> MOp is not drawn
    (3, 2, False)
    >>> [(v.nodes[i], v.nodes[j], float(w)) for i, j, w in zip(v.sources, v.targets, v.weights)]
    [('MOp', 'MOs', 1.0), ('MOs', 'CP', 2.0)]
    >>> [s.tolist() for s in v.strengths()]  # in-strength, out-strength per node
    [[0.0, 1.0, 2.0], [1.0, 2.0, 0.0]]
    >>> v.touches(v.nodes.index("MOs")).tolist()
    [True, True]
    >>> v.signs is None, v.signs_legend
    (True, '')
    """

    name: str
    graph: Graph | LayeredGraph
    clusters: dict = field(default_factory=dict)
    note: str = ""
    signs_from: str = "the LayeredGraph's own signs"
    context: View | None = None
    positions: np.ndarray | None = None  # (n, 3) world coordinates of a graph placed by hand; None: Allen centroids

    @property
    def allen(self) -> bool:
        """Whether the nodes are Allen regions drawn at their centroids with their meshes."""
        return self.positions is None

    @property
    def layered(self) -> bool:
        """Whether the graph is a :class:`topokit.LayeredGraph` (signed, with input / hidden / motor layers)."""
        return isinstance(self.graph, LayeredGraph)

    @property
    def default_color_by(self) -> str:
        """The colouring a view opens in: ``"role"`` for a LayeredGraph (its layers) or a graph placed
        by hand, ``"division"`` (Allen's anatomy) for any other graph on the atlas, whose roles are the
        network roles of Wang et al. 2024, not anatomy."""
        return "division" if self.allen and not self.layered else "role"

    @property
    def nodes(self) -> tuple[str, ...]:
        """The node names in the graph's order (Allen acronyms, ``X_L`` for the left hemisphere)."""
        return tuple(self.graph.nodes)

    @property
    def roles(self) -> tuple[str, ...] | None:
        """Per-node roles: a LayeredGraph's layers as sensory / memory / motor, a Graph's own roles."""
        return tuple(LAYER_ROLE[layer] for layer in self.graph.layers) if self.layered else self.graph.roles

    @cached_property
    def _edges(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        g = self.graph
        if self.layered:
            return g.sources, g.targets, g.weights, g.signs
        src, dst, w = g.edges()
        keep = src != dst
        return np.asarray(src[keep], np.int64), np.asarray(dst[keep], np.int64), np.asarray(w[keep], np.float64), None

    @property
    def sources(self) -> np.ndarray:
        """Edge sources (node indices into :attr:`nodes`), int64, one per drawn edge."""
        return self._edges[0]

    @property
    def targets(self) -> np.ndarray:
        """Edge targets (node indices into :attr:`nodes`), int64, one per drawn edge."""
        return self._edges[1]

    @property
    def weights(self) -> np.ndarray:
        """Edge strengths, > 0, float64, one per drawn edge."""
        return self._edges[2]

    @property
    def signs(self) -> np.ndarray | None:
        """Edge signs, +1 excitatory / -1 inhibitory, one per drawn edge; None if unsigned (a Graph)."""
        return self._edges[3]

    @property
    def signs_legend(self) -> str:
        """``"signs: 70% excitatory, <where from>"``, or ``""`` for an unsigned view."""
        if self.signs is None:
            return ""
        return f"signs: {100 * float(np.mean(self.signs > 0)) if self.n_edges else 0:.0f}% excitatory, {self.signs_from}"

    @property
    def n_nodes(self) -> int:
        """The number of regions (nodes) of the view."""
        return len(self.nodes)

    @property
    def n_edges(self) -> int:
        """The number of edges the view draws (a Graph's self-loops are not counted)."""
        return len(self.sources)

    def strengths(self) -> tuple[np.ndarray, np.ndarray]:
        """In-strength and out-strength of every node: s_in(i) = sum_j w_ji, s_out(i) = sum_j w_ij.

        Sums over the drawn edges only (a Graph's self-loops are left out), whatever the viewer's
        threshold.

        Returns
        -------
        in_strength : numpy.ndarray of float64, shape (n_nodes,)
            The sum of the weights of the edges into each node.
        out_strength : numpy.ndarray of float64, shape (n_nodes,)
            The sum of the weights of the edges out of each node.
        """
        n = self.n_nodes
        return (np.bincount(self.targets, self.weights, minlength=n),
                np.bincount(self.sources, self.weights, minlength=n))

    def touches(self, node: int) -> np.ndarray:
        """Boolean mask of the edges into or out of node index ``node``.

        Parameters
        ----------
        node : int
            A node index into :attr:`nodes` (``view.nodes.index("MOp")`` for a name).

        Returns
        -------
        numpy.ndarray of bool, shape (n_edges,)
            True for each edge whose source or target is ``node``.
        """
        return (self.sources == node) | (self.targets == node)


def view_of(obj, name: str | None = None, *, clusters=None, note: str = "", signs_from: str | None = None,
            context: View | None = None) -> View:
    """A :class:`View` of a :class:`topokit.LayeredGraph` or a :class:`topokit.Graph`.

    The view takes the graph's name unless given one; its nodes must be Allen acronyms (``X_L``
    for the left hemisphere) by the time it is drawn (a graph whose nodes are not Allen regions is
    placed with :func:`positioned`). A LayeredGraph keeps its own signs and layers (regions coloured
    by layer as the paper's Figure 3D-F [1]_); a Graph is drawn unsigned, its self-loops left out.

    Parameters
    ----------
    obj : topokit.Graph or topokit.LayeredGraph
        The graph to view (e.g. ``atlas.load_connectome().graph`` or ``atlas.presets.net46()``).
    name : str, optional
        The view's name; default the graph's own ``name``.
    clusters : dict of str to tuple of int, optional
        Node name -> the (1-based) link communities that contain it; default none.
    note : str, optional
        A remark the panel shows with the view; default ``""``.
    signs_from : str, optional
        Where a LayeredGraph's signs come from, for the legend; default
        ``"the LayeredGraph's own signs"``.
    context : View, optional
        A view drawn thin and grey beneath this one; default None.

    Returns
    -------
    View
        The view, for :meth:`atlas.viewer.app.Viewer.show`, :func:`atlas.viewer.screenshot.snapshot`
        or :func:`atlas.viewer.export.export_html`.

    Raises
    ------
    topokit.errors.ConstraintError
        When ``obj`` is neither a topokit.Graph nor a topokit.LayeredGraph.

    References
    ----------
    .. [1] Wang, Y. et al. (2024). Brain topology improved spiking neural network for efficient
       reinforcement learning of continuous control. Front. Neurosci. 18:1325062.

    Examples
    --------
    >>> import atlas
    >>> v = view_of(atlas.presets.net46())
    >>> v.name, v.n_nodes, v.n_edges, v.layered
    ('NET-46', 46, 872, True)
    >>> v.signs_legend
    "signs: 70% excitatory, the LayeredGraph's own signs"
    >>> sorted(set(v.roles))
    ['memory', 'motor', 'sensory']
    """
    if not isinstance(obj, (Graph, LayeredGraph)):
        raise ConstraintError(f"a view shows a topokit.Graph or LayeredGraph, got {type(obj).__name__}")
    return View(name or obj.name, obj, dict(clusters or {}), note,
                signs_from or View.signs_from, context)


def positioned(graph, positions, name: str | None = None) -> View:
    """A view of a graph whose nodes are not Allen regions (a C. elegans connectome, a circuit):
    each node drawn at its given position, no brain meshes, coloured by role.

    Parameters
    ----------
    graph : topokit.Graph or topokit.LayeredGraph
        The graph; its edges are drawn as directed segments with arrowheads (a LayeredGraph's signs
        in teal / magenta, otherwise by strength).
    positions : array_like of shape (n, 3), or mapping of node name to (x, y, z)
        Where each node sits, in any unit: the layout is centred and scaled (one factor for all
        axes) to the size of a mouse brain, as :func:`atlas.viewer.scene.fit_positions`.
    name : str, optional
        The view's name (default: the graph's).

    Returns
    -------
    View
        The view, for :class:`~atlas.viewer.app.Viewer.show`, :func:`~atlas.viewer.screenshot.snapshot`
        or :func:`~atlas.viewer.gui.view_graph`.

    Examples
    --------
    >>> import numpy as np, topokit
    >>> g = topokit.from_numpy(np.array([[0, 1.0, 0], [0, 0, 2.0], [0.5, 0, 0]]), nodes=["AVA", "AVB", "PVC"])
    >>> v = positioned(g, {"AVA": (0, 0, 0), "AVB": (10, 0, 0), "PVC": (5, 5, 0)})
    >>> v.n_nodes, v.n_edges, v.allen
    (3, 3, False)
    """
    if not isinstance(graph, (Graph, LayeredGraph)):
        raise ConstraintError(f"a view shows a topokit.Graph or LayeredGraph, got {type(graph).__name__}")
    nodes = list(graph.nodes)
    if hasattr(positions, "keys"):
        missing = [n for n in nodes if n not in positions]
        if missing:
            shown = ", ".join(map(repr, missing[:10])) + (f" and {len(missing) - 10} more" if len(missing) > 10 else "")
            raise InvalidGraphError(f"positions has no entry for {len(missing)} node{'s' if len(missing) > 1 else ''}: "
                                    f"{shown}; give every node of the graph an (x, y, z)")
        positions = [positions[n] for n in nodes]
    try:
        p = np.asarray(positions, dtype=np.float64)
    except (TypeError, ValueError):
        raise InvalidGraphError("positions must be numbers: an (n, 3) array or a mapping node -> (x, y, z)") from None
    if p.shape != (len(nodes), 3):
        raise InvalidGraphError(f"positions must have shape ({len(nodes)}, 3), one (x, y, z) row per node of the "
                                f"graph, got {p.shape}")
    if not np.isfinite(p).all():
        raise InvalidGraphError("positions must be finite; rows " +
                                ", ".join(map(str, np.flatnonzero(~np.isfinite(p).all(axis=1))[:10])) + " are not")
    return View(name or graph.name, graph, positions=scene.fit_positions(p),
                signs_from="the LayeredGraph's own signs")


def layout(view: View) -> tuple[pd.DataFrame, np.ndarray]:
    """The region table of a view (:func:`placement` for Allen nodes; for a graph placed by hand the
    node name as acronym and name, no division or hemisphere) and its nodes' world positions."""
    if view.allen:
        table = placement(view.nodes, view.roles)
        return table, scene.ccf_to_world(table[["ap", "dv", "ml"]].to_numpy())
    roles = view.roles or ("other",) * view.n_nodes
    table = pd.DataFrame({"node": view.nodes, "acronym": view.nodes, "hemisphere": "", "name": view.nodes,
                          "division": "", "role": roles})
    return table, view.positions


def check_height(height) -> float:
    """A link-community cut height (1 - similarity) in [0, 1]."""
    return float(check_number("cut height", height, low=0, high=1))


def check_threshold(threshold) -> float:
    """An edge-strength threshold, >= 0 (0 draws every edge)."""
    return float(check_number("threshold", threshold, low=0))


def placement(nodes, roles=None) -> pd.DataFrame:
    """Region table rows for these nodes with ``ap``, ``dv``, ``ml`` centroid columns (um): right
    hemisphere, or left for ``X_L``; ``roles`` replaces the atlas roles. A node that is not one of
    the 213 regions raises, naming every such node."""
    table = regions().set_index("acronym")
    acronyms = [node[: -len(LEFT_SUFFIX)] if node.endswith(LEFT_SUFFIX) else node for node in nodes]
    unknown = [node for node, acronym in zip(nodes, acronyms) if acronym not in table.index]
    if unknown:
        raise InvalidGraphError(_unknown_regions(unknown, list(table.index)))
    rows = []
    for k, (node, acronym) in enumerate(zip(nodes, acronyms)):
        left = acronym != node
        row = table.loc[acronym]
        side = "left" if left else "right"
        rows.append({"node": node, "acronym": acronym, "hemisphere": side, "name": row["name"],
                     "division": row.division, "role": row.role if roles is None else roles[k],
                     "color_hex": row.color_hex, "division_color_hex": row.division_color_hex,
                     "ap": row[f"ap_um_{side}"], "dv": row[f"dv_um_{side}"], "ml": row[f"ml_um_{side}"]})
    return pd.DataFrame(rows)


def _unknown_regions(unknown: list[str], known: list[str]) -> str:
    """One sentence naming every unknown node, with the closest acronyms where there are any."""
    def named(node):
        close = closest_names(node.removesuffix(LEFT_SUFFIX), known, n=2)
        return repr(node) + (f" (did you mean {' or '.join(map(repr, close))}?)" if close else "")

    shown = ", ".join(named(n) for n in unknown[:10]) + (f" and {len(unknown) - 10} more" if len(unknown) > 10 else "")
    return (f"{len(unknown)} node{'s are' if len(unknown) > 1 else ' is'} not an Allen region acronym: {shown}; "
            f"the viewer places each node at one of the {len(known)} region centroids (X_L for the left "
            "hemisphere, e.g. MOp_L); see atlas.regions() for the acronyms")


# -- sources ----------------------------------------------------------------------------------------
@lru_cache(maxsize=1)
def connectome_graph() -> Graph:
    return load_connectome().graph


@lru_cache(maxsize=1)
def connectome() -> View:
    """All 213 regions and every non-zero ipsilateral cell (self-loops not drawn)."""
    g = connectome_graph()
    return view_of(g, "connectome", note=f"{g.n_self_loops} self-loops not drawn")


@lru_cache(maxsize=1)
def both_hemispheres() -> View:
    """The 213 regions in each hemisphere (``X_L`` on the left) with ipsi- and contralateral edges
    (``atlas.load_connectome("both")``; every injection was on the right, so left regions only receive)."""
    g = load_connectome("both").graph
    return view_of(g, "both hemispheres", note="the left regions only receive: every injection was on the right")


@cache
def preset(name: str) -> View:
    """``net31``, ``net46``, ``net49`` (every connectome edge among the paper's regions, signs
    drawn 70% excitatory, seed 0) or ``net46-authors`` (the authors' 720 edges and signs), from ``atlas.presets``."""
    if name not in PRESETS:
        raise UnknownNameError("preset", name, list(PRESETS))
    edges = "authors" if name.endswith("-authors") else "connectome"
    layered = presets.preset(PRESETS[name], connectome_graph(), edges=edges)
    signs_from = ("the authors' NET-46 file" if edges == "authors"
                  else "assigned at random per edge by the NET rule (seed 0); the tracer data has no signs")
    return view_of(layered, layered.name, signs_from=signs_from)


@lru_cache(maxsize=8)
def net_rand(seed: int = 0) -> View:
    """NET-Rand: NET-46's nodes per layer and edge count, wired uniformly at random (``seed``)."""
    from topokit import netrand

    check_number("NET-Rand seed", seed, low=0, integer=True)
    return view_of(netrand.net_rand(presets.net46(connectome_graph()), seed=seed), f"NET-Rand (seed {seed})",
                   signs_from=f"drawn at random per edge with the wiring (seed {seed})")


@lru_cache(maxsize=1)
def connectome_communities():
    """``topokit.link_communities`` of the shipped connectome, default settings (computed once)."""
    from topokit.linkcomm import link_communities  # numba: imported when a view needs it, not at start

    return link_communities(connectome_graph())


@lru_cache(maxsize=8)
def community_cut(height: float):
    """The link-community partition of the shipped connectome cut at ``height`` (cached)."""
    return connectome_communities().cut(height)


def memberships(part, nodes, names=None) -> dict[str, tuple[int, ...]]:
    """For each node name, the (1-based) link communities of ``part`` that contain it; ``names``: the
    node names of the graph ``part`` cuts (default the shipped connectome's)."""
    names = connectome_graph().nodes if names is None else names
    out: dict[str, list[int]] = {}
    for k, members in enumerate(part.node_sets):
        for i in members:
            out.setdefault(names[int(i)], []).append(k + 1)
    return {n: tuple(out.get(n, ())) for n in nodes}


def community(height: float = 0.8, k: int = 1) -> View:
    """Link community number ``k`` (1 = largest) of the cut at ``height``: its links and nodes."""
    part = community_cut(round(float(height), 4))
    if not 1 <= k <= part.n_clusters:
        raise ConstraintError(f"link community number must be in 1..{part.n_clusters} at height {height:g}, got {k}")
    graph = part.cluster_graph(k - 1)
    return view_of(graph, f"community {k}/{part.n_clusters} at h={height:g}",
                   clusters=memberships(part, graph.nodes), context=connectome())


READABLE_REGIONS = 60  # the community view opens on a community of at most this many regions (select's range)


def readable_community(height: float = 0.8, max_regions: int = READABLE_REGIONS) -> int:
    """The number of the largest link community at ``height`` with at most ``max_regions`` regions
    (community 1 at the paper's 0.8 holds 200 of the 213 regions: it looks like the whole connectome)."""
    part = community_cut(round(float(height), 4))
    sizes = [len(members) for members in part.node_sets]
    fitting = [k for k, size in enumerate(sizes) if size <= max_regions]
    return 1 + (max(fitting, key=lambda k: (sizes[k], -k)) if fitting else 0)


@lru_cache(maxsize=1)
def _candidates() -> tuple:
    from topokit.selection import select

    return tuple(select(connectome_graph(), link_communities=connectome_communities()).candidates)


def candidate(rank: int = 1) -> View:
    """The ``rank``-th (1 = best) ``topokit.select`` candidate of the shipped connectome."""
    found = _candidates()
    if not 1 <= rank <= len(found):
        raise ConstraintError(f"candidate rank must be in 1..{len(found)}, got {rank}")
    cand = found[rank - 1]
    return view_of(cand.layered, f"candidate {rank}/{len(found)} (cluster {cand.cluster} at h={cand.height:g})",
                   signs_from="drawn at random per edge by topokit.select (seed 0); the tracer data has no signs")


def from_file(path) -> View:
    """A graph file (CSV matrix, edge list or GraphML) whose nodes are region acronyms (checked)."""
    graph = read_graph(Path(path))
    placement(graph.nodes)
    return view_of(graph, Path(path).name)


def build(source: str, *, height: float = 0.8, community_k: int = 1, rank: int = 1, seed: int = 0,
          path=None) -> View:
    """The view of one source by name (see :data:`SOURCES`; ``file`` needs ``path``); ``height`` is
    checked whatever the source (the panel's cut-height slider starts there)."""
    check_height(height)
    if source == "connectome":
        return connectome()
    if source == "both-hemispheres":
        return both_hemispheres()
    if source in PRESETS:
        return preset(source)
    if source == "netrand":
        return net_rand(seed)
    if source == "community":
        return community(height, community_k)
    if source == "candidate":
        return candidate(rank)
    if source == "file" and path is not None:
        return from_file(path)
    raise UnknownNameError("view source", source, [*SOURCES, *(["file"] if path else [])])
