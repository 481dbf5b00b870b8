"""Small hand-made graphs for examples and experiments: each function builds a fresh one.

The docstring examples of topokit and snn start from these instead of writing the same adjacency
matrix again, so each graph is defined (and its structure described) once, here.
"""

from __future__ import annotations

from topokit.convert import from_numpy
from topokit.graph import Graph
from topokit.layered import LayeredGraph


def bowtie() -> Graph:
    """The bowtie: two undirected triangles {a, b, c} and {c, d, e} sharing node c, unit weights.

    Link communities split it into its two triangles, each a clique (partition density 1 at
    height 0.4); node c belongs to both.

    Returns
    -------
    Graph
        5 nodes ``a`` .. ``e``, 6 undirected edges, named ``"bowtie"``.

    See Also
    --------
    two_triangles : The same two triangles, directed and with roles.

    Examples
    --------
    >>> from topokit.examples import bowtie
    >>> g = bowtie()
    >>> g
    Graph('bowtie', 5 nodes, 6 edges, undirected)
    >>> sources, targets, weights = g.edges()  # each undirected edge once
    >>> [g.nodes[s] + g.nodes[t] for s, t in zip(sources, targets)]
    ['ab', 'ac', 'bc', 'cd', 'ce', 'de']
    """
    matrix = [[0] * 5 for _ in range(5)]
    for i, j in [(0, 1), (0, 2), (1, 2), (2, 3), (2, 4), (3, 4)]:
        matrix[i][j] = matrix[j][i] = 1
    return from_numpy(matrix, tuple("abcde"), directed=False, name="bowtie")


def two_triangles() -> Graph:
    """Two directed triangles a -> b -> c, a -> c and c -> d -> e, c -> e sharing node c, with roles.

    Roles sensory, memory, motor, memory, sensory (a .. e), so each triangle has one region of each
    role: the smallest graph on which :func:`topokit.select` finds candidates.

    Returns
    -------
    Graph
        5 nodes ``a`` .. ``e``, 6 directed edges of weight 1, with roles.

    See Also
    --------
    bowtie : The same two triangles, undirected and without roles.

    Examples
    --------
    >>> from topokit.examples import two_triangles
    >>> g = two_triangles()
    >>> g
    Graph(5 nodes, 6 edges, directed)
    >>> sources, targets, weights = g.edges()
    >>> [g.nodes[s] + g.nodes[t] for s, t in zip(sources, targets)]
    ['ab', 'ac', 'bc', 'cd', 'ce', 'de']
    >>> g.roles
    ('sensory', 'memory', 'motor', 'memory', 'sensory')
    """
    matrix = [[0] * 5 for _ in range(5)]
    for i, j in [(0, 1), (1, 2), (0, 2), (2, 3), (3, 4), (2, 4)]:
        matrix[i][j] = 1
    return from_numpy(matrix, tuple("abcde"), ("sensory", "memory", "motor", "memory", "sensory"))


def feed_forward_loop() -> Graph:
    """The feed-forward loop on 3 nodes: 0 -> 1, 0 -> 2, 1 -> 2 (motif 5, triad 030T).

    Returns
    -------
    Graph
        3 nodes ``0``, ``1``, ``2``, 3 directed edges of weight 1, named ``"ffl"``.

    See Also
    --------
    three_cycle : The other connected triad with 3 edges, a cycle.

    Examples
    --------
    >>> import topokit
    >>> from topokit.examples import feed_forward_loop
    >>> topokit.to_numpy(feed_forward_loop())
    array([[0., 1., 1.],
           [0., 0., 1.],
           [0., 0., 0.]])
    """
    return from_numpy([[0, 1, 1], [0, 0, 1], [0, 0, 0]], name="ffl")


def three_cycle() -> Graph:
    """The directed 3-cycle: 0 -> 1 -> 2 -> 0 (motif 9, triad 030C).

    Returns
    -------
    Graph
        3 nodes ``0``, ``1``, ``2``, 3 directed edges of weight 1, named ``"cycle"``.

    See Also
    --------
    feed_forward_loop : The other connected triad with 3 edges.

    Examples
    --------
    >>> import topokit
    >>> from topokit.examples import three_cycle
    >>> topokit.to_numpy(three_cycle())
    array([[0., 1., 0.],
           [0., 0., 1.],
           [1., 0., 0.]])
    """
    return from_numpy([[0, 1, 0], [0, 0, 1], [1, 0, 0]], name="cycle")


def tiny_layered() -> LayeredGraph:
    """The smallest layered network: a (input) -> b (hidden) -> c (motor), one excitatory and one
    inhibitory synapse.

    Returns
    -------
    LayeredGraph
        3 nodes, edges a -> b (weight 0.5, excitatory) and b -> c (weight 1.0, inhibitory), named
        ``"tiny"``.

    See Also
    --------
    small_layered : Two inputs and a recurrent hidden pair.

    Examples
    --------
    >>> from topokit.examples import tiny_layered
    >>> tiny_layered()
    LayeredGraph('tiny', 1 input / 1 hidden / 1 motor, 2 edges, 1 exc / 1 inh)
    """
    return LayeredGraph(("a", "b", "c"), ("input", "hidden", "motor"), [0, 1], [1, 2], [0.5, 1.0], [1, -1],
                        name="tiny")


def small_layered() -> LayeredGraph:
    """A small spiking-network topology: two inputs a, b each drive one of two hidden neurons c, d,
    which inhibit each other and both excite the motor neuron e.

    Returns
    -------
    LayeredGraph
        5 nodes (2 input, 2 hidden, 1 motor), 6 edges (4 excitatory, 2 inhibitory), named ``"small"``.

    See Also
    --------
    tiny_layered : Three nodes in a chain.

    Examples
    --------
    >>> from topokit.examples import small_layered
    >>> net = small_layered()
    >>> net
    LayeredGraph('small', 2 input / 2 hidden / 1 motor, 6 edges, 4 exc / 2 inh)
    >>> net.to_frame()[["source", "target", "weight", "sign"]]
      source target  weight  sign
    0      a      c     1.0     1
    1      b      d     1.0     1
    2      c      d     0.5    -1
    3      d      c     0.5    -1
    4      c      e     2.0     1
    5      d      e     1.0     1
    """
    return LayeredGraph(("a", "b", "c", "d", "e"), ("input", "input", "hidden", "hidden", "motor"),
                        [0, 1, 2, 3, 2, 3], [2, 3, 3, 2, 4, 4], [1.0, 1.0, 0.5, 0.5, 2.0, 1.0], [1, 1, -1, -1, 1, 1],
                        name="small")
