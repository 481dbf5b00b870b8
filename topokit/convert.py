"""Adapters between :class:`topokit.Graph` and numpy, scipy.sparse, networkx and igraph.

Edge weights travel as the ``weight`` attribute, node names as the node keys (networkx) or the
``name`` vertex attribute (igraph), roles as the ``role`` attribute.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from topokit.errors import InvalidGraphError
from topokit.graph import Graph


def from_numpy(matrix, nodes=(), roles=None, *, directed: bool = True, name: str = "") -> Graph:
    return Graph(np.asarray(matrix), nodes=tuple(nodes), roles=roles, directed=directed, name=name)


def to_numpy(graph: Graph) -> np.ndarray:
    return graph.adjacency.toarray()


def from_scipy(matrix, nodes=(), roles=None, *, directed: bool = True, name: str = "") -> Graph:
    return Graph(sp.csr_array(matrix), nodes=tuple(nodes), roles=roles, directed=directed, name=name)


def to_scipy(graph: Graph) -> sp.csr_array:
    return graph.adjacency.copy()


def from_networkx(nx_graph, weight: str = "weight", name: str = "") -> Graph:
    """Nodes keep networkx's order; a missing weight attribute counts as 1."""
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
    roles = [nx_graph.nodes[n].get("role") for n in nodes]
    roles = None if any(r is None for r in roles) else roles
    return Graph(adj, nodes=tuple(map(str, nodes)), roles=roles, directed=nx_graph.is_directed(),
                 name=name or str(nx_graph.graph.get("name", "")))


def to_networkx(graph: Graph):
    import networkx as nx

    g = nx.DiGraph(name=graph.name) if graph.directed else nx.Graph(name=graph.name)
    for i, node in enumerate(graph.nodes):
        g.add_node(node, **({} if graph.roles is None else {"role": graph.roles[i]}))
    src, dst, w = graph.edges()
    g.add_weighted_edges_from((graph.nodes[s], graph.nodes[t], float(x)) for s, t, x in zip(src, dst, w))
    return g


def from_igraph(ig_graph, weight: str = "weight", name: str = "") -> Graph:
    """Vertex order is igraph's; names from the ``name`` attribute when present."""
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
    roles = ig_graph.vs["role"] if "role" in vattrs else None
    return Graph(adj, nodes=nodes, roles=roles, directed=ig_graph.is_directed(), name=name)


def to_igraph(graph: Graph):
    import igraph as ig

    src, dst, w = graph.edges()
    g = ig.Graph(n=graph.n_nodes, edges=list(zip(src.tolist(), dst.tolist())), directed=graph.directed)
    g.vs["name"] = list(graph.nodes)
    if graph.roles is not None:
        g.vs["role"] = list(graph.roles)
    g.es["weight"] = w.tolist()
    return g


def as_graph(obj, **kwargs) -> Graph:
    """Coerce a Graph, LayeredGraph, numpy array, scipy sparse matrix, networkx or igraph graph to a
    Graph: the one door every public entry point that takes a graph goes through."""
    from topokit.layered import LayeredGraph

    if isinstance(obj, Graph):
        return obj
    if isinstance(obj, LayeredGraph):
        return obj.to_graph()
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
