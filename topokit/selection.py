"""Automatic topology search: candidate sub-networks from the link-community hierarchy, filtered by
stated rules (Wang et al. 2024, Sections 3.3 and 3.5).

Where the paper relied on "biological experts" to pick clusters, :func:`select` cuts the link
dendrogram at several heights (0.8, the paper's cut, among them), takes every link community of every
cut as a candidate, and keeps those that pass the :class:`Rules`. Rules and their paper defaults:

================  ==============  =============================================================
rule              default         meaning
================  ==============  =============================================================
n_nodes           30 .. 60        regions touched by the cluster's links (the paper's 30-60 band)
min_sensory       1               at least k sensory regions (they become the input layer)
min_memory        1               at least k memory regions (hippocampus / basal ganglia)
min_motor         1               at least one motor region (the output layer)
connectedness     10 .. 40        community connectedness, Eq. 4 (the paper's 10-40 band)
density           none            edges / n(n-1) of the candidate's LayeredGraph, (low, high)
ei_ratio          none            excitatory / inhibitory edges of the candidate's LayeredGraph
================  ==============  =============================================================

Rules are applied in that order; the :attr:`Selection.report` says how many (height, cluster)
pairs each one removed. A cluster that appears at several heights (the same link set) is one
candidate, listing every height it appears at.

Default ranking (``rank="links"``): most links in the community first (then more regions). Why: a
community's own link count is how much of the connectome's structure it captures. On the Oh 2014
matrix many 30-60-region link communities are *stars* (every link touches one hub region, so
links = regions - 1, e.g. the two 30-60-region clusters at the paper's cut 0.8 are the links of PMd
and of SF); ranking by links puts the communities with real internal structure first. Measured
(``python -m bench.select``, wang2024 link communities, default heights, top 10), "links" is also the
ranking that comes closest to the paper's picks: best region Jaccard 0.34 / 0.27 / 0.29 and edge
Jaccard 0.13 / 0.10 / 0.12 with NET-31 / 46 / 49, against 0.34 / 0.26 / 0.24 for "persistence".
Those figures are modest, and the ceiling is low: whatever the rules, no link community of 15-120
regions at any height 0.30-0.99 of any link-community setting reaches a region Jaccard above 0.50 /
0.44 / 0.58 (NET-31 / 46 / 49), and the authors' 720-link NET-46 is not a community of any of these
hierarchies (best link-set Jaccard 0.09): the paper's clustering settings are unpublished.

Other rankings: ``"persistence"`` (the same link set found at more of the scanned heights first, i.e.
robust to the choice of cut; then more input + motor regions, then links), ``"connectedness"``
(most self-contained first, Eq. 4 lowest), ``"io"`` (most input + motor regions), or any function
``candidate -> sort key`` (largest first).
"""

from __future__ import annotations

from dataclasses import dataclass, field, fields, replace
from functools import partial
from numbers import Integral, Real
from pathlib import Path

import numpy as np

from topokit.errors import ConstraintError, UnknownNameError
from topokit.files import write_atomic
from topokit.graph import Graph
from topokit.layered import LayeredGraph
from topokit.netrand import SIGN_PARAMETERS
from topokit.validation import Boolean, GraphLike, Interval, Options, Seed, check_choice, validate_params

DEFAULT_HEIGHTS = (0.6, 0.65, 0.7, 0.75, 0.8, 0.85, 0.9, 0.95)
RANKINGS = ("links", "persistence", "connectedness", "io")
EDGE_MODES = ("induced", "cluster")
RANGE_RULES = ("n_nodes", "connectedness", "density", "ei_ratio")


def _inside(value: float, bounds) -> bool:
    return bounds is None or bounds[0] <= value <= bounds[1]


@dataclass(frozen=True)
class Rules:
    """Selection rules (see the module docstring); a range is ``(low, high)`` inclusive or None.

    The defaults are the paper's (Wang et al. 2024 [1]_, Sections 3.3 and 3.5): 30-60 regions, at
    least one sensory, memory and motor region, community connectedness (Eq. 4) 10-40.

    Parameters
    ----------
    n_nodes : tuple of float or None, default (30, 60)
        The regions a cluster's links touch.
    min_sensory : int, default 1
        The fewest sensory regions (they become the input layer), >= 0.
    min_memory : int, default 1
        The fewest memory regions (hippocampus / basal ganglia), >= 0.
    min_motor : int, default 1
        The fewest motor regions (the output layer), >= 0.
    connectedness : tuple of float or None, default (10, 40)
        Community connectedness, Eq. 4.
    density : tuple of float or None, default None
        ``edges / n(n-1)`` of the candidate's LayeredGraph.
    ei_ratio : tuple of float or None, default None
        Excitatory / inhibitory edges of the candidate's LayeredGraph.

    Raises
    ------
    ConstraintError
        If a range is not ``(low, high)`` with ``low <= high``, or a minimum is negative.

    References
    ----------
    .. [1] Wang, Y. et al. (2024). Brain topology improved spiking neural network for efficient
       reinforcement learning of continuous control. Front. Neurosci. 18:1325062.

    Examples
    --------
    >>> from topokit import Rules
    >>> rules = Rules.of({"n_nodes": (10, 80), "connectedness": None})
    >>> rules.n_nodes, rules.describe("n_nodes"), rules.describe("connectedness")
    ((10.0, 80.0), '10 .. 80', 'any')
    """

    n_nodes: tuple[float, float] | None = (30, 60)
    min_sensory: int = 1
    min_memory: int = 1
    min_motor: int = 1
    connectedness: tuple[float, float] | None = (10, 40)
    density: tuple[float, float] | None = None
    ei_ratio: tuple[float, float] | None = None

    def __post_init__(self):
        for name in RANGE_RULES:
            bounds = getattr(self, name)
            if bounds is None:
                continue
            if isinstance(bounds, (str, bytes)) or not hasattr(bounds, "__len__") or len(bounds) != 2 \
                    or not all(isinstance(b, Real) and not isinstance(b, bool) for b in bounds) or not bounds[0] <= bounds[1]:
                raise ConstraintError(f"rule {name} must be a (low, high) range with low <= high, got {bounds!r}")
            object.__setattr__(self, name, (float(bounds[0]), float(bounds[1])))
        for name in ("min_sensory", "min_memory", "min_motor"):
            if getattr(self, name) < 0:
                raise ConstraintError(f"rule {name} must be >= 0, got {getattr(self, name)}")

    @classmethod
    def of(cls, rules) -> Rules:
        """``None`` (paper defaults), a Rules, or a dict overriding some of them.

        Parameters
        ----------
        rules : Rules, dict or None
            A Rules (returned as it is), ``{rule name: value}`` overriding some defaults, or None.

        Returns
        -------
        Rules
            The rules.

        Raises
        ------
        UnknownNameError
            If a dict key is not a rule (the closest names are suggested).
        ConstraintError
            If a value is out of range.
        """
        if rules is None or isinstance(rules, Rules):
            return rules or cls()
        known = [f.name for f in fields(cls)]
        for key in rules:
            check_choice("selection rule", key, known)
        return cls(**rules)

    def describe(self, name: str) -> str:
        """One rule's condition in words, as the selection report writes it.

        Parameters
        ----------
        name : str
            A rule name (a field of Rules).

        Returns
        -------
        str
            ``">= 1 sensory region(s)"``, ``"30 .. 60"`` or ``"any"``.
        """
        value = getattr(self, name)
        if name.startswith("min_"):
            return f">= {value} {name[4:]} region(s)"
        return "any" if value is None else f"{value[0]:g} .. {value[1]:g}"


RULE_ORDER = tuple(f.name for f in fields(Rules))


@dataclass(frozen=True, eq=False)
class Candidate:
    """One link community that passed the rules: where it was found, its figures, its LayeredGraph."""

    cluster: int  # cluster index in the cut at ``height``
    height: float  # the first scanned height it appears at
    heights: tuple[float, ...]  # every scanned height with this exact link set
    nodes: tuple[str, ...]
    n_links: int
    n_sensory: int
    n_memory: int
    n_motor: int
    connectedness: float
    density: float
    ei_ratio: float
    graph: Graph  # the cluster's own links (self-loops as clustered)
    layered: LayeredGraph  # the candidate network (``edges="induced"``: all edges among its regions)
    rank: int = 0

    @property
    def n_nodes(self) -> int:
        return len(self.nodes)

    @property
    def n_io(self) -> int:
        return self.layered.layer_indices("input").size + self.layered.layer_indices("motor").size

    def figures(self) -> dict:
        s = self.layered.summary()
        return {"rank": self.rank, "name": self.layered.name, "height": self.height, "cluster": self.cluster,
                "n_heights": len(self.heights), "n_nodes": self.n_nodes, "n_links": self.n_links,
                "n_sensory": self.n_sensory, "n_memory": self.n_memory, "n_motor": self.n_motor,
                "n_input": s["n_input"], "n_hidden": s["n_hidden"], "n_motor_layer": s["n_motor"],
                "n_edges": s["n_edges"], "n_excitatory": s["n_excitatory"], "n_inhibitory": s["n_inhibitory"],
                "connectedness": self.connectedness, "density": self.density, "ei_ratio": self.ei_ratio}


@dataclass(frozen=True, eq=False)
class Selection:
    """Ranked candidates, the rules used and what each rule removed (:meth:`report_frame`).

    Made by :func:`select`. ``selection[k]`` is the candidate of rank ``k + 1``; ``len(selection)``
    the number of candidates.

    Parameters
    ----------
    candidates : tuple of Candidate
        The candidates, best first; each has its nodes, figures, cluster graph and LayeredGraph.
    rules : Rules
        The rules applied.
    heights : tuple of float
        The cut heights scanned.
    ranking : str
        The ranking's name.
    report : tuple of tuple, default ()
        ``(rule, condition, removed, remaining)`` per rule, in the order applied.

    Examples
    --------
    >>> import topokit
    >>> from topokit.examples import two_triangles
    >>> g = two_triangles()
    >>> selection = topokit.select(g, heights=[0.5, 0.8], rules={"n_nodes": (3, 3), "connectedness": None})
    >>> selection
    Selection(2 candidates over heights [0.5, 0.8], ranked by links)
    >>> selection.best.nodes, selection.best.heights
    (('a', 'b', 'c'), (0.5, 0.8))
    """

    candidates: tuple[Candidate, ...]
    rules: Rules
    heights: tuple[float, ...]
    ranking: str
    report: tuple[tuple[str, str, int, int], ...] = field(default=())  # (rule, condition, removed, remaining)

    def __len__(self) -> int:
        return len(self.candidates)

    def __getitem__(self, i) -> Candidate:
        return self.candidates[i]

    @property
    def best(self) -> Candidate:
        """The candidate of rank 1."""
        return self.candidates[0]

    def to_frame(self):
        """One row per candidate, in rank order (what ``summary.csv`` holds).

        Returns
        -------
        pandas.DataFrame
            Columns ``rank``, ``name``, ``height``, ``cluster``, ``n_heights``, ``n_nodes``,
            ``n_links``, ``n_sensory``, ``n_memory``, ``n_motor``, the layer sizes, ``n_edges``,
            ``n_excitatory``, ``n_inhibitory``, ``connectedness``, ``density`` and ``ei_ratio``.
        """
        import pandas as pd

        return pd.DataFrame([c.figures() for c in self.candidates])

    def report_frame(self):
        """What each rule removed, in the order the rules are applied (what ``rules.csv`` holds).

        Returns
        -------
        pandas.DataFrame
            Columns ``rule``, ``condition``, ``removed`` and ``remaining`` (of the (height, cluster)
            pairs); the last row counts the link sets merged across heights.

        Examples
        --------
        >>> import topokit
        >>> from topokit.examples import two_triangles
        >>> g = two_triangles()
        >>> selection = topokit.select(g, heights=[0.5, 0.8], rules={"n_nodes": (3, 3), "connectedness": None})
        >>> selection.report_frame().iloc[[0, 7]]
                                      rule condition  removed  remaining
        0                          n_nodes    3 .. 3        0          4
        7  same link set at another height    merged        2          2
        """
        import pandas as pd

        return pd.DataFrame(list(self.report), columns=["rule", "condition", "removed", "remaining"])

    def overlap(self, references: dict, top: int | None = None):
        """Jaccard overlap of region sets and of edge sets between the top candidates and each reference LayeredGraph.

        The references are e.g. the NET-31/46/49 presets; one row per (reference, candidate).
        Self-loops are left out of both edge sets (candidates' LayeredGraphs have none by default).
        Jaccard = ``|A & B| / |A | B|``.

        Parameters
        ----------
        references : dict
            ``{name: LayeredGraph}``.
        top : int, optional
            Compare only the first ``top`` candidates; default all.

        Returns
        -------
        pandas.DataFrame
            Columns ``reference``, ``rank``, ``candidate``, ``region_jaccard``, ``edge_jaccard``,
            ``shared_regions`` and ``shared_edges``.

        Examples
        --------
        >>> import topokit
        >>> from topokit.examples import two_triangles
        >>> g = two_triangles()
        >>> selection = topokit.select(g, heights=[0.5, 0.8], rules={"n_nodes": (3, 3), "connectedness": None})
        >>> selection.overlap({"first": selection[0].layered})[["rank", "region_jaccard", "edge_jaccard"]]
           rank  region_jaccard  edge_jaccard
        0     1             1.0           1.0
        1     2             0.2           0.0
        """
        import pandas as pd

        rows = []
        for ref_name, ref in references.items():
            ref_nodes, ref_edges = set(ref.nodes), _loopless(ref.edge_set())
            for c in self.candidates[:top]:
                nodes, edges = set(c.nodes), _loopless(c.layered.edge_set())
                rows.append({"reference": ref_name, "rank": c.rank, "candidate": c.layered.name,
                             "region_jaccard": jaccard(nodes, ref_nodes), "edge_jaccard": jaccard(edges, ref_edges),
                             "shared_regions": len(nodes & ref_nodes), "shared_edges": len(edges & ref_edges)})
        return pd.DataFrame(rows)

    def save(self, folder, *, drawings: bool = True, formats=(".json", ".graphml")) -> Path:
        """Write a candidates folder: ``summary.csv``, ``rules.csv`` and every candidate's LayeredGraph and drawing.

        ``summary.csv`` has one row per candidate (:meth:`to_frame`), ``rules.csv`` what each rule
        removed (:meth:`report_frame`); per candidate its LayeredGraph (JSON, GraphML) and a
        Figure 3 style drawing (PNG). Every file is written atomically.

        Parameters
        ----------
        folder : str or os.PathLike
            The folder, made if missing; existing files of the same names are replaced.
        drawings : bool, default True
            Write the PNG drawings (the slow part).
        formats : iterable of str, default (".json", ".graphml")
            The LayeredGraph file suffixes to write (:meth:`LayeredGraph.save`).

        Returns
        -------
        pathlib.Path
            ``folder``.

        Examples
        --------
        >>> import topokit
        >>> from topokit.examples import two_triangles
        >>> g = two_triangles()
        >>> selection = topokit.select(g, heights=[0.5, 0.8], rules={"n_nodes": (3, 3), "connectedness": None})
        >>> sorted(p.name for p in selection.save("candidates", drawings=False, formats=[".json"]).iterdir())
        ['cand01-h0.5-c0.json', 'cand02-h0.5-c1.json', 'rules.csv', 'summary.csv']
        """
        folder = Path(folder)
        folder.mkdir(parents=True, exist_ok=True)
        write_atomic(folder / "summary.csv", partial(self.to_frame().to_csv, index=False))
        write_atomic(folder / "rules.csv", partial(self.report_frame().to_csv, index=False))
        for c in self.candidates:
            for suffix in formats:
                c.layered.save(folder / f"{c.layered.name}{suffix}")
            if drawings:
                save_drawing(c.layered, folder / f"{c.layered.name}.png")
        return folder

    def __repr__(self) -> str:
        return f"Selection({len(self.candidates)} candidates over heights {list(self.heights)}, ranked by {self.ranking})"


def save_drawing(layered: LayeredGraph, path, title: str | None = None) -> Path:
    """Draw ``layered`` (Figure 3 style) to a PNG, atomically (a bare Figure: no pyplot, no backend)."""
    from matplotlib.figure import Figure

    path = Path(path)
    fig = Figure(figsize=(10, 5.5))
    layered.plot(ax=fig.subplots(), title=title)
    return write_atomic(path, partial(fig.savefig, dpi=110, bbox_inches="tight"))


def _loopless(edges: set) -> set:
    return {e for e in edges if e[0] != e[1]}


def jaccard(a: set, b: set) -> float:
    """|a & b| / |a | b| (1 for two empty sets)."""
    union = len(a | b)
    return len(a & b) / union if union else 1.0


def _check_roles(graph: Graph, rules: Rules) -> None:
    if graph.roles is None:
        raise ConstraintError("select needs node roles (sensory / memory / motor / other); pass a graph with "
                              "roles, e.g. graph.with_roles({node: role}), or read a GraphML file whose nodes have "
                              "a 'role' attribute")
    present = set(graph.roles)
    for role in ("sensory", "memory", "motor"):
        if getattr(rules, f"min_{role}") > 0 and role not in present:
            raise ConstraintError(f"the graph has no {role} region, so rule min_{role} = "
                                  f"{getattr(rules, f'min_{role}')} cannot pass; give some nodes the role "
                                  f"{role!r} or set rules={{'min_{role}': 0}}")


def _oriented(cluster: Graph, graph: Graph) -> Graph:
    """An undirected cluster (``mode="undirected"``) as the source graph's directed edges on its
    node pairs: each pair {i, j} gives i -> j and/or j -> i as the source has them, with their weights."""
    if cluster.directed:
        return cluster
    idx = graph.indices(cluster.nodes)
    mask = (cluster.adjacency > 0).astype(np.float64)
    adj = graph.adjacency[idx][:, idx].multiply(mask)
    return Graph(adj, nodes=cluster.nodes, roles=cluster.roles, directed=True, name=cluster.name)


def _rank_key(ranking):
    if callable(ranking):
        return ranking
    keys = {
        "persistence": lambda c: (len(c.heights), c.n_io, c.n_links),
        "connectedness": lambda c: (-c.connectedness, c.n_links),
        "io": lambda c: (c.n_io, c.n_links),
        "links": lambda c: (c.n_links, c.n_nodes),
    }
    if ranking not in keys:
        raise UnknownNameError("ranking", ranking, RANKINGS)
    return keys[ranking]


@validate_params(graph=GraphLike(), top=Interval(Integral, 1, none_ok=True),
                 edges=Options(EDGE_MODES, "candidate edge mode"), seed=Seed(), progress=Boolean(), **SIGN_PARAMETERS)
def select(graph, *, heights=DEFAULT_HEIGHTS, rules=None, rank="links", top: int | None = None,
           link_communities=None, settings: str | None = "wang2024", linkage: str | None = None,
           similarity: str | None = None, diagonal: str | None = None, mode: str | None = None,
           self_loops: bool | None = None, edges: str = "induced", role_to_layer: dict | None = None,
           sign_rule: str = "edge", excitatory_fraction: float = 0.7, seed=0, progress: bool = False) -> Selection:
    """Candidate topologies of ``graph`` (anything :func:`~topokit.as_graph` reads, with node roles).

    Where Wang et al. 2024 [1]_ (Sections 3.3, 3.5) had experts pick link communities [2]_ of the
    connectome, this cuts the link dendrogram at several heights, takes every community of every
    cut as a candidate, keeps those that pass the :class:`Rules` and ranks them (module docstring).
    ``link_communities``: a precomputed :func:`topokit.link_communities` result to cut; else one is
    computed with the link-community ``settings`` (default ``"wang2024"``, the setting closest to the
    paper's 71 clusters at height 0.8) and any of ``linkage``, ``similarity``, ``diagonal``, ``mode``,
    ``self_loops`` given (they override ``settings``).
    ``edges``: what wires a candidate's :class:`LayeredGraph`: ``"induced"`` (default; every edge of
    ``graph`` among the cluster's regions, as the presets are made) or ``"cluster"`` (only the
    cluster's own links, as the authors' 720-edge NET-46 is). ``role_to_layer``, ``sign_rule``,
    ``excitatory_fraction`` and ``seed`` make its layers and signs (default: sensory -> input,
    motor -> motor, the rest hidden; 70% excitatory per edge).

    Parameters
    ----------
    graph : Graph or graph-like
        The graph, with roles (``sensory``, ``memory``, ``motor``, ``other``).
    heights : float or sequence of float, default (0.6, 0.65, ..., 0.95)
        The cut heights (1 - similarity) in [0, 1]; 0.8 is the paper's.
    rules : Rules, dict or None, default None
        The rules, or ``{rule: value}`` overriding the paper's defaults (:meth:`Rules.of`).
    rank : {"links", "persistence", "connectedness", "io"} or callable, default "links"
        The ranking (module docstring), or a function ``candidate -> sort key`` (largest first).
    top : int, optional
        Keep only the best ``top`` candidates, >= 1; default all.
    link_communities : LinkCommunities, optional
        A precomputed :func:`topokit.link_communities` result of ``graph`` to cut.
    settings : str or None, default "wang2024"
        The link-community settings when computing them (:data:`topokit.linkcomm.SETTINGS`).
    linkage, similarity, diagonal, mode : str, optional
        Link-community options overriding ``settings`` (:func:`topokit.link_communities`).
    self_loops : bool, optional
        Cluster self-loops as links (overrides ``settings``).
    edges : {"induced", "cluster"}, default "induced"
        What wires a candidate's LayeredGraph (see above).
    role_to_layer : dict, optional
        ``{role: layer}`` entries replacing the default role map.
    sign_rule : {"edge", "dale"}, default "edge"
        How the candidates' signs are drawn.
    excitatory_fraction : float, default 0.7
        The share of excitatory edges or neurons.
    seed : int or numpy.random.Generator, default 0
        The sign draw's randomness.
    progress : bool, default False
        Show a progress bar over the heights.

    Returns
    -------
    Selection
        The ranked candidates (``selection[0]`` is the best), the rules and the report.

    Raises
    ------
    ConstraintError
        If no cluster passes (the message names the rule that removed the last ones and how to
        relax it), the graph has no roles or lacks a role a rule needs, a height is outside
        [0, 1], or ``top`` < 1.
    UnknownNameError
        If ``rank``, ``edges`` or a rule name is unknown.

    References
    ----------
    .. [1] Wang, Y. et al. (2024). Brain topology improved spiking neural network for efficient
       reinforcement learning of continuous control. Front. Neurosci. 18:1325062.
    .. [2] Ahn, Y.-Y., Bagrow, J. P. & Lehmann, S. (2010). Link communities reveal multiscale
       complexity in networks. Nature 466, 761-764.

    Examples
    --------
    Two directed triangles sharing region c; rules relaxed to 3-region candidates:

    >>> import topokit
    >>> from topokit.examples import two_triangles
    >>> g = two_triangles()
    >>> selection = topokit.select(g, heights=[0.5, 0.8], rules={"n_nodes": (3, 3), "connectedness": None})
    >>> selection.to_frame()[["rank", "name", "n_nodes", "n_sensory", "n_memory", "n_motor"]]
       rank            name  n_nodes  n_sensory  n_memory  n_motor
    0     1  cand01-h0.5-c0        3          1         1        1
    1     2  cand02-h0.5-c1        3          1         1        1
    >>> selection.best.layered
    LayeredGraph('cand01-h0.5-c0', 1 input / 1 hidden / 1 motor, 3 edges, 2 exc / 1 inh)
    >>> topokit.select(g, rules={"n_nodes": (3, 3)})
    Traceback (most recent call last):
    ...
    topokit.errors.ConstraintError: no cluster passes the rules: ... rule 'connectedness' removed the last ones. ...
    """
    rules = Rules.of(rules)
    rank_key = _rank_key(rank)
    heights = tuple(sorted({float(h) for h in np.atleast_1d(heights)}))
    if not heights or not all(0 <= h <= 1 for h in heights):
        raise ConstraintError(f"cut heights must be in [0, 1] (height = 1 - similarity), got {heights}")
    _check_roles(graph, rules)
    if link_communities is None:
        from topokit.linkcomm import link_communities as compute

        link_communities = compute(graph, settings, linkage=linkage, similarity=similarity, diagonal=diagonal,
                                   mode=mode, self_loops=self_loops)
    role_index = {r: np.array([x == r for x in graph.roles]) for r in ("sensory", "memory", "motor")}
    removed = dict.fromkeys(RULE_ORDER, 0)
    total = 0
    found: dict[frozenset, dict] = {}
    iterator = heights
    if progress:
        from tqdm.auto import tqdm

        iterator = tqdm(heights, desc="select: cut heights", unit="cut")
    for height in iterator:
        part = link_communities.cut(height)
        total += part.n_clusters
        conn = np.asarray(part.connectedness(), dtype=np.float64)
        for k, node_set in enumerate(part.node_sets):
            if not _inside(len(node_set), rules.n_nodes):
                removed["n_nodes"] += 1
                continue
            counts = {r: int(role_index[r][node_set].sum()) for r in role_index}
            checks = (("min_sensory", counts["sensory"] >= rules.min_sensory),
                      ("min_memory", counts["memory"] >= rules.min_memory),
                      ("min_motor", counts["motor"] >= rules.min_motor),
                      ("connectedness", _inside(conn[k], rules.connectedness)))
            failed = next((name for name, ok in checks if not ok), None)
            if failed:
                removed[failed] += 1
                continue
            cluster = _oriented(part.cluster_graph(k), graph)
            c_src, c_dst, _ = cluster.edges()
            key = frozenset(zip(np.asarray(cluster.nodes)[c_src].tolist(), np.asarray(cluster.nodes)[c_dst].tolist()))
            if key in found:  # the same community at another height
                found[key]["heights"].append(height)
                continue
            wiring = cluster if edges == "cluster" else graph.subgraph(cluster.nodes)
            layered = LayeredGraph.from_graph(wiring, role_to_layer=role_to_layer, sign_rule=sign_rule,
                                              excitatory_fraction=excitatory_fraction, seed=seed,
                                              name=f"h{height:g}-c{k}")
            n = layered.n_nodes
            density = layered.n_edges / (n * (n - 1)) if n > 1 else 0.0
            if not _inside(density, rules.density):
                removed["density"] += 1
                continue
            ratio = layered.n_excitatory / layered.n_inhibitory if layered.n_inhibitory else float("inf")
            if not _inside(ratio, rules.ei_ratio):
                removed["ei_ratio"] += 1
                continue
            found[key] = {"cluster": k, "height": height, "heights": [height], "nodes": cluster.nodes,
                          "n_links": int(np.count_nonzero(c_src != c_dst)), "n_sensory": counts["sensory"],
                          "n_memory": counts["memory"], "n_motor": counts["motor"], "connectedness": float(conn[k]),
                          "density": density, "ei_ratio": ratio, "graph": cluster, "layered": layered}
    report, remaining = [], total
    for name in RULE_ORDER:
        remaining -= removed[name]
        report.append((name, rules.describe(name), removed[name], remaining))
    report.append(("same link set at another height", "merged", remaining - len(found), len(found)))
    if not found:
        last = next((name for name, _, r, left in report if left == 0 and r > 0), RULE_ORDER[0])
        table = "; ".join(f"{name} ({cond}) removed {r}" for name, cond, r, _ in report[:-1] if r)
        raise ConstraintError(f"no cluster passes the rules: of {total} clusters over heights {list(heights)}, "
                              f"{table}; rule {last!r} removed the last ones. Relax it, e.g. "
                              f"rules={{{last!r}: ...}}, or scan other heights")
    candidates = [Candidate(**{**c, "heights": tuple(c["heights"])}) for c in found.values()]
    candidates.sort(key=rank_key, reverse=True)
    ranked = tuple(_with_rank(c, i + 1) for i, c in enumerate(candidates[:top]))
    return Selection(ranked, rules, heights, rank if isinstance(rank, str) else getattr(rank, "__name__", "custom"),
                     tuple(report))


def _with_rank(c: Candidate, rank: int) -> Candidate:
    name = f"cand{rank:02d}-h{c.height:g}-c{c.cluster}"
    return replace(c, rank=rank, layered=replace(c.layered, name=name))
