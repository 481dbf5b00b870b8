"""Geometry of the 3D connectome browser as plain arrays: no server, no browser.

World frame. Allen CCF coordinates are micrometres on the axes AP (anterior -> posterior), DV
(dorsal -> ventral) and ML (left -> right), midline at ML = 5700 um. The viewer draws them in
millimetres with x = anterior, y = left, z = dorsal, centred on the CCF volume centre:
``x = (6600 - AP) / 1000, y = (5700 - ML) / 1000, z = (4000 - DV) / 1000``. This is a rotation
of the CCF axes (determinant +1, no mirroring), so the right hemisphere (ML > 5700) has y < 0.

Edges are line segments between region centroids, each shifted sideways by ``EDGE_GAP`` to the
right of its direction (seen from above), so A -> B and B -> A lie side by side; an arrowhead sits
at the target end. Colour says what the data has: an unsigned graph (the Allen tracer data, a
user's CSV) is coloured by strength on one colour map (:data:`STRENGTH_MAP`, log scale from the
threshold to the strongest edge); a graph with real signs (a LayeredGraph) is teal / magenta,
fainter when weaker. Self-loops have no length and are not drawn. Edges weaker than the threshold
(default 0.05, as in Wang et al. 2024, Section 3.3) are hidden.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from os.path import commonprefix

import numpy as np
import pandas as pd

from topokit.errors import UnknownNameError

from atlas.connectome import regions

CENTER_UM = np.array([6600.0, 4000.0, 5700.0])  # AP, DV, ML of the CCF 2017 volume centre
BACKGROUND = (255, 255, 255)
DEFAULT_THRESHOLD = 0.05
# Wang et al. 2024, Figure 3D-F: sensory regions red, memory (hidden) blue, motor yellow.
ROLE_COLORS = {"sensory": (215, 48, 39), "memory": (49, 104, 196), "motor": (240, 190, 0),
               "other": (150, 150, 150)}
SIGN_COLORS = {1: (0, 120, 130), -1: (200, 0, 120)}  # excitatory teal, inhibitory magenta
# weak -> strong: viridis from 0.85 down to 0 (its yellow end would vanish on white)
STRENGTH_MAP = ((122, 209, 81), (34, 168, 132), (42, 120, 142), (65, 68, 135), (68, 1, 84))
FOCUS_COLORS = {"out": (230, 85, 13), "in": (33, 102, 172)}  # a selected region's out- / in-edges
DIM_COLOR = (205, 205, 212)  # every other edge while a region is selected
# Isocortex areas share near-identical Allen greens; the division colouring gives each its own.
AREA_PALETTE = ((31, 119, 180), (255, 127, 14), (44, 160, 44), (214, 39, 40), (148, 103, 189),
                (140, 86, 75), (227, 119, 194), (127, 127, 127), (188, 189, 34), (23, 190, 207),
                (174, 199, 232), (255, 187, 120), (152, 223, 138), (255, 152, 150), (197, 176, 213),
                (196, 156, 148), (247, 182, 210))
COLOR_BY = ("role", "allen", "division")
CAMERA_PRESETS = ("oblique", "dorsal", "lateral", "anterior")
HEMISPHERES = ("both", "right", "left")
BRAIN_BOX_MM = (13.2, 11.4, 8.0)  # extent of a mouse brain (x, y, z); graphs placed by hand are fitted into it
FADE_FLOOR = 0.6  # opacity of a signed edge exactly at the threshold
EDGE_GAP = 0.03  # mm each segment is shifted to the right of its direction
ARROW_BACK = 0.15  # mm from the target centroid to the arrowhead's tip (outside its sphere)


def ccf_to_world(points_um) -> np.ndarray:
    """CCF (AP, DV, ML) micrometres -> viewer world (anterior, left, dorsal) millimetres, float32."""
    p = np.asarray(points_um, dtype=np.float64)
    return np.stack([(CENTER_UM[0] - p[..., 0]) / 1000.0, (CENTER_UM[2] - p[..., 2]) / 1000.0,
                     (CENTER_UM[1] - p[..., 1]) / 1000.0], axis=-1).astype(np.float32)


def hex_to_rgb(codes) -> np.ndarray:
    """``"40A666"`` (with or without ``#``) -> ``(64, 166, 102)``, one row per code, uint8."""
    return np.array([[int(str(c).lstrip("#").zfill(6)[i:i + 2], 16) for i in (0, 2, 4)] for c in codes],
                    dtype=np.uint8).reshape(-1, 3)


def rgb_to_hex(rgb) -> str:
    return "#" + "".join(f"{int(c):02x}" for c in rgb)


def division_groups(table: pd.DataFrame) -> list[str]:
    """Per row, its major division, except Isocortex rows, which name their area: the common
    acronym prefix of the regions sharing its Allen colour (``SS`` for SSp-bfd .. SSs, ``VIS``)."""
    areas = {}
    for color, acronyms in table[table.division == "Isocortex"].groupby("color_hex").acronym:
        prefix = commonprefix(sorted(acronyms)).rstrip("-")
        areas[color] = prefix if len(acronyms) > 1 else acronyms.iloc[0]
    return [f"Isocortex {areas[c]}" if d == "Isocortex" else d for d, c in zip(table.division, table.color_hex)]


def region_colors(table: pd.DataFrame, by: str = "role") -> np.ndarray:
    """RGB per row of a region table: by ``role`` (Figure 3D-F), ``allen`` (the atlas's own
    colour) or ``division`` (the Allen colour of the major division; each isocortex area its own)."""
    return np.array([color for _, color in _legend_rows(table, by)], dtype=np.uint8).reshape(-1, 3)


def _legend_rows(table: pd.DataFrame, by: str) -> list[tuple[str, tuple[int, ...]]]:
    """(legend entry, RGB) per row of the table."""
    if by == "role":
        return [(r, ROLE_COLORS[r]) for r in table.role]
    if by == "allen":
        return [(a, tuple(c)) for a, c in zip(table.acronym, hex_to_rgb(table.color_hex))]
    if by == "division":
        group_of = _division_colors()
        return [group_of[a] for a in table.acronym]
    raise UnknownNameError("colouring", by, COLOR_BY)


@lru_cache(maxsize=1)
def _division_colors() -> dict[str, tuple[str, tuple[int, ...]]]:
    """acronym -> (division or isocortex area, RGB) for the 213 regions."""
    table = regions()
    groups = division_groups(table)
    areas = sorted({g for g in groups if g.startswith("Isocortex ")})
    color = {d: tuple(c) for d, c in zip(table.division, hex_to_rgb(table.division_color_hex).tolist())}
    color.update({a: AREA_PALETTE[k % len(AREA_PALETTE)] for k, a in enumerate(areas)})
    return {a: (g, color[g]) for a, g in zip(table.acronym, groups)}


def region_legend(table: pd.DataFrame, by: str) -> list[tuple[str, tuple[int, ...]]]:
    """The distinct (entry, RGB) pairs a colouring uses for these regions, sorted by entry."""
    return sorted(set(_legend_rows(table, by)))


def blend(color, alpha, background=BACKGROUND) -> np.ndarray:
    """``background + alpha (color - background)``: opacity drawn on an opaque background."""
    alpha = np.asarray(alpha, dtype=np.float64)[..., None]
    bg = np.asarray(background, dtype=np.float64)
    return np.rint(bg + alpha * (np.asarray(color, dtype=np.float64) - bg)).astype(np.uint8)


def srgb_to_linear(rgb) -> np.ndarray:
    """sRGB uint8 -> linear-light uint8 (the IEC 61966-2-1 transfer function). viser's line segments
    take their colours as linear and the browser converts them back to sRGB, so a colour meant to
    be seen as ``c`` is sent as ``srgb_to_linear(c)``."""
    c = np.asarray(rgb, dtype=np.float64) / 255.0
    linear = np.where(c <= 0.04045, c / 12.92, ((c + 0.055) / 1.055) ** 2.4)
    return np.rint(linear * 255.0).astype(np.uint8)


def log_position(weights, low: float, high: float) -> np.ndarray:
    """Where each weight lies in [0, 1] on a log scale from ``low`` to ``high`` (clipped)."""
    w = np.asarray(weights, dtype=np.float64)
    lo = max(low, 1e-12)
    if high <= lo:
        return np.ones_like(w)
    return np.log(np.clip(w, lo, high) / lo) / np.log(high / lo)


def colormap(t, stops=STRENGTH_MAP) -> np.ndarray:
    """RGB uint8 of positions ``t`` in [0, 1] on the piecewise-linear map through ``stops``."""
    t = np.clip(np.asarray(t, dtype=np.float64), 0.0, 1.0)
    stops = np.asarray(stops, dtype=np.float64)
    x = np.linspace(0.0, 1.0, len(stops))
    return np.rint(np.stack([np.interp(t, x, stops[:, c]) for c in range(3)], axis=-1)).astype(np.uint8)


def edge_colors(weights, signs, low: float, high: float) -> np.ndarray:
    """RGB per edge: by strength on :data:`STRENGTH_MAP` when ``signs`` is None, else the sign's hue
    faded towards the background from full colour (``high``) to ``FADE_FLOOR`` (``low``)."""
    t = log_position(weights, low, high)
    if signs is None:
        return colormap(t)
    hue = np.where((np.asarray(signs) > 0)[:, None], SIGN_COLORS[1], SIGN_COLORS[-1])
    return blend(hue, FADE_FLOOR + (1.0 - FADE_FLOOR) * t)


def side_offset(points, gap: float = EDGE_GAP) -> np.ndarray:
    """Segments ``(M, 2, 3)`` moved by ``gap`` to the right of their direction (about the world's
    up axis z; about x for vertical segments), so a reciprocal pair lies side by side."""
    p = np.asarray(points, dtype=np.float64)
    d = p[:, 1] - p[:, 0]
    side = np.cross(d, (0.0, 0.0, 1.0))
    vertical = np.linalg.norm(side, axis=1) < 1e-9 * np.maximum(np.linalg.norm(d, axis=1), 1e-30)
    side[vertical] = np.cross(d[vertical], (1.0, 0.0, 0.0))
    norm = np.linalg.norm(side, axis=1, keepdims=True)
    side = np.divide(side, norm, out=np.zeros_like(side), where=norm > 0)
    return (p + gap * side[:, None, :]).astype(np.float32)


def arrow_poses(points, back: float = ARROW_BACK) -> tuple[np.ndarray, np.ndarray]:
    """Positions ``(M, 3)`` and orientations ``(M, 4)`` (wxyz taking +z to the segment's direction)
    of arrowheads whose tip is ``back`` mm before each segment's end."""
    p = np.asarray(points, dtype=np.float64)
    d = p[:, 1] - p[:, 0]
    length = np.linalg.norm(d, axis=1, keepdims=True)
    u = np.divide(d, length, out=np.tile([0.0, 0.0, 1.0], (len(d), 1)), where=length > 0)
    tip = p[:, 1] - np.minimum(back, 0.5 * length) * u
    # the half-way quaternion between +z and u; u = -z turns about x
    w, xyz = 1.0 + u[:, 2], np.stack([-u[:, 1], u[:, 0], np.zeros(len(u))], axis=1)
    opposite = w < 1e-9
    w[opposite], xyz[opposite] = 0.0, (1.0, 0.0, 0.0)
    q = np.concatenate([w[:, None], xyz], axis=1)
    return tip.astype(np.float32), (q / np.linalg.norm(q, axis=1, keepdims=True)).astype(np.float32)


@dataclass(frozen=True)
class EdgeGeometry:
    """Line segments for ``add_line_segments``: ``points`` (M, 2, 3) float32, ``colors`` (M, 3)
    uint8 (one per segment), and ``edge_index`` (M,): which of the view's edges each segment draws."""

    points: np.ndarray
    colors: np.ndarray
    edge_index: np.ndarray

    @property
    def n_segments(self) -> int:
        return len(self.edge_index)

    @property
    def segment_colors(self) -> np.ndarray:
        """``(M, 2, 3)``: both ends of a segment in its colour."""
        return np.repeat(self.colors[:, None, :], 2, axis=1)


def drawable(sources, targets, weights, threshold: float) -> np.ndarray:
    """Mask of the edges drawn at ``threshold``: ``weight >= threshold`` and distinct endpoints."""
    return (np.asarray(weights) >= threshold) & (np.asarray(sources) != np.asarray(targets))


def edge_geometry(positions, sources, targets, weights, signs=None, threshold: float = DEFAULT_THRESHOLD,
                  *, only=None) -> EdgeGeometry:
    """Segments of the edges with ``weight >= threshold`` and distinct endpoints, shifted side by
    side and coloured by :func:`edge_colors` (see the module docstring); ``only``: a boolean mask
    restricting the edges further (e.g. those of one selected region)."""
    positions = np.asarray(positions, dtype=np.float32)
    src, dst = np.asarray(sources, dtype=np.int64), np.asarray(targets, dtype=np.int64)
    w = np.asarray(weights, dtype=np.float64)
    keep = drawable(src, dst, w, threshold)
    if only is not None:
        keep &= np.asarray(only, dtype=bool)
    idx = np.flatnonzero(keep)
    points = side_offset(np.stack([positions[src[idx]], positions[dst[idx]]], axis=1).reshape(-1, 2, 3))
    low = threshold if threshold > 0 else w.min(initial=1.0)
    colors = edge_colors(w[idx], None if signs is None else np.asarray(signs)[idx], low,
                         w[src != dst].max(initial=0.0))
    return EdgeGeometry(points, colors.reshape(-1, 3), idx)


def shown_regions(nodes, sides, hidden=(), hemisphere: str = "both") -> np.ndarray:
    """Mask of the regions drawn: not in ``hidden`` and, unless ``hemisphere`` is ``both``, on
    that side (``sides[k]`` is ``right``, ``left`` or empty for a node placed by hand, always drawn).

    Parameters
    ----------
    nodes : sequence of str
        Node names of the view.
    sides : sequence of str
        Hemisphere of each node.
    hidden : collection of str
        Nodes the user hid.
    hemisphere : {"both", "right", "left"}
        Which hemisphere to draw.

    Returns
    -------
    numpy.ndarray
        Boolean mask, one entry per node.

    Examples
    --------
    >>> shown_regions(["MOp", "MOp_L", "CP"], ["right", "left", "right"], hidden={"CP"}, hemisphere="right")
    array([ True, False, False])
    """
    if hemisphere not in HEMISPHERES:
        raise UnknownNameError("hemisphere", hemisphere, HEMISPHERES)
    hidden = set(hidden)
    sides = np.asarray(sides, dtype=object)
    keep = np.array([n not in hidden for n in nodes], dtype=bool)
    if hemisphere != "both":
        keep &= (sides == hemisphere) | (sides == "")
    return keep


def fit_positions(positions) -> np.ndarray:
    """Node positions of any unit moved and scaled (one factor for all axes) so that their bounding
    box is centred at the origin and fits :data:`BRAIN_BOX_MM`: the viewer's spheres, arrowheads and
    side offsets are sized for a mouse brain in millimetres.

    Parameters
    ----------
    positions : array_like, shape (n, 3)
        Finite coordinates, one row per node.

    Returns
    -------
    numpy.ndarray
        ``(n, 3)`` float32 world coordinates.

    Examples
    --------
    >>> fit_positions([[0, 0, 0], [2, 0, 0], [1, 1, 0]]).astype(float).round(2).tolist()
    [[-6.6, -3.3, 0.0], [6.6, -3.3, 0.0], [0.0, 3.3, 0.0]]
    """
    p = np.asarray(positions, dtype=np.float64)
    low, high = p.min(axis=0), p.max(axis=0)
    extent = high - low
    box = np.asarray(BRAIN_BOX_MM)
    ratios = np.divide(box, extent, out=np.full(3, np.inf), where=extent > 0)
    scale = ratios.min() if np.isfinite(ratios).any() else 1.0
    return ((p - (low + high) / 2) * scale).astype(np.float32)


def threshold_range(weights) -> tuple[float, float]:
    """``(weakest, strongest)`` of the positive weights, the threshold slider's span (log scale:
    the connectome's strengths span six decades), ``(1e-3, 1)`` when there are none."""
    w = np.asarray(weights, dtype=np.float64)
    w = w[w > 0]
    return (float(w.min()), float(w.max())) if len(w) else (1e-3, 1.0)


READABLE_EDGES = 500  # the whole connectome opens with about this many edges, not a hairball of 4,000


def readable_threshold(sources, targets, weights, n_edges: int = READABLE_EDGES) -> float:
    """The threshold that draws the ``n_edges`` strongest edges (self-loops aside; ties may add a few),
    or :data:`DEFAULT_THRESHOLD` when the paper's threshold already draws no more than that."""
    w = np.asarray(weights, dtype=np.float64)[np.asarray(sources) != np.asarray(targets)]
    if int((w >= DEFAULT_THRESHOLD).sum()) <= n_edges:
        return DEFAULT_THRESHOLD
    return float(np.sort(w)[::-1][n_edges - 1])


def pick_region(ray_origin, ray_direction, centers, radius: float) -> int | None:
    """Index of the first sphere (``centers``, common ``radius``) the ray hits, or None."""
    o = np.asarray(ray_origin, dtype=np.float64)
    d = np.asarray(ray_direction, dtype=np.float64)
    d = d / np.linalg.norm(d)
    c = np.asarray(centers, dtype=np.float64) - o
    t = c @ d
    miss = np.linalg.norm(c - t[:, None] * d, axis=1) > radius
    t = np.where(miss | (t < 0), np.inf, t)
    return None if not np.isfinite(t).any() else int(np.argmin(t))


def pick_triangle(ray_origin, ray_direction, triangles) -> int | None:
    """Index of the first triangle ``(T, 3, 3)`` the ray hits (Moller-Trumbore), or None."""
    tri = np.asarray(triangles, dtype=np.float64)
    o, d = np.asarray(ray_origin, dtype=np.float64), np.asarray(ray_direction, dtype=np.float64)
    e1, e2 = tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]
    p = np.cross(d, e2)
    det = np.einsum("ij,ij->i", e1, p)
    ok = np.abs(det) > 1e-12
    inv = np.divide(1.0, det, out=np.zeros_like(det), where=ok)
    s = o - tri[:, 0]
    u = np.einsum("ij,ij->i", s, p) * inv
    q = np.cross(s, e1)
    v = (q @ d) * inv
    t = np.einsum("ij,ij->i", e2, q) * inv
    hit = ok & (u >= 0) & (v >= 0) & (u + v <= 1) & (t > 0)
    return int(np.argmin(np.where(hit, t, np.inf))) if hit.any() else None


def camera_pose(preset: str, points=None, *, fov: float = np.deg2rad(45.0), aspect: float = 1.6,
                panel: float = 0.0):
    """``(position, look_at, up)`` of a camera preset in world coordinates (see module docstring):
    ``dorsal`` looks down with anterior at the top, ``lateral`` at the right hemisphere, ``anterior``
    back from in front of the olfactory bulbs, ``oblique`` from front-right-above. The camera stands
    back far enough that ``points`` (default: the corners of a 13.2 x 11.4 x 8 mm box, a mouse brain,
    at the origin) fit the screen at vertical ``fov`` and width/height ``aspect``, centred in the
    area left of a control panel covering the right ``panel`` share of the width."""
    directions = {"dorsal": ((0, 0, 1), (1, 0, 0)), "lateral": ((0, -1, 0), (0, 0, 1)),
                  "anterior": ((1, 0, 0), (0, 0, 1)), "oblique": ((0.45, -0.75, 0.5), (0, 0, 1))}
    if preset not in directions:
        raise UnknownNameError("camera preset", preset, CAMERA_PRESETS)
    direction, up = (np.asarray(v, dtype=np.float64) for v in directions[preset])
    direction /= np.linalg.norm(direction)
    right = np.cross(-direction, up)  # screen right for a camera looking along -direction
    right /= np.linalg.norm(right)
    up = np.cross(right, -direction)
    if points is None:
        points = np.array(np.meshgrid(*[(-h, h) for h in (6.6, 5.7, 4.0)])).reshape(3, -1).T
    p = np.asarray(points, dtype=np.float64)
    center = (p.min(axis=0) + p.max(axis=0)) / 2
    p = p - center
    tan_v = np.tan(fov / 2)
    tan_h = tan_v * aspect * (1.0 - panel)
    # each point needs distance >= its depth towards the camera + its offset / tan(half angle); across,
    # the offset from the free area's centre, which the look-at shift below moves with depth
    depth = p @ direction
    across = np.abs(p @ right - panel * tan_v * aspect * depth)
    distance = 1.1 * (depth + np.maximum(np.abs(p @ up) / tan_v, across / tan_h)).max()
    # look right of the centre, so the points sit in the middle of the area left of the panel
    look_at = center + right * panel * distance * tan_v * aspect
    return look_at + distance * direction, look_at, up


def search_regions(query: str, table: pd.DataFrame, limit: int = 10) -> list[str]:
    """Acronyms matching ``query``: the exact acronym first (any case), then acronyms starting
    with it, then acronyms or full names containing it; case-insensitive, at most ``limit``."""
    q = query.strip().lower()
    if not q:
        return []
    acr = [str(a) for a in table.acronym]
    names = [str(n).lower() for n in table.name]
    exact = [a for a in acr if a.lower() == q]
    prefix = [a for a in acr if a.lower().startswith(q) and a not in exact]
    contains = [a for a, n in zip(acr, names) if (q in a.lower() or q in n) and a not in exact + prefix]
    return (exact + prefix + contains)[:limit]
