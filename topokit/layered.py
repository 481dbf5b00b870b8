"""LayeredGraph: a topology split into input, hidden and motor layers, with signed edges.

This is what ``topokit`` hands to ``snn`` (Wang et al. 2024, Sections 3.3-3.5): one neuron per node,
a synapse per edge. Edge weights are taken from the source graph (never invented); each edge is
excitatory (+1) or inhibitory (-1). Signs are drawn either per edge (the paper: 70% excitatory) or
per source neuron (Dale's law: all out-edges of a neuron share its sign).

Serialisation: :meth:`LayeredGraph.save` / :meth:`LayeredGraph.load` write and read JSON or GraphML
(node attribute ``layer``, edge attributes ``weight``, ``sign`` and ``order``) and round-trip
exactly, edge order included. :meth:`LayeredGraph.plot` draws the paper's Figure 3A-C layout.
"""

from __future__ import annotations

import json
from collections import Counter
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from topokit.errors import (
    ConstraintError,
    GraphFormatError,
    InvalidGraphError,
    LabelMismatchError,
    TopokitError,
    UnknownNameError,
)
from topokit.files import atomic_path
from topokit.graph import Graph
from topokit.validation import Constraint, as_rng, check_choice, check_number, validate_params

LAYERS = ("input", "hidden", "motor")
ROLE_TO_LAYER = {"sensory": "input", "motor": "motor", "memory": "hidden", "other": "hidden"}
SIGN_RULES = ("edge", "dale")


@dataclass(frozen=True, eq=False)
class LayeredGraph:
    """Nodes with a layer each, and edges ``sources[k] -> targets[k]`` of ``weights[k] > 0`` and sign ``signs[k]``.

    The sign is +1 (excitatory) or -1 (inhibitory). This is the network ``snn`` builds: one neuron
    per node (input layer: sensory LIF neurons; hidden: conductance-based integrators; motor: LIF
    read-outs), one synapse per edge (Wang et al. 2024 [1]_, Sections 3.3-3.5). The arrays are
    read-only; every method that changes the graph returns a new one. Make one from a
    :class:`~topokit.Graph` with :meth:`from_graph`, or read one with :meth:`load`.

    Parameters
    ----------
    nodes : sequence of str
        The ``n`` node names.
    layers : sequence of str
        One layer per node, each one of :data:`LAYERS` (``"input"``, ``"hidden"``, ``"motor"``).
    sources, targets : array_like of int, shape (m,)
        Node indices in ``[0, n)`` of each edge's ends; at most one edge per (source, target).
    weights : array_like of float, shape (m,)
        Edge strengths, finite and > 0 (taken from the source graph, never invented).
    signs : array_like of int, shape (m,)
        +1 (excitatory) or -1 (inhibitory) per edge.
    name : str, default ""
        The network's label (e.g. ``"NET-46"``).

    Raises
    ------
    LabelMismatchError
        If ``layers`` does not have one entry per node.
    UnknownNameError
        If a layer is not one of :data:`LAYERS`.
    InvalidGraphError
        If the edge arrays differ in length, an endpoint is out of range, a weight is not > 0, a
        sign is not +-1, or an edge appears twice.

    See Also
    --------
    topokit.net_rand : A random control wiring of the same layers and edge count (NET-Rand).
    topokit.select : Candidate LayeredGraphs cut from a link-community hierarchy.

    References
    ----------
    .. [1] Wang, Y. et al. (2024). Brain topology improved spiking neural network for efficient
       reinforcement learning of continuous control. Front. Neurosci. 18:1325062.

    Examples
    --------
    >>> from topokit import LayeredGraph
    >>> tiny = LayeredGraph(("a", "b", "c"), ("input", "hidden", "motor"), [0, 1], [1, 2], [0.5, 1.0], [1, -1],
    ...                     name="tiny")
    >>> tiny
    LayeredGraph('tiny', 1 input / 1 hidden / 1 motor, 2 edges, 1 exc / 1 inh)
    >>> tiny.to_frame()
      source target source_layer target_layer  weight  sign
    0      a      b        input       hidden     0.5     1
    1      b      c       hidden        motor     1.0    -1
    """

    nodes: tuple[str, ...]
    layers: tuple[str, ...]
    sources: np.ndarray
    targets: np.ndarray
    weights: np.ndarray
    signs: np.ndarray
    name: str = ""

    def __post_init__(self):
        n = len(self.nodes)
        if len(self.layers) != n:
            raise LabelMismatchError(f"{len(self.layers)} layers given for {n} nodes")
        unknown = sorted(set(self.layers) - set(LAYERS))
        if unknown:
            raise UnknownNameError("layer", unknown[0], LAYERS)
        names = [str(x) for x in self.nodes]
        if len(set(names)) != n:
            repeated = sorted({x for x in names if names.count(x) > 1})
            raise LabelMismatchError(f"node names must be distinct; repeated: {repeated[:5]}")
        arrays = {
            "sources": _whole_numbers(self.sources, "sources (node indices)"),
            "targets": _whole_numbers(self.targets, "targets (node indices)"),
            "weights": _numbers(self.weights, "weights"),
            "signs": _whole_numbers(self.signs, "signs"),
        }
        m = len(arrays["sources"])
        if any(a.shape != (m,) for a in arrays.values()):
            raise InvalidGraphError("sources, targets, weights and signs must be 1-D arrays of one length")
        if m and (min(arrays["sources"].min(), arrays["targets"].min()) < 0
                  or max(arrays["sources"].max(), arrays["targets"].max()) >= n):
            raise InvalidGraphError(f"edge endpoints must be node indices in [0, {n})")
        if not np.all(np.isfinite(arrays["weights"])) or (arrays["weights"] <= 0).any():
            raise InvalidGraphError("edge weights must be finite and > 0 (the sign is a separate array)")
        if not np.isin(arrays["signs"], (-1, 1)).all():
            raise InvalidGraphError("signs must be +1 (excitatory) or -1 (inhibitory)")
        pairs = arrays["sources"] * max(n, 1) + arrays["targets"]
        if len(np.unique(pairs)) != m:
            raise InvalidGraphError("an edge appears twice; a LayeredGraph has at most one edge per (source, target)")
        arrays["signs"] = arrays["signs"].astype(np.int8)
        for key, value in arrays.items():
            value.setflags(write=False)
            object.__setattr__(self, key, value)
        object.__setattr__(self, "nodes", tuple(map(str, self.nodes)))
        object.__setattr__(self, "layers", tuple(self.layers))

    # -- construction ---------------------------------------------------------------------------
    @classmethod
    def from_graph(
        cls,
        graph: Graph,
        layers: dict[str, str] | None = None,
        *,
        role_to_layer: dict[str, str] | None = None,
        sign_rule: str = "edge",
        excitatory_fraction: float = 0.7,
        seed=0,
        name: str | None = None,
        self_loops: bool = False,
    ) -> LayeredGraph:
        """Layer a graph: by an explicit ``{node: layer}`` map, or by node role through ``role_to_layer``.

        The default role map is sensory -> input, motor -> motor, the rest (memory, other) hidden,
        as in Wang et al. 2024, Section 3.5. Every edge of ``graph`` becomes an edge with its
        weight; self-loops are dropped unless ``self_loops=True`` (a neuron's own leak is its
        self-term). Signs are drawn by ``sign_rule``: ``"edge"`` makes exactly
        ``round(excitatory_fraction * m)`` of the ``m`` edges excitatory, at random (the paper:
        70%); ``"dale"`` makes ``round(excitatory_fraction * n)`` neurons excitatory and gives every
        out-edge its source's sign (Dale's law).

        Parameters
        ----------
        graph : Graph
            A directed graph; with roles unless ``layers`` is given.
        layers : dict, optional
            ``{node name: layer}`` for every node; overrides the roles.
        role_to_layer : dict, optional
            ``{role: layer}`` entries that replace the default role map's.
        sign_rule : {"edge", "dale"}, default "edge"
            How signs are drawn (see above).
        excitatory_fraction : float, default 0.7
            The share of excitatory edges (``"edge"``) or neurons (``"dale"``), in [0, 1].
        seed : int or numpy.random.Generator, default 0
            The sign draw's randomness: a whole number >= 0 (same number, same signs) or a
            :class:`numpy.random.Generator`, used as it is.
        name : str, optional
            The network's label; default the graph's name.
        self_loops : bool, default False
            Keep the graph's self-loops as edges.

        Returns
        -------
        LayeredGraph
            The graph's nodes in their order, with their layers; its edges in row-major order.

        Raises
        ------
        InvalidGraphError
            If ``graph`` is undirected.
        ConstraintError
            If ``graph`` has no roles and no ``layers`` are given, or ``excitatory_fraction`` is
            outside [0, 1].
        LabelMismatchError
            If ``layers`` misses a node.
        UnknownNameError
            If a layer or the sign rule is unknown.

        Examples
        --------
        A 4-node graph whose sensory region feeds a memory-other loop that drives a motor region:

        >>> import topokit
        >>> from topokit import LayeredGraph
        >>> g = topokit.from_numpy([[0, 1, 0, 0], [0, 0, 2, 0], [0, 0, 0, 3], [0, 4, 0, 0]],
        ...                        nodes=("eye", "hip", "str", "mop"), roles=("sensory", "memory", "other", "motor"))
        >>> net = LayeredGraph.from_graph(g)
        >>> net.layers
        ('input', 'hidden', 'hidden', 'motor')
        >>> net  # round(0.7 * 4) = 3 of the 4 edges are excitatory
        LayeredGraph('', 1 input / 2 hidden / 1 motor, 4 edges, 3 exc / 1 inh)
        >>> dale = LayeredGraph.from_graph(g, sign_rule="dale", excitatory_fraction=0.5, seed=1)
        >>> dale.sources, dale.signs  # round(0.5 * 4) = 2 excitatory neurons; an edge has its source's sign
        (array([0, 1, 2, 3]), array([ 1,  1, -1, -1], dtype=int8))
        """
        if graph.directed is False:
            raise InvalidGraphError("a LayeredGraph is directed; layer the directed graph, not its undirected view")
        if layers is None:
            if graph.roles is None:
                raise ConstraintError("the graph has no roles; pass layers={node: layer} or give it roles")
            rule = {**ROLE_TO_LAYER, **(role_to_layer or {})}
            for layer in rule.values():
                check_choice("layer", layer, LAYERS)
            layers = {n: rule[r] for n, r in zip(graph.nodes, graph.roles)}
        missing = [n for n in graph.nodes if n not in layers]
        if missing:
            raise LabelMismatchError(f"no layer given for {len(missing)} node(s), e.g. {missing[:5]}")
        src, dst, w = graph.edges()
        if not self_loops:
            keep = src != dst
            src, dst, w = src[keep], dst[keep], w[keep]
        signs = draw_signs(src, graph.n_nodes, sign_rule, excitatory_fraction, seed)
        return cls(graph.nodes, tuple(layers[n] for n in graph.nodes), src, dst, w, signs,
                   name=graph.name if name is None else name)

    # -- figures --------------------------------------------------------------------------------
    @property
    def n_nodes(self) -> int:
        """Number of nodes (neurons)."""
        return len(self.nodes)

    @property
    def n_edges(self) -> int:
        """Number of edges (synapses)."""
        return len(self.sources)

    def layer_indices(self, layer: str) -> np.ndarray:
        """The indices of one layer's nodes, in node order.

        Parameters
        ----------
        layer : {"input", "hidden", "motor"}
            The layer.

        Returns
        -------
        numpy.ndarray of int64
            Node indices.

        Raises
        ------
        UnknownNameError
            If ``layer`` is not one of :data:`LAYERS`.

        Examples
        --------
        >>> from topokit.examples import tiny_layered
        >>> tiny = tiny_layered()
        >>> tiny.layer_indices("motor")
        array([2])
        """
        check_choice("layer", layer, LAYERS)
        return np.array([i for i, x in enumerate(self.layers) if x == layer], dtype=np.int64)

    @property
    def n_excitatory(self) -> int:
        """Number of excitatory (+1) edges."""
        return int((self.signs > 0).sum())

    @property
    def n_inhibitory(self) -> int:
        """Number of inhibitory (-1) edges."""
        return int((self.signs < 0).sum())

    @property
    def sparsity(self) -> float:
        """Share of absent connections among the n(n-1) possible ones."""
        n = self.n_nodes
        return 1.0 - self.n_edges / (n * (n - 1)) if n > 1 else 0.0

    def summary(self) -> dict:
        """The network's figures: name, nodes per layer, edges, signs and sparsity.

        Returns
        -------
        dict
            Keys ``name``, ``n_input``, ``n_hidden``, ``n_motor``, ``n_edges``, ``n_excitatory``,
            ``n_inhibitory`` and ``sparsity`` (absent connections among the ``n(n-1)`` possible).

        Examples
        --------
        >>> from topokit.examples import tiny_layered
        >>> tiny = tiny_layered()
        >>> tiny.summary()["sparsity"]  # 2 of 3 * 2 possible connections
        0.6666666666666667
        """
        counts = Counter(self.layers)
        return {
            "name": self.name,
            **{f"n_{layer}": counts.get(layer, 0) for layer in LAYERS},
            "n_edges": self.n_edges,
            "n_excitatory": self.n_excitatory,
            "n_inhibitory": self.n_inhibitory,
            "sparsity": self.sparsity,
        }

    def to_frame(self):
        """One row per edge: source, target (names), their layers, weight, sign.

        Returns
        -------
        pandas.DataFrame
            Columns ``source``, ``target``, ``source_layer``, ``target_layer``, ``weight``, ``sign``,
            rows in edge order.
        """
        import pandas as pd

        return pd.DataFrame({
            "source": [self.nodes[i] for i in self.sources], "target": [self.nodes[i] for i in self.targets],
            "source_layer": [self.layers[i] for i in self.sources],
            "target_layer": [self.layers[i] for i in self.targets],
            "weight": self.weights, "sign": self.signs.astype(int),
        })

    def to_graph(self) -> Graph:
        """The unsigned weighted graph of these edges (roles not carried: layers are not roles).

        Returns
        -------
        Graph
            A directed graph on the same nodes, ``adjacency[s, t]`` the weight of edge ``s -> t``.

        Examples
        --------
        >>> from topokit.examples import tiny_layered
        >>> tiny = tiny_layered()
        >>> tiny.to_graph()
        Graph('tiny', 3 nodes, 2 edges, directed)
        """
        import scipy.sparse as sp

        adj = sp.csr_array((self.weights, (self.sources, self.targets)), shape=(self.n_nodes, self.n_nodes))
        return Graph(adj, nodes=self.nodes, name=self.name)

    def edge_set(self) -> set[tuple[str, str]]:
        """The edges as ``(source name, target name)`` pairs, for set comparisons (e.g. Jaccard).

        Returns
        -------
        set of tuple of str
            One ``(source, target)`` pair per edge; signs and weights left out.

        Examples
        --------
        >>> from topokit.examples import tiny_layered
        >>> tiny = tiny_layered()
        >>> sorted(tiny.edge_set())
        [('a', 'b'), ('b', 'c')]
        """
        return {(self.nodes[s], self.nodes[t]) for s, t in zip(self.sources.tolist(), self.targets.tolist())}

    # -- serialisation --------------------------------------------------------------------------
    def to_dict(self) -> dict:
        """The network as plain JSON-ready data (what :meth:`to_json` writes).

        Returns
        -------
        dict
            ``format`` (``"topokit.LayeredGraph"``), ``version``, ``name``, ``nodes``, ``layers``,
            and the edge lists ``sources``, ``targets``, ``weights``, ``signs``.

        Examples
        --------
        >>> from topokit.examples import tiny_layered
        >>> tiny = tiny_layered()
        >>> tiny.to_dict()["signs"]
        [1, -1]
        """
        return {"format": "topokit.LayeredGraph", "version": 1, "name": self.name,
                "nodes": list(self.nodes), "layers": list(self.layers),
                "sources": self.sources.tolist(), "targets": self.targets.tolist(),
                "weights": self.weights.tolist(), "signs": self.signs.astype(int).tolist()}

    @classmethod
    def from_dict(cls, data: dict) -> LayeredGraph:
        """The network :meth:`to_dict` described.

        Parameters
        ----------
        data : dict
            A document with ``format`` ``"topokit.LayeredGraph"`` and the fields of :meth:`to_dict`.

        Returns
        -------
        LayeredGraph
            The network, edge order included.

        Raises
        ------
        GraphFormatError
            If ``data`` is not such a document, or a field is missing or malformed.
        """
        if not isinstance(data, dict) or data.get("format") != "topokit.LayeredGraph":
            raise GraphFormatError("not a LayeredGraph JSON document (its 'format' is not 'topokit.LayeredGraph')")
        with _as_format_error("LayeredGraph JSON document"):
            return cls(tuple(data["nodes"]), tuple(data["layers"]), data["sources"], data["targets"],
                       data["weights"], data["signs"], name=data.get("name", ""))

    def to_json(self) -> str:
        """JSON text; floats are written with repr precision, so :meth:`from_json` is exact.

        Returns
        -------
        str
            The JSON of :meth:`to_dict`.
        """
        return json.dumps(self.to_dict())

    @classmethod
    def from_json(cls, text: str) -> LayeredGraph:
        """The network :meth:`to_json` wrote.

        Parameters
        ----------
        text : str
            JSON text of a :meth:`to_dict` document.

        Returns
        -------
        LayeredGraph
            The network, exactly as it was written.

        Raises
        ------
        GraphFormatError
            If ``text`` is not valid JSON or not a LayeredGraph document.

        Examples
        --------
        >>> from topokit import LayeredGraph
        >>> from topokit.examples import tiny_layered
        >>> tiny = tiny_layered()
        >>> LayeredGraph.from_json(tiny.to_json()).edge_set() == tiny.edge_set()
        True
        """
        try:
            return cls.from_dict(json.loads(text))
        except json.JSONDecodeError as exc:
            raise GraphFormatError(f"invalid JSON: {exc}") from None

    def to_networkx(self):
        """A :class:`networkx.DiGraph` with node attribute ``layer`` and edge attributes ``weight``, ``sign``, ``order``.

        ``order`` is the edge's position here, so edge order survives a GraphML file.

        Returns
        -------
        networkx.DiGraph
            Nodes by name, graph attribute ``name``.

        Examples
        --------
        >>> from topokit.examples import tiny_layered
        >>> tiny = tiny_layered()
        >>> list(tiny.to_networkx().edges(data="sign"))
        [('a', 'b', 1), ('b', 'c', -1)]
        """
        import networkx as nx

        g = nx.DiGraph(name=self.name)
        g.add_nodes_from((node, {"layer": layer}) for node, layer in zip(self.nodes, self.layers))
        g.add_edges_from(
            (self.nodes[s], self.nodes[t], {"weight": w, "sign": int(x), "order": k})
            for k, (s, t, w, x) in enumerate(zip(self.sources.tolist(), self.targets.tolist(),
                                                 self.weights.tolist(), self.signs.tolist())))
        return g

    @classmethod
    def from_networkx(cls, g, name: str | None = None) -> LayeredGraph:
        """Inverse of :meth:`to_networkx`; needs ``layer`` on every node and ``sign`` on every edge.

        Parameters
        ----------
        g : networkx.DiGraph
            The graph; edges are taken in their ``order`` attribute's order where present, and an
            edge without ``weight`` weighs 1.
        name : str, optional
            The network's label; default the graph's ``name`` attribute.

        Returns
        -------
        LayeredGraph
            The network.

        Raises
        ------
        LabelMismatchError
            If a node has no ``layer`` or an edge no ``sign``.
        GraphFormatError
            If an attribute is malformed.
        """
        nodes = [str(n) for n in g.nodes]
        missing = [n for n, d in g.nodes(data=True) if "layer" not in d]
        if missing:
            raise LabelMismatchError(f"{len(missing)} node(s) have no 'layer' attribute, e.g. {missing[:5]}")
        index = {n: i for i, n in enumerate(g.nodes)}
        edges = list(g.edges(data=True))
        if any("sign" not in d for _, _, d in edges):
            raise LabelMismatchError("every edge needs a 'sign' attribute (+1 or -1)")
        edges.sort(key=lambda e: e[2].get("order", 0))
        with _as_format_error("LayeredGraph GraphML/networkx graph"):
            return cls(tuple(nodes), tuple(d["layer"] for _, d in g.nodes(data=True)),
                       [index[s] for s, _, _ in edges], [index[t] for _, t, _ in edges],
                       [float(d.get("weight", 1.0)) for _, _, d in edges], [int(d["sign"]) for _, _, d in edges],
                       name=str(g.graph.get("name", "")) if name is None else name)

    def to_igraph(self):
        """A directed :class:`igraph.Graph` of the network.

        Returns
        -------
        igraph.Graph
            Vertex attributes ``name``, ``layer``; edge attributes ``weight`` and ``sign``, edges in
            this graph's order; graph attribute ``name``.
        """
        import igraph as ig

        g = ig.Graph(n=self.n_nodes, edges=list(zip(self.sources.tolist(), self.targets.tolist())), directed=True)
        g.vs["name"], g.vs["layer"] = list(self.nodes), list(self.layers)
        g.es["weight"], g.es["sign"] = self.weights.tolist(), self.signs.astype(int).tolist()
        g["name"] = self.name
        return g

    def save(self, path) -> Path:
        """Write ``.json`` or ``.graphml`` (by suffix), atomically.

        Both formats round-trip exactly through :meth:`load`, edge order included.

        Parameters
        ----------
        path : str or os.PathLike
            The file, ending in ``.json`` or ``.graphml``; an existing one is replaced.

        Returns
        -------
        pathlib.Path
            ``path``.

        Raises
        ------
        GraphFormatError
            If the suffix is neither.

        Examples
        --------
        >>> from topokit import LayeredGraph
        >>> from topokit.examples import tiny_layered
        >>> tiny = tiny_layered()
        >>> LayeredGraph.load(tiny.save("tiny.graphml")).signs
        array([ 1, -1], dtype=int8)
        """
        path = Path(path)
        suffix = path.suffix.lower()
        if suffix not in (".json", ".graphml"):
            raise GraphFormatError(f"cannot tell the format of {path.name!r}; use a .json or .graphml suffix")
        with atomic_path(path) as tmp:
            if suffix == ".json":
                tmp.write_text(self.to_json())
            else:
                import networkx as nx

                nx.write_graphml(self.to_networkx(), tmp)
        return path

    @classmethod
    def load(cls, path) -> LayeredGraph:
        """Read a file written by :meth:`save`.

        Parameters
        ----------
        path : str or os.PathLike
            A ``.json`` or ``.graphml`` file.

        Returns
        -------
        LayeredGraph
            The network as it was saved.

        Raises
        ------
        GraphFormatError
            If there is no such file, the suffix is neither, or the content is not a LayeredGraph.
        """
        path = Path(path)
        if path.is_dir():
            raise GraphFormatError(f"{path} is a folder; give a LayeredGraph .json or .graphml file in it")
        if not path.is_file():
            raise GraphFormatError(f"no such file: {path}")
        if path.suffix.lower() == ".json":
            try:
                return cls.from_json(path.read_text())
            except TopokitError as exc:
                raise GraphFormatError(f"{path}: {exc}") from None
        if path.suffix.lower() == ".graphml":
            import networkx as nx

            try:
                g = nx.read_graphml(path)
            except Exception as exc:  # networkx raises several parser error types
                raise GraphFormatError(f"{path} is not valid GraphML: {exc}") from None
            return cls.from_networkx(g)
        raise GraphFormatError(f"cannot tell the format of {path.name!r}; use a .json or .graphml suffix")

    def plot(self, ax=None, **kwargs):
        """The paper's Figure 3A-C drawing; see :func:`topokit.layered_draw.draw_layered`.

        Input nodes are red inverted triangles on the top row, hidden ones blue circles in the
        middle rows, motor ones yellow triangles at the bottom; excitatory edges blue, inhibitory red.

        Parameters
        ----------
        ax : matplotlib.axes.Axes, optional
            Where to draw; default a new figure's axes (through pyplot).
        **kwargs
            ``with_labels``, ``hidden_per_row``, ``edge_alpha``, ``node_size``, ``title`` of
            :func:`~topokit.layered_draw.draw_layered`.

        Returns
        -------
        matplotlib.axes.Axes
            The axes drawn on.

        Examples
        --------
        >>> from matplotlib.figure import Figure
        >>> from topokit.examples import tiny_layered
        >>> tiny = tiny_layered()
        >>> ax = tiny.plot(ax=Figure().subplots())
        >>> [c.get_label() for c in ax.collections]
        ['excitatory (1)', 'inhibitory (1)', 'input (1)', 'hidden (1)', 'motor (1)']
        """
        from topokit.layered_draw import draw_layered

        return draw_layered(self, ax=ax, **kwargs)

    def __repr__(self) -> str:
        s = self.summary()
        return (f"LayeredGraph({self.name!r}, {s['n_input']} input / {s['n_hidden']} hidden / "
                f"{s['n_motor']} motor, {self.n_edges} edges, {self.n_excitatory} exc / {self.n_inhibitory} inh)")


@contextmanager
def _as_format_error(what: str):
    """Malformed fields of a stored graph (missing, wrong type, unparsable, refused by the constructor)
    as :class:`GraphFormatError`; our other errors pass through unchanged."""
    try:
        yield
    except (InvalidGraphError, LabelMismatchError) as exc:
        raise GraphFormatError(f"the {what} has a malformed field: {exc}") from None
    except TopokitError:
        raise
    except KeyError as exc:
        raise GraphFormatError(f"the {what} lacks the field {exc}") from None
    except (TypeError, ValueError) as exc:
        raise GraphFormatError(f"the {what} has a malformed field: {exc}") from None


def _numbers(values, field: str) -> np.ndarray:
    try:
        return np.asarray(values, dtype=np.float64)
    except (TypeError, ValueError):
        raise InvalidGraphError(f"{field} must be numbers, got {values!r:.60}") from None


def _whole_numbers(values, field: str) -> np.ndarray:
    """``values`` as int64, refusing fractions (``1.5`` would be truncated) and non-numbers."""
    arr = np.asarray(values) if not isinstance(values, np.ndarray) else values
    if arr.size and (arr.dtype.kind not in "iuf" or arr.dtype.kind == "b"):
        raise InvalidGraphError(f"{field} must be whole numbers, got {arr.dtype} values")
    if arr.dtype.kind == "f":
        whole = np.isfinite(arr) & (arr == np.round(arr))
        if not whole.all():
            raise InvalidGraphError(f"{field} must be whole numbers, got {arr[~whole][0].item()!r}")
    return arr.astype(np.int64)


def draw_signs(sources: np.ndarray, n_nodes: int, rule: str = "edge", excitatory_fraction: float = 0.7,
               seed=0) -> np.ndarray:
    """Excitatory (+1) / inhibitory (-1) signs: exactly round(f*m) excitatory edges placed at random
    (``edge``), or round(f*n) excitatory neurons whose out-edges are all excitatory (``dale``)."""
    check_number("excitatory_fraction", excitatory_fraction, low=0, high=1)
    rng = as_rng(seed)
    if rule == "edge":
        m = len(sources)
        signs = -np.ones(m, dtype=np.int8)
        signs[rng.permutation(m)[: round(excitatory_fraction * m)]] = 1
        return signs
    if rule == "dale":
        neuron = -np.ones(n_nodes, dtype=np.int8)
        neuron[rng.permutation(n_nodes)[: round(excitatory_fraction * n_nodes)]] = 1
        return neuron[np.asarray(sources, dtype=np.int64)]
    raise UnknownNameError("sign rule", rule, SIGN_RULES)


class _Layered(Constraint):
    def __init__(self, function: str, with_edges: bool):
        self.function, self.with_edges = function, with_edges

    def check(self, name, value):
        if not isinstance(value, LayeredGraph):
            raise InvalidGraphError(f"{self.function} needs a topokit.LayeredGraph (nodes with input/hidden/motor "
                                    f"layers), got {type(value).__name__}; make one with LayeredGraph.from_graph")
        if self.with_edges and value.n_edges == 0:
            raise InvalidGraphError(f"{self.function} needs a graph with edges; {value.name or 'this graph'} has none")
        return value

    def valid(self):
        return LayeredGraph(("a", "b", "c"), ("input", "hidden", "motor"), [0, 1], [1, 2], [0.5, 1.0], [1, -1])

    def invalid(self):
        return [[[0, 1], [0, 0]], "NET-46"]


def requires_layered(name: str = "layered", *, with_edges: bool = False):
    """The parameter ``name`` must be a :class:`~topokit.LayeredGraph` (with at least one edge when
    ``with_edges``), else :class:`~topokit.errors.InvalidGraphError` naming the function."""
    def decorator(func):
        return validate_params(**{name: _Layered(func.__name__, with_edges)})(func)

    return decorator
