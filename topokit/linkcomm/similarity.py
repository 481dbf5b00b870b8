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

Everything is vectorised: pairs are enumerated node by node (sum over nodes of C(k, 2)) and the dot
products come from node-level sparse matrix products (scipy's own loops, summing in index order: no
BLAS, so the thread count cannot change a bit), gathered from a dense copy for small graphs; no
m x m matrix is ever built.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
import scipy.sparse as sp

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


def _incident_pairs(links: LinkSet):
    """All (link, link) pairs meeting at a node: link ids, their other endpoints and orientations."""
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
    starts = np.flatnonzero(np.r_[True, node[1:] != node[:-1]])
    sizes = np.diff(np.r_[starts, len(node)])
    rank = np.arange(len(node)) - np.repeat(starts, sizes)
    count = np.repeat(sizes, sizes) - rank - 1
    p = np.repeat(np.arange(len(node)), count)
    q = p + (np.arange(len(p)) - np.repeat(np.cumsum(count) - count, count) + 1)
    return link[p], link[q], other[p], other[q], role[p], role[q]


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


def _lookup(matrix, i: np.ndarray, j: np.ndarray) -> np.ndarray:
    """``matrix[i, j]`` of a sparse matrix for index arrays, without densifying."""
    csr = sp.csr_array(matrix)
    csr.sum_duplicates()
    csr.sort_indices()
    n = csr.shape[1]
    keys = np.repeat(np.arange(csr.shape[0], dtype=np.int64), np.diff(csr.indptr)) * n + csr.indices
    query = i.astype(np.int64) * n + j
    if not len(keys):
        return np.zeros(len(query))
    order = np.argsort(query, kind="stable")  # sorted queries search ~7x faster (cache locality)
    pos = np.empty(len(query), np.int64)
    pos[order] = np.searchsorted(keys, query[order])
    np.minimum(pos, len(keys) - 1, out=pos)
    return np.where(keys[pos] == query, csr.data[pos], 0.0)


def _rowsum(x) -> np.ndarray:
    return np.asarray(x.sum(axis=1)).ravel()


def _tanimoto_at(gram, norm: np.ndarray, i: np.ndarray, j: np.ndarray, shrink=None) -> np.ndarray:
    """T_ij = gram_ij / (n_i + n_j - gram_ij) at the pairs (i, j), n_i = norm_i - shrink_ij.

    Up to ``DENSE_NODE_LIMIT`` nodes: the whole n x n coefficient matrix, then one gather; above:
    lookups in the sparse matrices."""
    if len(norm) <= DENSE_NODE_LIMIT:
        gram = gram.toarray()
        n_i = norm[:, None] - (0.0 if shrink is None else shrink.toarray())
        with np.errstate(divide="ignore", invalid="ignore"):  # nodes without links are never gathered
            return (gram / (n_i + n_i.T - gram))[i, j]
    dot = _lookup(gram, i, j)
    n_i, n_j = norm[i], norm[j]
    if shrink is not None:
        n_i, n_j = n_i - _lookup(shrink, i, j), n_j - _lookup(shrink, j, i)
    return dot / (n_i + n_j - dot)


def _similarity_undirected(W, diag, oi, oj):
    U = W + W.T + _diag(diag)
    return _tanimoto_at(U @ U, _rowsum(U * U), oi, oj)


def _similarity_directed(W, diag, oi, oj, opposite):
    A = W + _diag(diag)
    sq = A * A
    norm = _rowsum(sq) + _rowsum(sq.T)
    s = np.empty(len(oi))
    same = ~opposite
    s[same] = _tanimoto_at(A @ A.T + A.T @ A, norm, oi[same], oj[same])
    chain = A @ A  # (A A)_ij = out_i . in_j: a chain i -> k -> j
    s[opposite] = _tanimoto_at(chain + chain.T, norm, oi[opposite], oj[opposite])
    return s


def _max_over_duplicates(a, b, s, m):
    """Pairs listed more than once (reciprocal links meet twice) keep their largest similarity."""
    key = a.astype(np.int64) * m + b
    order = np.lexsort((-s, key))
    first = order[np.r_[True, key[order][1:] != key[order][:-1]]]
    return a[first], b[first], s[first]


def _similarity_linkcomm(W, diag, oi, oj, dirweight: float):
    """linkcomm's directed Tanimoto, as matrix products (see the module docstring)."""
    U = W + W.T + _diag(diag)
    Out = (W > 0).astype(np.float64)
    B = (U > 0).astype(np.float64)
    shrink = 1.0 - dirweight**2
    W2, U2 = W * W, U * U
    gram = U @ U - shrink * (W @ U + U @ W.T - 2 * (W @ W.T))
    mixed = W2 @ B + U2 @ Out.T - 2 * (W2 @ Out.T)  # sum of a_ix^2 over common x of mixed orientation
    return _tanimoto_at(gram, _rowsum(U2), oi, oj, shrink * mixed)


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
    a, b, oi, oj, ra, rb = _incident_pairs(links)
    if diagonal == "mean":  # scale-free: only the weights' ratios count
        links = _power_of_two_scaled(links)
    elif links.m and float(np.max(links.weights)) > np.sqrt(np.finfo(np.float64).max) / links.n_nodes:
        raise ConstraintError(f"weights up to {float(np.max(links.weights)):.3g} overflow the similarity's products; "
                              "divide the weights by a common scale (diagonal='one' adds a unit self-weight, so its "
                              "result depends on that scale; diagonal='mean' does not)")
    W, diag = _node_matrices(links, similarity, diagonal)
    if links.mode == "undirected":
        s = _similarity_undirected(W, diag, oi, oj)
    elif links.mode == "directed":
        opposite = (ra != rb) & (ra != _LOOP) & (rb != _LOOP)
        s = _similarity_directed(W, diag, oi, oj, opposite)
        s = np.where(opposite, dirweight * s, s)
        twice = oi == oj  # only the two links of a reciprocal pair share both endpoints
        if twice.any():
            da, db, ds = _max_over_duplicates(a[twice], b[twice], s[twice], links.m)
            a, b, s = np.r_[a[~twice], da], np.r_[b[~twice], db], np.r_[s[~twice], ds]
    else:
        s = _similarity_linkcomm(W, diag, oi, oj, dirweight)
    return LinkPairs(a, b, np.clip(s, 0.0, 1.0))
