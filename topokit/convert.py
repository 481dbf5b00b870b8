"""Adapters between :class:`topokit.Graph` and numpy, scipy.sparse, networkx and igraph.

Edge weights travel as the ``weight`` attribute, node names as the node keys (networkx) or the
``name`` vertex attribute (igraph), roles as the ``role`` attribute.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from topokit.errors import InvalidGraphError, LabelMismatchError
from topokit.graph import Graph


def from_numpy(matrix, nodes=(), roles=None, *, directed: bool = True, name: str = "") -> Graph:
    """A :class:`Graph` from a dense matrix, rows = sources (``matrix[i, j]`` is the edge i -> j).

    Parameters
    ----------
    matrix : array_like, shape (n, n)
        Connection strengths, >= 0; 0 is no edge.
    nodes : sequence of str, optional
        The node names, in row order; default ``"0"``, ``"1"``, ...
    roles : sequence of str, optional
        One role per node (see :data:`topokit.ROLES`); default None.
    directed : bool, default True
        False for a symmetric matrix whose edges are unordered pairs.
    name : str, default ""
        The graph's label.

    Returns
    -------
    Graph
        The weighted directed (or undirected) graph.

    Raises
    ------
    InvalidGraphError
        If the matrix is not square, or has NaN, infinite or negative entries.
    LabelMismatchError
        If ``nodes`` or ``roles`` do not have one entry per row.

    Examples
    --------
    >>> import topokit
    >>> g = topokit.from_numpy([[0, 2], [1, 0]], nodes=("a", "b"), name="pair")
    >>> g
    Graph('pair', 2 nodes, 2 edges, directed)
    >>> g.weight("b", "a")
    1.0
    """
    return Graph(matrix, nodes=nodes if nodes is None else tuple(nodes), roles=roles, directed=directed, name=name)


def to_numpy(graph: Graph) -> np.ndarray:
    """The dense adjacency of a graph, rows = sources.

    Parameters
    ----------
    graph : Graph
        The graph.

    Returns
    -------
    numpy.ndarray of float64, shape (n, n)
        A new array; 0 where there is no edge.

    Examples
    --------
    >>> import topokit
    >>> topokit.to_numpy(topokit.from_numpy([[0, 2], [1, 0]]))
    array([[0., 2.],
           [1., 0.]])
    """
    return graph.adjacency.toarray()


def from_scipy(matrix, nodes=(), roles=None, *, directed: bool = True, name: str = "") -> Graph:
    """A :class:`Graph` from a scipy sparse matrix or array, rows = sources (stored cells are edges).

    Parameters
    ----------
    matrix : scipy.sparse matrix or array, shape (n, n)
        Connection strengths, >= 0; explicit zeros are dropped.
    nodes : sequence of str, optional
        The node names, in row order; default ``"0"``, ``"1"``, ...
    roles : sequence of str, optional
        One role per node (see :data:`topokit.ROLES`); default None.
    directed : bool, default True
        False for a symmetric matrix whose edges are unordered pairs.
    name : str, default ""
        The graph's label.

    Returns
    -------
    Graph
        The weighted directed (or undirected) graph.

    Raises
    ------
    InvalidGraphError
        If the matrix is not square, or has NaN, infinite or negative entries.
    LabelMismatchError
        If ``nodes`` or ``roles`` do not have one entry per row.

    Examples
    --------
    >>> import scipy.sparse as sp
    >>> import topokit
    >>> chain = sp.csr_array(([1.0, 1.0], ([0, 1], [1, 2])), shape=(3, 3))
    >>> topokit.from_scipy(chain)
    Graph(3 nodes, 2 edges, directed)
    """
    if not sp.issparse(matrix):
        raise InvalidGraphError(f"from_scipy needs a scipy.sparse matrix, got {type(matrix).__name__}; "
                                "use from_numpy for a dense matrix or read_graph for a file")
    return Graph(sp.csr_array(matrix), nodes=tuple(nodes), roles=roles, directed=directed, name=name)


def to_scipy(graph: Graph) -> sp.csr_array:
    """A copy of a graph's sparse adjacency, rows = sources.

    Parameters
    ----------
    graph : Graph
        The graph.

    Returns
    -------
    scipy.sparse.csr_array
        Of float64, zeros not stored, indices sorted; changing it leaves ``graph`` as it is.

    Examples
    --------
    >>> import topokit
    >>> topokit.to_scipy(topokit.from_numpy([[0, 2], [1, 0]])).nnz
    2
    """
    return graph.adjacency.copy()


def from_networkx(nx_graph, weight: str = "weight", name: str = "") -> Graph:
    """A :class:`Graph` from a networkx ``Graph`` or ``DiGraph``.

    Nodes keep networkx's order; a missing weight attribute counts as 1. Node names become
    strings; a ``role`` attribute on every node becomes the roles.

    Parameters
    ----------
    nx_graph : networkx.Graph or networkx.DiGraph
        The graph; a multigraph is refused. An undirected one gives an undirected Graph.
    weight : str or None, default "weight"
        The edge attribute holding the strength; None gives every edge weight 1.
    name : str, default ""
        The graph's label; default the networkx graph's ``name``.

    Returns
    -------
    Graph
        The same nodes, edges and weights.

    Raises
    ------
    InvalidGraphError
        If ``nx_graph`` is a multigraph or a weight is not a number.

    See Also
    --------
    to_networkx : The inverse.

    Examples
    --------
    >>> import networkx as nx
    >>> import topokit
    >>> d = nx.DiGraph()
    >>> d.add_edge("x", "y", weight=2.5)
    >>> d.add_edge("y", "z")
    >>> g = topokit.from_networkx(d)
    >>> g, g.weight("x", "y"), g.weight("y", "z")
    (Graph(3 nodes, 2 edges, directed), 2.5, 1.0)
    """
    import networkx as nx

    if nx_graph.is_multigraph():
        raise InvalidGraphError("the networkx graph has multi-edges; merge them into a DiGraph or Graph first")
    nodes = list(nx_graph.nodes)
    try:
        adj = nx.to_scipy_sparse_array(nx_graph, nodelist=nodes, weight=weight, format="csr")
    except (TypeError, ValueError) as exc:
        raise InvalidGraphError(f"the networkx edge attribute {weight!r} must be a number on every edge ({exc}); "
                                f"convert it, e.g. float(d[{weight!r}]), or pass weight=None for unit weights"
                                ) from None
    zero = None if weight is None else next(((u, v) for u, v, w in nx_graph.edges(data=weight, default=1) if w == 0), None)
    if zero is not None:  # a weight of 0 is no edge in a matrix: it would vanish without a word
        raise InvalidGraphError(f"the edge {zero[0]} -> {zero[1]} has {weight} 0, and a zero weight is no edge; "
                                "remove that edge or give it a weight > 0")
    roles = _all_or_none([nx_graph.nodes[n].get("role") for n in nodes], nodes)
    return Graph(adj, nodes=tuple(map(str, nodes)), roles=roles, directed=nx_graph.is_directed(),
                 name=name or str(nx_graph.graph.get("name", "")))


def _all_or_none(roles: list, nodes) -> list | None:
    """Every node's role, or None when no node has one; a graph where only some have one is refused
    (dropping every role without a word hid which node lacked it)."""
    missing = [str(node) for node, role in zip(nodes, roles) if role is None]
    if len(missing) == len(roles):
        return None
    if missing:
        raise LabelMismatchError(f"node {missing[0]!r} has no 'role' ({len(missing)} of {len(roles)} nodes lack one); "
                                 "give every node a role (sensory, memory, motor or other) or none")
    return list(roles)


def to_networkx(graph: Graph):
    """A networkx graph with the same nodes, edges and weights.

    Parameters
    ----------
    graph : Graph
        The graph.

    Returns
    -------
    networkx.DiGraph or networkx.Graph
        A :class:`networkx.DiGraph` (an undirected graph gives a :class:`networkx.Graph`); edge
        attribute ``weight``, node attribute ``role`` when the graph has roles, graph attribute
        ``name``.

    Examples
    --------
    >>> import topokit
    >>> g = topokit.from_numpy([[0, 2], [1, 0]], nodes=("a", "b"))
    >>> list(topokit.to_networkx(g).edges(data="weight"))
    [('a', 'b', 2.0), ('b', 'a', 1.0)]
    """
    import networkx as nx

    g = nx.DiGraph(name=graph.name) if graph.directed else nx.Graph(name=graph.name)
    for i, node in enumerate(graph.nodes):
        g.add_node(node, **({} if graph.roles is None else {"role": graph.roles[i]}))
    src, dst, w = graph.edges()
    g.add_weighted_edges_from((graph.nodes[s], graph.nodes[t], float(x)) for s, t, x in zip(src, dst, w))
    return g


def from_igraph(ig_graph, weight: str = "weight", name: str = "") -> Graph:
    """A :class:`Graph` from an :class:`igraph.Graph`.

    Vertex order is igraph's; names from the ``name`` attribute when present, roles from ``role``.
    An undirected igraph graph gives an undirected Graph.

    Parameters
    ----------
    ig_graph : igraph.Graph
        The graph; multi-edges are refused.
    weight : str, default "weight"
        The edge attribute holding the strength; where the graph has no such attribute every edge
        weighs 1.
    name : str, default ""
        The graph's label.

    Returns
    -------
    Graph
        The same vertices, edges and weights.

    Raises
    ------
    InvalidGraphError
        If ``ig_graph`` has multi-edges (call ``simplify(combine_edges=...)`` first).

    See Also
    --------
    to_igraph : The inverse.

    Examples
    --------
    >>> import igraph as ig
    >>> import topokit
    >>> h = ig.Graph(n=3, edges=[(0, 1), (1, 2)], directed=True)
    >>> h.vs["name"] = ["x", "y", "z"]
    >>> h.es["weight"] = [2.0, 0.5]
    >>> g = topokit.from_igraph(h)
    >>> g, g.weight("x", "y")
    (Graph(3 nodes, 2 edges, directed), 2.0)
    """
    n = ig_graph.vcount()
    edges = np.array(ig_graph.get_edgelist(), dtype=np.int64).reshape(-1, 2)
    attrs = ig_graph.es.attributes()
    w = np.asarray(ig_graph.es[weight], dtype=np.float64) if weight in attrs else np.ones(len(edges))
    src, dst = edges[:, 0], edges[:, 1]
    if not ig_graph.is_directed():
        off = src != dst
        src, dst, w = np.r_[src, dst[off]], np.r_[dst, src[off]], np.r_[w, w[off]]
    if len(src) and len(np.unique(src * n + dst)) != len(src):
        raise InvalidGraphError("the igraph graph has multi-edges; call simplify(combine_edges=...) first")
    adj = sp.csr_array((w, (src, dst)), shape=(n, n))
    vattrs = ig_graph.vs.attributes()
    nodes = tuple(map(str, ig_graph.vs["name"])) if "name" in vattrs else ()
    roles = _all_or_none(ig_graph.vs["role"], nodes or range(n)) if "role" in vattrs else None
    return Graph(adj, nodes=nodes, roles=roles, directed=ig_graph.is_directed(), name=name)


def to_igraph(graph: Graph):
    """An igraph graph with the same nodes, edges and weights.

    Parameters
    ----------
    graph : Graph
        The graph.

    Returns
    -------
    igraph.Graph
        Directed as ``graph`` is; vertex attributes ``name`` (and ``role`` when the graph has
        roles), edge attribute ``weight``, edges in :meth:`Graph.edges` order.

    Examples
    --------
    >>> import topokit
    >>> h = topokit.to_igraph(topokit.from_numpy([[0, 2], [1, 0]], nodes=("a", "b")))
    >>> h.vs["name"], h.get_edgelist(), h.es["weight"]
    (['a', 'b'], [(0, 1), (1, 0)], [2.0, 1.0])
    """
    import igraph as ig

    src, dst, w = graph.edges()
    g = ig.Graph(n=graph.n_nodes, edges=list(zip(src.tolist(), dst.tolist())), directed=graph.directed)
    g.vs["name"] = list(graph.nodes)
    if graph.roles is not None:
        g.vs["role"] = list(graph.roles)
    g.es["weight"] = w.tolist()
    return g


def as_graph(obj, **kwargs) -> Graph:
    """Coerce a Graph, LayeredGraph, numpy array, scipy sparse matrix, networkx or igraph graph to a Graph.

    The one door every public entry point that takes a graph goes through: a :class:`Graph` comes
    back as it is, any object with a ``to_graph()`` method (a :class:`~topokit.LayeredGraph`, a
    user's own type) as what that returns, the others through :func:`from_scipy`, :func:`from_networkx`, :func:`from_igraph` or
    :func:`from_numpy`.

    Parameters
    ----------
    obj : Graph, object with ``to_graph()``, array_like, scipy.sparse matrix, networkx.Graph or igraph.Graph
        The graph; a nested list or a numpy array is a square matrix, rows = sources.
    **kwargs
        Passed to the converter (e.g. ``nodes=``, ``name=``, ``weight=``); ignored for a Graph
        or a LayeredGraph.

    Returns
    -------
    Graph
        The graph.

    Raises
    ------
    InvalidGraphError
        If ``obj`` is none of these, or the converter refuses it.

    Examples
    --------
    >>> import topokit
    >>> topokit.as_graph([[0, 1], [0, 0]])
    Graph(2 nodes, 1 edges, directed)
    >>> topokit.as_graph("a.csv")
    Traceback (most recent call last):
    ...
    topokit.errors.InvalidGraphError: cannot make a graph from str; pass a topokit.Graph or LayeredGraph, ...
    """
    if isinstance(obj, Graph):
        return obj
    if callable(getattr(obj, "to_graph", None)):
        graph = obj.to_graph()
        if not isinstance(graph, Graph):
            raise InvalidGraphError(f"{type(obj).__name__}.to_graph() returned {type(graph).__name__}, not a topokit.Graph")
        return graph
    if sp.issparse(obj):
        return from_scipy(obj, **kwargs)
    module = type(obj).__module__.split(".")[0]
    if module == "networkx":
        return from_networkx(obj, **kwargs)
    if module == "igraph":
        return from_igraph(obj, **kwargs)
    if isinstance(obj, (np.ndarray, list, tuple)):
        return from_numpy(obj, **kwargs)
    raise InvalidGraphError(
        f"cannot make a graph from {type(obj).__name__}; pass a topokit.Graph or LayeredGraph, a square array, "
        "a scipy.sparse matrix, a networkx or an igraph graph"
    )
