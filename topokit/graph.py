"""The one canonical graph type of topokit: a weighted directed graph over a sparse matrix.

``Graph.adjacency[i, j] = w > 0`` is the edge i -> j (rows are sources, columns targets), as in
the Oh et al. 2014 connectivity matrix. Weights are finite and positive; excitatory/inhibitory
signs are not weights and live in :class:`topokit.layered.LayeredGraph`. Nodes carry a name and
optionally a role (``sensory``, ``memory``, ``motor`` or ``other``).
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from functools import cached_property

import numpy as np
import scipy.sparse as sp

from topokit.errors import ConstraintError, EmptyGraphError, InvalidGraphError, LabelMismatchError, UnknownNameError

ROLES = ("sensory", "memory", "motor", "other")


def _validated_csr(matrix) -> sp.csr_array:
    if not sp.issparse(matrix):
        try:
            matrix = np.asarray(matrix)
        except ValueError as exc:  # a ragged nested list
            raise InvalidGraphError(f"adjacency must be a square matrix (every row as long as the others): {exc}") from None
    if matrix.dtype.kind == "c":
        raise InvalidGraphError("adjacency must be real: got complex numbers; pass the real strengths "
                                "(e.g. numpy.abs or .real of the matrix, whichever you mean)")
    if sp.issparse(matrix):
        csr = sp.csr_array(matrix, dtype=np.float64)
    else:
        try:
            arr = matrix.astype(np.float64)
        except (TypeError, ValueError) as exc:
            raise InvalidGraphError(f"adjacency must be numeric: {exc}") from None
        if arr.ndim != 2:
            raise InvalidGraphError(f"adjacency must be a 2-D matrix, got {arr.ndim} dimension(s)")
        csr = sp.csr_array(arr)
    n_rows, n_cols = csr.shape
    if n_rows != n_cols:
        raise InvalidGraphError(
            f"adjacency must be square (rows = sources, columns = targets), got {n_rows}x{n_cols}"
        )
    if n_rows == 0:
        raise EmptyGraphError("the graph has no nodes; pass a matrix with at least one row")
    data = csr.data
    bad = ~np.isfinite(data)
    if bad.any():
        rows = np.repeat(np.arange(n_rows), np.diff(csr.indptr))
        k = int(np.flatnonzero(bad)[0])
        raise InvalidGraphError(
            f"{int(bad.sum())} weight(s) are NaN or infinite, first at ({rows[k]}, {csr.indices[k]}); "
            "replace them with 0 (no edge) or a finite strength"
        )
    if (data < 0).any():
        raise InvalidGraphError(
            f"{int((data < 0).sum())} weight(s) are negative; connection strengths must be >= 0 "
            "(excitatory/inhibitory signs belong to a LayeredGraph, not to the weights)"
        )
    csr.eliminate_zeros()
    csr.sort_indices()
    csr.sum_duplicates()
    return csr


def _labels(values, n: int, what: str) -> tuple[str, ...]:
    values = tuple(str(v) for v in values)
    if len(values) != n:
        raise LabelMismatchError(f"{len(values)} {what} given for a graph of {n} nodes")
    return values


@dataclass(frozen=True, eq=False)
class Graph:
    """A weighted directed graph: sparse adjacency (rows = sources) plus node names and roles.

    ``adjacency[i, j] = w > 0`` is the edge ``i -> j`` of strength ``w``, the layout of the Oh et al.
    2014 connectivity matrix [1]_ that Wang et al. 2024 [2]_ start from. Build it from anything with
    :func:`topokit.convert.as_graph` or directly from a matrix. ``directed=False`` marks a symmetric
    adjacency whose edges are unordered pairs. A Graph is frozen: every method that changes it
    returns a new one.

    Parameters
    ----------
    adjacency : array_like or scipy.sparse array, shape (n, n)
        Connection strengths, finite and >= 0, rows = sources, columns = targets; 0 is no edge.
        Stored as a :class:`scipy.sparse.csr_array` of float64 (zeros dropped, indices sorted).
    nodes : sequence of str, optional
        The ``n`` unique node names, in matrix order; default ``"0"``, ``"1"``, ...
    roles : sequence of str, optional
        One role per node, each one of :data:`ROLES` (``"sensory"``, ``"memory"``, ``"motor"``,
        ``"other"``); default None, no roles (:func:`topokit.select` needs them).
    directed : bool, default True
        False marks a symmetric adjacency whose edges are unordered pairs.
    name : str, default ""
        A label carried into reprs, file names and the graphs derived from this one.

    Raises
    ------
    InvalidGraphError
        If ``adjacency`` is not a real square matrix, has NaN, infinite or negative weights, or is
        not symmetric while ``directed=False``.
    EmptyGraphError
        If ``adjacency`` has no rows.
    LabelMismatchError
        If ``nodes`` or ``roles`` do not have one entry per node, or a node name repeats.
    UnknownNameError
        If a role is not one of :data:`ROLES`.

    See Also
    --------
    topokit.as_graph : Coerce numpy, scipy, networkx or igraph graphs to a Graph.
    topokit.read_graph : Read a matrix CSV, an edge-list CSV or GraphML.

    References
    ----------
    .. [1] Oh, S. W. et al. (2014). A mesoscale connectome of the mouse brain. Nature 508, 207-214.
    .. [2] Wang, Y. et al. (2024). Brain topology improved spiking neural network for efficient
       reinforcement learning of continuous control. Front. Neurosci. 18:1325062.

    Examples
    --------
    >>> import numpy as np
    >>> from topokit import Graph
    >>> g = Graph(np.array([[0, 2, 0], [0, 0, 1], [3, 0, 0]]), nodes=("a", "b", "c"))
    >>> g
    Graph(3 nodes, 3 edges, directed)
    >>> g.weight("c", "a"), g.density
    (3.0, 0.3333333333333333)
    """

    adjacency: sp.csr_array
    nodes: tuple[str, ...] = ()
    roles: tuple[str, ...] | None = None
    directed: bool = True
    name: str = ""
    _index: dict = field(init=False, repr=False, compare=False)

    def __post_init__(self):
        if not isinstance(self.directed, (bool, np.bool_)):  # directed="False" is a non-empty string: True
            raise ConstraintError(f"directed must be True or False, got {self.directed!r}")
        csr = _validated_csr(self.adjacency)
        n = csr.shape[0]
        nodes = _labels(self.nodes, n, "node names") if len(self.nodes) else tuple(map(str, range(n)))
        if len(set(nodes)) != n:
            dup = sorted({x for x in nodes if nodes.count(x) > 1})[:5]
            raise LabelMismatchError(f"node names must be unique; repeated: {dup}")
        blank = [i for i, x in enumerate(nodes) if not x.strip()]
        if blank:
            raise LabelMismatchError(f"node names must not be blank; node {blank[0]} is {nodes[blank[0]]!r}")
        roles = None
        if self.roles is not None:
            roles = _labels(self.roles, n, "roles")
            unknown = sorted(set(roles) - set(ROLES))
            if unknown:
                raise UnknownNameError("role", unknown[0], ROLES)
        if not self.directed and (csr != csr.T).nnz:
            raise InvalidGraphError("directed=False needs a symmetric adjacency; symmetrise it first")
        object.__setattr__(self, "adjacency", csr)
        object.__setattr__(self, "nodes", nodes)
        object.__setattr__(self, "roles", roles)
        object.__setattr__(self, "_index", {name: i for i, name in enumerate(nodes)})

    # -- sizes -------------------------------------------------------------------------------
    @property
    def n_nodes(self) -> int:
        """Number of nodes (rows of the adjacency)."""
        return self.adjacency.shape[0]

    @property
    def n_edges(self) -> int:
        """Number of edges (an undirected edge counted once, self-loops included)."""
        if self.directed:
            return int(self.adjacency.nnz)
        return int((self.adjacency.nnz + self.n_self_loops) // 2)

    @property
    def n_self_loops(self) -> int:
        """Number of self-loops (non-zero diagonal cells)."""
        return int(np.count_nonzero(self.adjacency.diagonal()))

    @property
    def density(self) -> float:
        """Non-zero cells over all n^2 cells (diagonal included, as the paper's ~37% counts)."""
        return self.adjacency.nnz / self.n_nodes**2

    # -- edges -------------------------------------------------------------------------------
    @cached_property
    def _edge_arrays(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        coo = self.adjacency.tocoo()
        src, dst, w = coo.row.astype(np.int64), coo.col.astype(np.int64), coo.data
        if not self.directed:
            keep = src <= dst
            src, dst, w = src[keep], dst[keep], w[keep]
        order = np.lexsort((dst, src))
        return src[order], dst[order], w[order]

    def edges(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The edges as ``(source, target, weight)`` arrays, in row-major order.

        Returns
        -------
        source, target : numpy.ndarray of int64
            Node indices of every edge's ends (undirected graph: ``source <= target``, each edge once).
        weight : numpy.ndarray of float64
            The edge strengths.

        Examples
        --------
        >>> import numpy as np
        >>> from topokit import Graph
        >>> Graph(np.array([[0, 2, 0], [0, 0, 1], [3, 0, 0]])).edges()
        (array([0, 1, 2]), array([1, 2, 0]), array([2., 1., 3.]))
        """
        return self._edge_arrays

    def weight(self, source: str, target: str) -> float:
        """The strength of the edge ``source -> target`` (0.0 where there is none).

        Parameters
        ----------
        source, target : str
            Node names.

        Returns
        -------
        float
            ``adjacency[index(source), index(target)]``.

        Raises
        ------
        UnknownNameError
            If a name is not a node; the message suggests the closest names.
        """
        return float(self.adjacency[self.index(source), self.index(target)])

    # -- nodes -------------------------------------------------------------------------------
    def index(self, node: str) -> int:
        """The row/column index of a node.

        Parameters
        ----------
        node : str
            A node name.

        Returns
        -------
        int
            Its position in :attr:`nodes`.

        Raises
        ------
        UnknownNameError
            If ``node`` is not a node; the message suggests the closest names (``'B'`` -> ``'b'``).
        """
        try:
            return self._index[node]
        except KeyError:
            raise UnknownNameError("node", node, self.nodes) from None

    def indices(self, nodes) -> np.ndarray:
        """The indices of several nodes, in the order given.

        Parameters
        ----------
        nodes : iterable of str
            Node names.

        Returns
        -------
        numpy.ndarray of int64
            ``[index(n) for n in nodes]``.

        Raises
        ------
        UnknownNameError
            If a name is not a node.
        """
        return np.array([self.index(n) for n in nodes], dtype=np.int64)

    def role_of(self, node: str) -> str | None:
        """The role of a node.

        Parameters
        ----------
        node : str
            A node name.

        Returns
        -------
        str or None
            One of :data:`ROLES`, or None when the graph has no roles.

        Raises
        ------
        UnknownNameError
            If ``node`` is not a node.
        """
        return None if self.roles is None else self.roles[self.index(node)]

    # -- derived graphs ------------------------------------------------------------------------
    def subgraph(self, nodes) -> Graph:
        """The node-induced subgraph on ``nodes``, kept in the given order.

        Parameters
        ----------
        nodes : iterable of str
            Node names; the subgraph's node ``k`` is ``nodes[k]``.

        Returns
        -------
        Graph
            Every edge of this graph between two of ``nodes``, with its weight; roles, name and
            ``directed`` kept.

        Raises
        ------
        UnknownNameError
            If a name is not a node.

        Examples
        --------
        >>> import numpy as np
        >>> from topokit import Graph
        >>> g = Graph(np.array([[0, 2, 0], [0, 0, 1], [3, 0, 0]]), nodes=("a", "b", "c"))
        >>> g.subgraph(["c", "a"]).adjacency.toarray()
        array([[0., 3.],
               [0., 0.]])
        """
        idx = self.indices(nodes)
        roles = None if self.roles is None else tuple(self.roles[i] for i in idx)
        sub = self.adjacency[idx][:, idx]
        return replace(self, adjacency=sub, nodes=tuple(self.nodes[i] for i in idx), roles=roles)

    def without_self_loops(self) -> Graph:
        """This graph with its diagonal cleared.

        Returns
        -------
        Graph
            The same nodes, roles and other edges, no self-loop.
        """
        adj = self.adjacency.tolil()
        adj.setdiag(0)
        return replace(self, adjacency=adj.tocsr())

    def to_undirected(self, combine: str = "max") -> Graph:
        """Symmetrise: a reciprocal pair i<->j becomes one edge of weight max/mean/sum of the two.

        ``mean`` averages over the directions present (a one-way edge keeps its weight).
        Self-loops keep their weight under every rule.

        Parameters
        ----------
        combine : {"max", "mean", "sum"}, default "max"
            How the weights ``w_ij`` and ``w_ji`` of a node pair combine.

        Returns
        -------
        Graph
            An undirected graph (``directed=False``) with a symmetric adjacency.

        Raises
        ------
        UnknownNameError
            If ``combine`` is not one of the three rules.

        Examples
        --------
        >>> import numpy as np
        >>> from topokit import Graph
        >>> g = Graph(np.array([[0, 2], [1, 0]]))
        >>> [g.to_undirected(rule).weight("0", "1") for rule in ("max", "mean", "sum")]
        [2.0, 1.5, 3.0]
        """
        a, at = self.adjacency, self.adjacency.T.tocsr()
        if combine == "max":
            sym = a.maximum(at)
        elif combine == "sum":
            sym = a + at
            sym.setdiag(a.diagonal())
        elif combine == "mean":
            count = (a > 0).astype(np.float64) + (at > 0).astype(np.float64)
            total = a + at
            sym = total.multiply(count.power(-1))
            sym.setdiag(a.diagonal())
        else:
            raise UnknownNameError("combine rule", combine, ("max", "mean", "sum"))
        return replace(self, adjacency=sp.csr_array(sym), directed=False)

    def with_roles(self, roles) -> Graph:
        """This graph with node roles (what :func:`topokit.select` and layering need).

        Parameters
        ----------
        roles : dict or sequence of str
            ``{node name: role}`` for every node, or one role per node in node order; each role one
            of :data:`ROLES`.

        Returns
        -------
        Graph
            The same graph with ``roles`` set.

        Raises
        ------
        LabelMismatchError
            If a node has no role, or the sequence's length is not the number of nodes.
        UnknownNameError
            If a role is not one of :data:`ROLES`.

        Examples
        --------
        >>> import numpy as np
        >>> from topokit import Graph
        >>> g = Graph(np.eye(3)[[1, 2, 0]], nodes=("a", "b", "c"))
        >>> g.with_roles({"a": "sensory", "b": "memory", "c": "motor"}).role_of("c")
        'motor'
        """
        if isinstance(roles, dict):
            missing = [n for n in self.nodes if n not in roles]
            if missing:
                raise LabelMismatchError(f"no role given for {len(missing)} node(s), e.g. {missing[:5]}")
            roles = [roles[n] for n in self.nodes]
        return replace(self, roles=tuple(roles))

    def require_edges(self, at_least: int = 1, what: str = "this algorithm") -> Graph:
        """This graph, if it has at least ``at_least`` edges (a guard for algorithms).

        Parameters
        ----------
        at_least : int, default 1
            The fewest edges the caller needs.
        what : str, default "this algorithm"
            The caller's name, for the error message.

        Returns
        -------
        Graph
            ``self``, unchanged.

        Raises
        ------
        EmptyGraphError
            If the graph has fewer edges: "<what> needs at least <at_least> edge(s); the graph has <m>".
        """
        if self.n_edges < at_least:
            raise EmptyGraphError(f"{what} needs at least {at_least} edge(s); the graph has {self.n_edges}")
        return self

    def __repr__(self) -> str:
        kind = "directed" if self.directed else "undirected"
        label = f"{self.name!r}, " if self.name else ""
        return f"Graph({label}{self.n_nodes} nodes, {self.n_edges} edges, {kind})"
