"""Small hand-made layered graphs several test files train or race (plain functions, so that a
script run in a subprocess can build the same graph: ``from tests.support.graphs import ...``)."""

from __future__ import annotations

from topokit import LayeredGraph

SIX_LAYERS = ("input", "input", "hidden", "hidden", "motor", "motor")


def small_layered(name: str = "small") -> LayeredGraph:
    """4 nodes, 4 edges: a, b (input) -> c (hidden) -> d (motor), and a -> d; b -> c inhibitory."""
    return LayeredGraph(("a", "b", "c", "d"), ("input", "input", "hidden", "motor"), [0, 1, 2, 0], [2, 2, 3, 3],
                        [1.0, 0.5, 2.0, 0.3], [1, -1, 1, 1], name=name)


def two_path_layered(name: str = "small", weight: float = 1.0, layers: tuple[str, ...] = SIX_LAYERS) -> LayeredGraph:
    """6 nodes, 5 edges: a -> c -> e, b -> d -> f and c -> f (``weight`` on a -> c; b -> d and c -> f
    inhibitory); ``layers`` default to 2 input, 2 hidden, 2 motor."""
    return LayeredGraph(tuple("abcdef"), layers, [0, 1, 2, 3, 2], [2, 3, 4, 5, 5], [weight, 0.5, 2.0, 0.3, 1.0],
                        [1, -1, 1, 1, -1], name=name)
