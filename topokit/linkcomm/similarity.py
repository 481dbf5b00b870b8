"""Link similarity for every pair of links that share a node (Ahn et al. 2010, Eq. 1-2 of Wang et al. 2024).

Two links ``e1``, ``e2`` meeting at node ``k`` are compared through their other endpoints ``i`` and
``j`` (a self-loop's other endpoint is ``k`` itself): the Tanimoto coefficient

    S(e1, e2) = a_i . a_j / (|a_i|^2 + |a_j|^2 - a_i . a_j)

of the nodes' weight vectors ``a_i = (Ã_i1 .. Ã_iN)`` with ``Ã = W + diag(d)``. The diagonal ``d``
is, by name, ``"mean"`` (Eq. 2 and Ahn's reference code: the mean weight of the node's links,
self-loops not counted) or ``"one"`` (linkcomm R). ``similarity="jaccard"`` uses unit weights and a
unit diagonal, i.e. the Jaccard index of inclusive neighbourhoods; a kept self-loop adds its weight
to ``Ã_kk`` (Tanimoto only). Pairs that share no node have similarity 0 and are never formed.

Per mode (see :mod:`topokit.linkcomm.links`):

``undirected``
    ``a_i`` is row ``i`` of the symmetric ``Ã``.
``directed``
    Each endpoint is described by its profile facing ``k``: a source ``i`` of ``k`` (link
    ``i -> k``) by ``(out_i, in_i)``, a target ``j`` of ``k`` (link ``k -> j``) by ``(in_j, out_j)``,
    where ``out_i`` is row ``i`` and ``in_i`` column ``i`` of ``Ã`` (length 2N). Two sources or two
    targets of ``k`` are thus compared by what they project to and what projects to them; for a
    chain ``i -> k -> j`` the dot product is ``out_i . in_j + in_i . out_j`` (``i``'s targets against
    ``j``'s sources, which always share ``k``), and the coefficient is multiplied by ``dirweight``
    (links meeting ``k`` in opposite orientation). A self-loop counts as the same orientation as
    any link. The two links of a reciprocal pair meet at both their nodes; the larger of the two
    similarities is used.
``linkcomm``
    linkcomm R's directed Tanimoto (``getEdgeSimilarities``): ``a_i`` over the undirected
    neighbourhood, and every common neighbour ``c`` of ``i`` and ``j`` whose link to ``i`` and link
    to ``j`` have different orientation (one is ``i -> c``, the other ``c -> j``) has its entries
    in both vectors, dot product and norms alike, multiplied by ``dirweight`` (linkcomm R itself
    treats ``dirweight=0`` as 1, a quirk not copied).

Pairs are enumerated node by node (sum over nodes of C(k, 2)). The dot products are node-level
matrix products read at the pairs' other endpoints: up to ``DENSE_NODE_LIMIT`` nodes scipy's sparse
products, gathered from a dense copy; above, each pair's entry alone, as the dot product of two sparse
rows (compiled, pairs split between threads), so no node-by-node product is built. Both sum in
ascending index order (no BLAS), so they agree bit for bit and no thread count changes a bit; no
m x m matrix is ever built.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numba
import numpy as np
import scipy.sparse as sp

from topokit._threads import prepare_parallel
from topokit.errors import ConstraintError
from topokit.linkcomm.links import LinkSet
from topokit.validation import check_choice

SIMILARITIES = ("tanimoto", "jaccard")
DIAGONALS = ("mean", "one")
DENSE_NODE_LIMIT = 2048  # node-level products are gathered from a dense copy up to this many nodes
_OUT, _IN, _LOOP = 0, 1, 2


@dataclass(frozen=True, eq=False)
class LinkPairs:
    """Every pair ``a[p] < b[p]`` of links sharing a node, with its similarity ``s[p]`` in (0, 1].

    The sparse similarity graph the dendrogram is built on (pairs that share no node have
    similarity 0 and are not listed). Made by :func:`link_similarities`.

    Parameters
    ----------
    a, b : numpy.ndarray of int, shape (p,)
        Link ids of each pair, ``a < b``.
    s : numpy.ndarray of float64, shape (p,)
        Their similarities.

    Examples
    --------
    >>> import numpy as np
    >>> from topokit.linkcomm import LinkPairs
    >>> len(LinkPairs(np.array([0, 0]), np.array([1, 2]), np.array([0.6, 0.2])))
    2
    """

    a: np.ndarray
    b: np.ndarray
    s: np.ndarray

    def __len__(self) -> int:
        return len(self.a)


@numba.njit(cache=True)
def _pairs_within_groups(starts, link, other, role):
    """Every pair ``p < q`` of entries inside each group ``starts[g]:starts[g + 1]``, group by group:
    the link ids and other endpoints of both entries, and whether the two links meet in opposite
    orientation (one leaves the node, the other enters it; a loop has no orientation)."""
    total = 0
    for g in range(len(starts) - 1):
        k = starts[g + 1] - starts[g]
        total += k * (k - 1) // 2
    la, lb = np.empty(total, link.dtype), np.empty(total, link.dtype)
    oa, ob = np.empty(total, other.dtype), np.empty(total, other.dtype)
    opposite = np.empty(total, np.bool_)
    t = 0
    for g in range(len(starts) - 1):
        for p in range(starts[g], starts[g + 1]):
            for q in range(p + 1, starts[g + 1]):
                la[t], lb[t], oa[t], ob[t] = link[p], link[q], other[p], other[q]
                opposite[t] = role[p] != role[q] and role[p] != _LOOP and role[q] != _LOOP
                t += 1
    return la, lb, oa, ob, opposite


def _incident_pairs(links: LinkSet):
    """All (link, link) pairs meeting at a node: link ids, their other endpoints, opposite orientation."""
    e = np.arange(links.m)
    loop = links.is_loop
    nl = ~loop
    node = np.r_[links.sources[nl], links.targets[nl], links.sources[loop]]
    link = np.r_[e[nl], e[nl], e[loop]]
    other = np.r_[links.targets[nl], links.sources[nl], links.sources[loop]]
    role = np.r_[np.full(nl.sum(), _OUT), np.full(nl.sum(), _IN), np.full(loop.sum(), _LOOP)].astype(np.int8)
    order = np.lexsort((link, node))
    small = np.int32 if max(links.m, links.n_nodes) < 2**31 else np.int64  # halves memory traffic
    node, link, other, role = node[order], link[order].astype(small), other[order].astype(small), role[order]
    starts = np.flatnonzero(np.r_[True, node[1:] != node[:-1], True])
    return _pairs_within_groups(starts, link, other, role)


def _diag(values: np.ndarray) -> sp.csr_array:
    return sp.diags_array(values, format="csr")


def _node_matrices(links: LinkSet, similarity: str, diagonal: str):
    """Oriented weights ``W`` (no loops), the diagonal ``d`` and the loop weights, per node."""
    n = links.n_nodes
    w = links.weights if similarity == "tanimoto" else np.ones(links.m)
    loop = links.is_loop
    s, t, wn = links.sources[~loop], links.targets[~loop], w[~loop]
    strength = np.bincount(s, wn, n) + np.bincount(t, wn, n)
    degree = np.bincount(s, minlength=n) + np.bincount(t, minlength=n)
    if similarity == "jaccard" or diagonal == "one":
        d = np.ones(n)
    else:
        d = np.divide(strength, degree, out=np.zeros(n), where=degree > 0)
    loop_w = np.zeros(n)
    if similarity == "tanimoto":
        loop_w[links.sources[loop]] = w[loop]
    return sp.csr_array((wn, (s, t)), shape=(n, n)), d + loop_w


ROW_DOT_CHUNKS = 64  # pairs are split into this many chunks, whatever the thread count


@numba.njit(cache=True, parallel=True)
def _row_dots(xp, xi, xv, yp, yi, yv, i, j, width):
    """``sum_k X[i[p], k] Y[j[p], k]`` for every p (sparse rows, sorted indices): row ``i[p]`` is
    scattered into a dense accumulator once per run of equal ``i`` and row ``j[p]`` read against it,
    ascending k as in scipy's own product, so the sums have its bits (absent entries add an exact 0).
    Chunks of pairs run in parallel; no sum depends on the chunking."""
    out = np.empty(len(i))
    bounds = np.linspace(0, len(i), ROW_DOT_CHUNKS + 1).astype(np.int64)
    for c in numba.prange(ROW_DOT_CHUNKS):
        dense = np.zeros(width)
        row = -1
        for p in range(bounds[c], bounds[c + 1]):
            if i[p] != row:
                if row >= 0:
                    dense[xi[xp[row]:xp[row + 1]]] = 0.0
                row = i[p]
                dense[xi[xp[row]:xp[row + 1]]] = xv[xp[row]:xp[row + 1]]
            acc = 0.0
            for e in range(yp[j[p]], yp[j[p] + 1]):
                acc += dense[yi[e]] * yv[e]
            out[p] = acc
    return out


def _sorted_rows(matrix) -> sp.csr_array:
    csr = sp.csr_array(matrix)
    csr.sum_duplicates()  # also sorts the indices
    return csr


@dataclass(frozen=True, eq=False)
class _NodePairs:
    """Node-by-node matrices evaluated for the node pairs ``(i[p], j[p])`` only.

    Up to ``DENSE_NODE_LIMIT`` nodes the terms are whole dense n x n matrices, combined elementwise
    and gathered once (:meth:`values`); above, each term is a vector over the pairs, an entry
    ``(X Y)_ij`` being the dot product of row ``i`` of ``X`` and column ``j`` of ``Y`` (:func:`_row_dots`),
    so no product matrix is built. Both give the bits of scipy's product."""

    i: np.ndarray
    j: np.ndarray
    n: int

    @property
    def dense(self) -> bool:
        return self.n <= DENSE_NODE_LIMIT

    def subset(self, mask: np.ndarray) -> _NodePairs:
        """The pairs where ``mask`` holds."""
        return _NodePairs(self.i[mask], self.j[mask], self.n)

    def product(self, X, Y) -> np.ndarray:
        """The term ``(X @ Y)_ij``."""
        if self.dense:
            return (X @ Y).toarray()
        x, yt = _sorted_rows(X), _sorted_rows(Y.T)
        prepare_parallel()
        return _row_dots(x.indptr, x.indices, x.data, yt.indptr, yt.indices, yt.data, self.i, self.j, x.shape[1])

    def rows(self, v: np.ndarray) -> np.ndarray:
        """The term ``v_i``."""
        return v[:, None] if self.dense else v[self.i]

    def cols(self, v: np.ndarray) -> np.ndarray:
        """The term ``v_j``."""
        return v[None, :] if self.dense else v[self.j]

    def values(self, term: np.ndarray) -> np.ndarray:
        """A combined term's value at every pair."""
        return term[self.i, self.j] if self.dense else term


def _rowsum(x) -> np.ndarray:
    return np.asarray(x.sum(axis=1)).ravel()


def _tanimoto(at: _NodePairs, dot, n_i, n_j) -> np.ndarray:
    """T = dot / (n_i + n_j - dot) at every pair, from the terms of ``at``."""
    den = n_i + n_j  # in place from here: every array of a large graph's pairs costs its page faults
    den -= dot
    with np.errstate(divide="ignore", invalid="ignore"):  # dense terms: nodes without links are never gathered
        return at.values(np.divide(dot, den, out=den))


def _similarity_undirected(W, diag, at: _NodePairs):
    U = W + W.T + _diag(diag)
    norm = _rowsum(U * U)
    return _tanimoto(at, at.product(U, U), at.rows(norm), at.cols(norm))


def _similarity_directed(W, diag, at: _NodePairs, opposite):
    """Same orientation: out_i . out_j + in_i . in_j; opposite (a chain): out_i . in_j + in_i . out_j."""
    A = W + _diag(diag)
    sq = A * A
    norm = _rowsum(sq) + _rowsum(sq.T)
    s = np.empty(len(at.i))
    same, chain = at.subset(~opposite), at.subset(opposite)  # (A A)_ij = out_i . in_j: a chain i -> k -> j
    s[~opposite] = _tanimoto(same, same.product(A, A.T) + same.product(A.T, A), same.rows(norm), same.cols(norm))
    s[opposite] = _tanimoto(chain, chain.product(A, A) + chain.product(A.T, A.T), chain.rows(norm), chain.cols(norm))
    return s


def _max_over_duplicates(a, b, s, m):
    """Pairs listed more than once (reciprocal links meet twice) keep their largest similarity."""
    key = a.astype(np.int64) * m + b
    order = np.lexsort((-s, key))
    first = order[np.r_[True, key[order][1:] != key[order][:-1]]]
    return a[first], b[first], s[first]


def _similarity_linkcomm(W, diag, at: _NodePairs, dirweight: float):
    """linkcomm's directed Tanimoto, as matrix products (see the module docstring)."""
    U = W + W.T + _diag(diag)
    Out = (W > 0).astype(np.float64)
    B = (U > 0).astype(np.float64)
    shrink = 1.0 - dirweight**2
    W2, U2 = W * W, U * U
    gram = at.product(U, U) - shrink * (at.product(W, U) + at.product(U, W.T) - 2 * at.product(W, W.T))
    # sum of a_ix^2 over common x of mixed orientation, at (i, j) and at (j, i): (X Y)_ji = (Y^T X^T)_ij
    mixed_ij = at.product(W2, B) + at.product(U2, Out.T) - 2 * at.product(W2, Out.T)
    mixed_ji = at.product(B.T, W2.T) + at.product(Out, U2.T) - 2 * at.product(Out, W2.T)
    norm = _rowsum(U2)
    return _tanimoto(at, gram, at.rows(norm) - shrink * mixed_ij, at.cols(norm) - shrink * mixed_ji)


def _power_of_two_scaled(links: LinkSet) -> LinkSet:
    """``links`` with every weight divided by the power of two nearest above the largest: with the
    ``mean`` diagonal the Tanimoto similarity is scale-free, and this keeps its products finite for
    weights near 1e160 or 1e-160 (exact: a power-of-two scale changes no mantissa, so ordinary weights
    give the same bits)."""
    top = float(np.max(links.weights)) if links.m else 0.0
    if not np.isfinite(top) or top <= 0:
        return links
    return replace(links, weights=np.ldexp(links.weights, -np.frexp(top)[1]))


def link_similarities(links: LinkSet, similarity: str = "tanimoto", diagonal: str = "mean",
                      dirweight: float = 0.5) -> LinkPairs:
    """Similarity of every pair of links sharing a node, as :class:`LinkPairs` (``a < b``).

    The Tanimoto coefficient of Ahn et al. 2010 [1]_ (Eq. 1-2 of Wang et al. 2024 [2]_) of the
    links' other endpoints, per mode as the module docstring says.

    Parameters
    ----------
    links : LinkSet
        The links (:func:`select_links`).
    similarity : {"tanimoto", "jaccard"}, default "tanimoto"
        Weighted Tanimoto, or the Jaccard index of inclusive neighbourhoods (unit weights and
        diagonal).
    diagonal : {"mean", "one"}, default "mean"
        The self-term ``d_k`` of ``Ã = W + diag(d)``: the mean weight of the node's links (Eq. 2)
        or 1 (linkcomm R).
    dirweight : float, default 0.5
        In ``directed`` and ``linkcomm`` modes, the weight of similarities through links of
        opposite orientation.

    Returns
    -------
    LinkPairs
        Every pair of links that share a node, with its similarity in (0, 1].

    Raises
    ------
    UnknownNameError
        If ``similarity`` or ``diagonal`` is unknown.

    References
    ----------
    .. [1] Ahn, Y.-Y., Bagrow, J. P. & Lehmann, S. (2010). Link communities reveal multiscale
       complexity in networks. Nature 466, 761-764.
    .. [2] Wang, Y. et al. (2024). Brain topology improved spiking neural network for efficient
       reinforcement learning of continuous control. Front. Neurosci. 18:1325062.

    Examples
    --------
    The bowtie (triangles {a, b, c} and {c, d, e}), unit weights, so the diagonal is 1: links a-b
    and a-c compare b's inclusive neighbourhood {a, b, c} with c's (all five nodes),
    3 / (3 + 5 - 3) = 0.6; links c-a and c-d compare a and d, 1 / (3 + 3 - 1) = 0.2; links a-c and
    b-c compare a and b, whose neighbourhoods are the same: 1.

    >>> import topokit
    >>> from topokit.examples import bowtie
    >>> g = bowtie()
    >>> from topokit.linkcomm import link_similarities, select_links
    >>> pairs = link_similarities(select_links(g))
    >>> pairs.a[:5], pairs.b[:5], pairs.s[:5]
    (array([0, 0, 1, 1, 1], dtype=int32), array([1, 2, 2, 3, 4], dtype=int32), array([0.6, 0.6, 1. , 0.2, 0.2]))
    """
    check_choice("similarity", similarity, SIMILARITIES)
    check_choice("diagonal convention", diagonal, DIAGONALS)
    a, b, oi, oj, opposite = _incident_pairs(links)
    if diagonal == "mean":  # scale-free: only the weights' ratios count
        links = _power_of_two_scaled(links)
    elif links.m and float(np.max(links.weights)) > np.sqrt(np.finfo(np.float64).max) / links.n_nodes:
        raise ConstraintError(f"weights up to {float(np.max(links.weights)):.3g} overflow the similarity's products; "
                              "divide the weights by a common scale (diagonal='one' adds a unit self-weight, so its "
                              "result depends on that scale; diagonal='mean' does not)")
    W, diag = _node_matrices(links, similarity, diagonal)
    at = _NodePairs(oi, oj, links.n_nodes)
    if links.mode == "undirected":
        s = _similarity_undirected(W, diag, at)
    elif links.mode == "directed":
        s = _similarity_directed(W, diag, at, opposite)
        s[opposite] *= dirweight
        twice = oi == oj  # only the two links of a reciprocal pair share both endpoints
        if twice.any():
            da, db, ds = _max_over_duplicates(a[twice], b[twice], s[twice], links.m)
            once = ~twice
            a, b, s = np.r_[a[once], da], np.r_[b[once], db], np.r_[s[once], ds]
    else:
        s = _similarity_linkcomm(W, diag, at, dirweight)
    return LinkPairs(a, b, np.clip(s, 0.0, 1.0, out=s))
