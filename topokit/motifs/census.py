"""Triad census: how many node triples of a directed graph fall in each of the 16 classes.

Self-loops are ignored (a 3-node class is about the six cells between three distinct nodes);
weights are ignored (an edge is a non-zero cell).

Bit route (graphs up to ``DENSE_LIMIT`` nodes, batched over many graphs, spread over the cores):
the compiled bit-parallel census of :mod:`topokit.motifs.kernels` (16 neighbourhood patterns of
each node pair counted by popcounts of bit rows), the one ``census_counts`` uses. Matrix route
(:func:`dense_census`, kept as an independent check): every class count is a trace of a product of three dyad matrices (Moody 1998, "Matrix methods for calculating
the triad census"). With M = A o A^T (mutual), D = A - M (asymmetric, i -> j only) and N the null
dyads (i != j, no edge either way), e.g. 030T = tr(D D D^T), 030C = tr(D^3)/3, 201 = tr(M M N)/2,
120D = tr(D M D^T)/2: six matrix products (seven with the disconnected classes), BLAS speed.
Sparse route (larger graphs): igraph's C ``triad_census``.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from math import comb

import numpy as np

from topokit.convert import as_graph
from topokit.errors import InvalidGraphError
from topokit.graph import Graph
from topokit.motifs.classes import CONNECTED, DISCONNECTED, TRIADS, MotifClass

DENSE_LIMIT = 2000  # nodes; above it the census goes through igraph (memory ~ n^2 per matrix)


def binary_adjacency(graph: Graph) -> np.ndarray:
    """The 0/1 adjacency (bool, n x n, diagonal cleared) of a directed graph with >= 3 nodes."""
    if not isinstance(graph, Graph):
        raise InvalidGraphError(f"expected a topokit.Graph, got {type(graph).__name__}; convert it with topokit.as_graph")
    if not graph.directed:
        raise InvalidGraphError(
            f"directed 3-node motifs need a directed graph; {graph!r} is undirected. If each undirected edge "
            "means a connection both ways, pass topokit.Graph(g.adjacency, g.nodes, directed=True)")
    if graph.n_nodes < 3:
        raise InvalidGraphError(f"a 3-node census needs at least 3 nodes; {graph!r} has {graph.n_nodes}")
    adj = graph.adjacency.toarray() != 0
    np.fill_diagonal(adj, False)
    return adj


def _einsum_sum(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    return np.einsum("bij,bij->b", x, y)


def dense_census(adjacency: np.ndarray, include_disconnected: bool = True) -> np.ndarray:
    """Triad counts of a batch of 0/1 adjacencies ``(b, n, n)`` (diagonal ignored), shape ``(b, 16)``
    in the census order of :data:`TRIADS`. Without ``include_disconnected`` the columns of 003, 012
    and 102 are left 0 (one matrix product fewer)."""
    adj = np.asarray(adjacency, dtype=bool)
    if adj.ndim == 2:
        adj = adj[None]
    b, n, _ = adj.shape
    dtype = np.float32 if n**3 < 2**24 else np.float64  # every partial sum stays an exact integer
    a = adj.astype(dtype)
    idx = np.arange(n)
    a[:, idx, idx] = 0
    at = a.transpose(0, 2, 1)
    m = a * at
    d = a - m
    dt = d.transpose(0, 2, 1)
    nul = 1 - a - at + m
    nul[:, idx, idx] = 0
    dd, dn, nd, dm, mm = d @ d, d @ nul, nul @ d, d @ m, m @ m
    ddt = d @ dt
    out = np.zeros((b, 16), dtype=np.float64)
    col = {t.name: i for i, t in enumerate(TRIADS)}
    out[:, col["021D"]] = _einsum_sum(dn, d) / 2  # tr(D N D^T) / 2
    out[:, col["021U"]] = _einsum_sum(nd, d) / 2  # tr(D^T N D) / 2
    out[:, col["021C"]] = _einsum_sum(dd, nul)  # tr(D D N)
    out[:, col["111D"]] = _einsum_sum(nd, m)  # tr(M D^T N)
    out[:, col["111U"]] = _einsum_sum(dn, m)  # tr(M D N)
    out[:, col["030T"]] = _einsum_sum(dd, d)  # tr(D D D^T)
    out[:, col["030C"]] = _einsum_sum(dd, dt) / 3  # tr(D^3) / 3
    out[:, col["201"]] = _einsum_sum(mm, nul) / 2  # tr(M M N) / 2
    out[:, col["120D"]] = _einsum_sum(dm, d) / 2  # tr(D M D^T) / 2
    out[:, col["120U"]] = _einsum_sum(ddt, m) / 2  # tr(D^T M D) / 2
    out[:, col["120C"]] = _einsum_sum(dd, m)  # tr(D D M)
    out[:, col["210"]] = _einsum_sum(mm, dt)  # tr(M M D)
    out[:, col["300"]] = _einsum_sum(mm, m) / 6  # tr(M^3) / 6
    if include_disconnected:
        nn = nul @ nul
        out[:, col["012"]] = _einsum_sum(nn, d)  # tr(D N N)
        out[:, col["102"]] = _einsum_sum(nn, m) / 2  # tr(M N N) / 2
        out[:, col["003"]] = comb(n, 3) - out.sum(axis=1)
    return np.rint(out).astype(np.int64)


def igraph_census(adjacency: np.ndarray) -> np.ndarray:
    """Triad counts of one 0/1 adjacency by igraph's C ``triad_census`` (census order, length 16)."""
    import igraph as ig

    adj = np.asarray(adjacency, dtype=bool).copy()
    np.fill_diagonal(adj, False)
    src, dst = np.nonzero(adj)
    g = ig.Graph(n=adj.shape[0], edges=np.column_stack([src, dst]).tolist(), directed=True)
    return np.asarray(list(g.triad_census()), dtype=np.int64)


@lru_cache(maxsize=1)
def triad_table() -> np.ndarray:
    """Census index (order of :data:`TRIADS`) of each of the 64 codes of the six cells among nodes
    i, j, k: bits i->j (1), j->i (2), i->k (4), k->i (8), j->k (16), k->j (32)."""
    cells = [(0, 1), (1, 0), (0, 2), (2, 0), (1, 2), (2, 1)]
    adj = np.zeros((64, 3, 3), dtype=bool)
    for code in range(64):
        for bit, (s, t) in enumerate(cells):
            adj[code, s, t] = bool(code >> bit & 1)
    return np.argmax(dense_census(adj), axis=1).astype(np.int8)


def bit_census(adjacency: np.ndarray) -> np.ndarray:
    """``(b, 16)`` triad counts of a batch ``(b, n, n)`` by the compiled bit-parallel census
    (:mod:`topokit.motifs.kernels`), the nulls spread over the cores; exact, and the same for any
    thread count."""
    from topokit._threads import prepare_parallel
    from topokit.motifs.kernels import census_batch

    prepare_parallel()
    adj = np.ascontiguousarray(adjacency, dtype=bool)
    if adj.ndim == 2:
        adj = adj[None]
    return census_batch(adj, triad_table())


def census_counts(adjacency: np.ndarray, include_disconnected: bool = True) -> np.ndarray:
    """``(b, 16)`` triad counts of a batch ``(b, n, n)``: the bit-parallel census up to DENSE_LIMIT
    nodes (every class, whatever ``include_disconnected``), igraph above."""
    adj = np.asarray(adjacency, dtype=bool)
    if adj.ndim == 2:
        adj = adj[None]
    if adj.shape[1] <= DENSE_LIMIT:
        return bit_census(adj)
    return np.stack([igraph_census(x) for x in adj])


@dataclass(frozen=True, eq=False)
class MotifCensus:
    """Counts per class: the 13 connected ones in motif-number order (then 003, 012, 102 on request).

    Made by :func:`motif_census`. Index it by any key :func:`~topokit.motifs.motif_class` takes:
    ``census[5]``, ``census["030T"]``, ``census["milo:38"]``.

    Parameters
    ----------
    classes : tuple of MotifClass
        The classes counted, in column order.
    counts : numpy.ndarray of int64
        Node triples of each class.
    n_nodes : int
        Nodes of the graph.
    n_edges : int
        Edges between distinct nodes (self-loops left out).
    name : str, default ""
        The graph's name.

    Examples
    --------
    >>> import topokit
    >>> from topokit.examples import feed_forward_loop
    >>> ffl = feed_forward_loop()
    >>> census = topokit.motif_census(ffl)
    >>> census[5], census["030C"], census.n_connected
    (1, 0, 1)
    """

    classes: tuple[MotifClass, ...]
    counts: np.ndarray
    n_nodes: int
    n_edges: int  # without self-loops
    name: str = ""

    @property
    def n_connected(self) -> int:
        """Connected triads (the denominator of motif frequencies)."""
        return int(sum(c for t, c in zip(self.classes, self.counts) if t.connected))

    @property
    def frequency(self) -> np.ndarray:
        """Count / all connected triads (NaN when there are none); disconnected classes get NaN."""
        total = self.n_connected
        conn = np.array([t.connected for t in self.classes])
        with np.errstate(invalid="ignore", divide="ignore"):
            return np.where(conn, self.counts / total if total else np.nan, np.nan)

    def __getitem__(self, key) -> int:
        from topokit.motifs.classes import motif_class

        name = motif_class(key).name
        for t, c in zip(self.classes, self.counts):
            if t.name == name:
                return int(c)
        raise KeyError(f"{name} is not in this census; call motif_census(..., include_disconnected=True)")

    def to_frame(self):
        """The census as a table, one row per class.

        Returns
        -------
        pandas.DataFrame
            Columns ``motif`` (number; none for disconnected classes), ``triad``, ``milo_id``,
            ``count`` and ``frequency``.
        """
        import pandas as pd

        return pd.DataFrame({"motif": [t.number for t in self.classes], "triad": [t.name for t in self.classes],
                             "milo_id": [t.milo_id for t in self.classes], "count": self.counts,
                             "frequency": self.frequency}).astype({"motif": "Int64"})


def motif_census(graph, include_disconnected: bool = False) -> MotifCensus:
    """Count the directed 3-node classes of ``graph`` (anything :func:`~topokit.as_graph` reads).

    Self-loops and weights are ignored (an edge is a non-zero cell). Every node triple falls in one
    of the 16 triad classes (Holland & Leinhardt [1]_); the 13 connected ones are the 3-node motifs
    of Milo et al. [2]_, counted as in Wang et al. 2024 [3]_, Section 3.7. Up to ``DENSE_LIMIT``
    nodes the counts come from a compiled bit-parallel census (checked against the traces of
    products of the mutual, asymmetric and null dyad matrices of Moody [4]_, e.g.
    030C = tr(D^3)/3); above it from igraph's ``triad_census``.

    Parameters
    ----------
    graph : Graph or graph-like
        A directed graph with at least 3 nodes; anything :func:`~topokit.as_graph` reads.
    include_disconnected : bool, default False
        Also count the disconnected classes 003, 012 and 102.

    Returns
    -------
    MotifCensus
        The 13 connected classes in motif-number order (:data:`topokit.motifs.MOTIFS`), and the
        disconnected 003, 012, 102 after them when ``include_disconnected``.

    Raises
    ------
    InvalidGraphError
        If the graph is undirected or has fewer than 3 nodes.

    References
    ----------
    .. [1] Holland, P. W. & Leinhardt, S. (1970). A method for detecting structure in sociometric
       data. Am. J. Sociol. 76, 492-513.
    .. [2] Milo, R. et al. (2002). Network motifs: simple building blocks of complex networks.
       Science 298, 824-827.
    .. [3] Wang, Y. et al. (2024). Brain topology improved spiking neural network for efficient
       reinforcement learning of continuous control. Front. Neurosci. 18:1325062.
    .. [4] Moody, J. (1998). Matrix methods for calculating the triad census. Social Networks 20,
       291-299.

    Examples
    --------
    A 4-node graph: the feed-forward loop a -> b -> c, a -> c, and d -> a. Of its four triples,
    {a, b, c} is an FFL (motif 5), {a, b, d} and {a, c, d} are chains d -> a -> x (motif 2) and
    {b, c, d} has one edge (012, disconnected):

    >>> import topokit
    >>> g = topokit.from_numpy([[0, 1, 1, 0], [0, 0, 1, 0], [0, 0, 0, 0], [1, 0, 0, 0]], nodes=tuple("abcd"))
    >>> census = topokit.motif_census(g, include_disconnected=True)
    >>> {c.label: int(n) for c, n in zip(census.classes, census.counts) if n}
    {'2 (021C)': 2, '5 (030T)': 1, '012': 1}
    """
    graph = as_graph(graph)
    adj = binary_adjacency(graph)
    counts = census_counts(adj, include_disconnected)[0]
    order = CONNECTED + (DISCONNECTED if include_disconnected else ())
    return MotifCensus(tuple(TRIADS[i] for i in order), counts[list(order)], graph.n_nodes,
                       int(adj.sum()), graph.name)
