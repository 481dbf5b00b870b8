"""The browser's scene: draws a :class:`~atlas.viewer.views.View` into a viser server or one client.

A :class:`Viewer` draws on a whole server (every tab sees it: scripts, screenshots) or on one
client (``Viewer(server, client)``: one browser tab with its own scene, selection and camera, as
``topokit view`` does for every tab). A view costs a handful of scene nodes whatever its size: a
hemisphere light (no environment map: cheaper to draw in software WebGL), the brain outline, one batched mesh of centroid spheres, one merged mesh of every region with vertex
colours (fewer faces for views of more than :data:`DETAIL_REGIONS` regions), one line-segments
object of the edges and one batched mesh of their arrowheads; a selection adds its own edges and
arrowheads, a community its greyed connectome, a view of up to :data:`DETAIL_REGIONS` regions a
label per region. Hidden regions (one by one, or a whole hemisphere) and their edges are left out
of every one of them. A graph placed by hand (:func:`atlas.viewer.views.positioned`) has no outline
and no meshes.
"""

from __future__ import annotations

import json
import struct
import threading
import time
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from topokit.errors import ConstraintError, UnknownNameError, named
from topokit.validation import check_choice

from atlas import meshes
from atlas.viewer import scene
from atlas.viewer.server import LOOPBACK, start_server, stop_server, url_of
from atlas.viewer.views import View, check_threshold, layout, placement

SPHERE_RADIUS_MM = 0.12
FOV = np.deg2rad(45.0)
MAX_LISTED = 20  # link communities listed in the region panel
TOP_LISTED = 5  # strongest targets and sources listed in the region panel
DETAIL_REGIONS = 60  # views up to this size get a label per region and full-detail meshes
COARSE_KEEP = 0.25  # share of faces a region mesh keeps in larger views
EDGE_PX, SELECTED_EDGE_PX, CONTEXT_EDGE_PX = 2.0, 3.5, 1.0
ARROW_LENGTH, ARROW_RADIUS = 0.16, 0.055  # mm
PANEL_PX = 320  # width of viser's control panel; camera presets frame the brain left of it
# The outline draws only its far side (faces turned inwards): a translucent mesh can write depth in three.js,
# so its near faces would hide the region meshes behind them.
OUTLINE_COLOR, OUTLINE_OPACITY, REGION_OPACITY = (150, 150, 160), 0.12, 0.45
LIGHT_GROUND, LIGHT_INTENSITY = (180, 180, 190), 2.5  # the hemisphere light that replaces the environment map
# the region meshes' shading, baked into their vertex colours: brightness from BAKED_FLOOR (facing away
# from the light) to 1 (facing it), the light from above, in front and to the right
BAKED_LIGHT, BAKED_FLOOR = np.array([0.3, -0.4, 1.0]) / np.linalg.norm([0.3, -0.4, 1.0]), 0.55


def check_options(threshold: float, color_by: str | None, camera: str) -> None:
    """Raise on a bad threshold, colouring (None: each view's default) or camera preset (before any server is started)."""
    check_threshold(threshold)
    if color_by is not None:
        check_choice("colouring", color_by, scene.COLOR_BY)
    check_choice("camera preset", camera, scene.CAMERA_PRESETS)


@lru_cache(maxsize=1024)
def _world_mesh(acronym: str | None, hemisphere: str = "right", coarse: bool = False) -> tuple[np.ndarray, np.ndarray]:
    mesh = meshes.brain_outline() if acronym is None else meshes.region_mesh(acronym, hemisphere=hemisphere)
    if coarse and len(mesh.faces) > 400:
        mesh = mesh.simplify_quadric_decimation(percent=1.0 - COARSE_KEEP)
    return scene.ccf_to_world(mesh.vertices), np.asarray(mesh.faces, dtype=np.uint32)


@lru_cache(maxsize=1)
def _sphere() -> tuple[np.ndarray, np.ndarray]:
    import trimesh  # imported on first use (about 1 s): the server starts and prints its URL first

    ico = trimesh.creation.icosphere(subdivisions=1, radius=SPHERE_RADIUS_MM)  # 80 faces
    return ico.vertices.astype(np.float32), ico.faces.astype(np.uint32)


@lru_cache(maxsize=1)
def _cone() -> tuple[np.ndarray, np.ndarray]:
    """An arrowhead along +z with its tip at the origin."""
    import trimesh

    cone = trimesh.creation.cone(radius=ARROW_RADIUS, height=ARROW_LENGTH, sections=6)  # 12 faces
    return (cone.vertices - (0, 0, ARROW_LENGTH)).astype(np.float32), cone.faces.astype(np.uint32)


def prepare(view: View) -> None:
    """Build ahead what a tab's first :meth:`Viewer.show` of ``view`` needs (trimesh, the outline, the
    spheres and arrowheads, the region meshes at the view's detail): ``topokit view`` does it in the
    background while the first page loads, so the tab does not wait for it."""
    _outline_glb(), _sphere(), _cone()
    if view.allen:
        RegionMeshes.of(layout(view)[0], coarse=view.n_nodes > DETAIL_REGIONS)


@dataclass(frozen=True)
class RegionMeshes:
    """The regions of a view as one mesh: ``vertices``, ``faces`` and ``face_region`` (the row of
    the region table each face belongs to)."""

    vertices: np.ndarray
    faces: np.ndarray
    face_region: np.ndarray

    @classmethod
    def of(cls, places, coarse: bool) -> RegionMeshes:
        parts = [_world_mesh(a, side, coarse) for a, side in zip(places.acronym, places.hemisphere)]
        offsets = np.cumsum([0] + [len(v) for v, _ in parts])
        return cls(np.concatenate([v for v, _ in parts]), np.concatenate([f + o for (_, f), o in zip(parts, offsets)]),
                   np.repeat(np.arange(len(parts)), [len(f) for _, f in parts]))

    def shown_faces(self, shown=None) -> np.ndarray:
        """Indices of the faces of the regions marked in ``shown`` (a mask over regions; None: all)."""
        return np.arange(len(self.faces)) if shown is None else np.flatnonzero(np.asarray(shown)[self.face_region])

    def glb(self, colors, opacity: float = REGION_OPACITY, shown=None) -> bytes:
        """Binary glTF of the mesh (the regions marked in ``shown`` only), region ``k`` in ``colors[k]``
        (sRGB; glTF vertex colours are linear, so they are sent converted), translucent (alpha blending).

        Unlit, with the shading baked into the vertex colours (a fixed light from above,
        :data:`BAKED_LIGHT`): lit in the browser, the meshes cost about 40% of a software-WebGL frame
        of the whole connectome (Chromium's CPU time per screenshot at 1280 x 800)."""
        import trimesh

        keep = self.shown_faces(shown)
        faces, face_region = self.faces[keep], self.face_region[keep]
        mesh = trimesh.Trimesh(self.vertices, faces, process=False)
        region = np.zeros(len(self.vertices), dtype=np.int64)
        region[faces.ravel()] = np.repeat(face_region, 3)
        light = BAKED_FLOOR + (1.0 - BAKED_FLOOR) * (0.5 + 0.5 * mesh.vertex_normals @ BAKED_LIGHT)
        linear = scene.srgb_to_linear(colors).astype(np.float64)[region] * light[:, None]
        mesh.visual.vertex_colors = np.column_stack([np.rint(linear), np.full(len(linear), 255)]).astype(np.uint8)
        mesh.remove_unreferenced_vertices()
        return _with_material(mesh.export(file_type="glb"), opacity, unlit=True)

    def pick(self, ray_origin, ray_direction, shown=None) -> int | None:
        """Row of the region (of those marked in ``shown``) whose face the ray hits first, or None."""
        keep = self.shown_faces(shown)
        face = scene.pick_triangle(ray_origin, ray_direction, self.vertices[self.faces[keep]])
        return None if face is None else int(self.face_region[keep[face]])


@lru_cache(maxsize=1)
def _outline_glb() -> bytes:
    """The brain outline's far side as an unlit GLB: its faces turned inwards, one translucent grey.
    Unlit because it covers most of the screen: lit, it cost about 40% of a frame of the whole
    connectome in software WebGL (Chromium's CPU time per screenshot at 1280 x 800)."""
    import trimesh

    vertices, faces = _world_mesh(None)
    glb = trimesh.Trimesh(vertices, faces[:, ::-1], process=False).export(file_type="glb")
    return _with_material(glb, OUTLINE_OPACITY, color=scene.srgb_to_linear(OUTLINE_COLOR) / 255.0, unlit=True)


def _with_material(glb: bytes, opacity: float, color=(1.0, 1.0, 1.0), unlit: bool = False) -> bytes:
    """The GLB with one blended material (vertex colours, if any, times ``color`` and ``opacity``;
    ``unlit``: KHR_materials_unlit, no lighting) on every primitive."""
    length = struct.unpack_from("<I", glb, 12)[0]
    doc = json.loads(glb[20:20 + length])
    doc["materials"] = [{"pbrMetallicRoughness": {"baseColorFactor": [*map(float, color), opacity], "metallicFactor": 0.0,
                                                  "roughnessFactor": 0.8}, "alphaMode": "BLEND",
                         **({"extensions": {"KHR_materials_unlit": {}}} if unlit else {})}]
    if unlit:
        doc["extensionsUsed"] = ["KHR_materials_unlit"]
    for mesh in doc["meshes"]:
        for primitive in mesh["primitives"]:
            primitive["material"] = 0
    text = json.dumps(doc, separators=(",", ":")).encode()
    text += b" " * (-len(text) % 4)
    rest = glb[20 + length:]
    header = struct.pack("<4sII", b"glTF", 2, 12 + 8 + len(text) + len(rest))
    return header + struct.pack("<I4s", len(text), b"JSON") + text + rest


@dataclass(frozen=True)
class RegionInfo:
    """What the info panel shows about one clicked or searched region of the current view.

    Made by :meth:`Viewer.select`; the strengths and edge counts are over the view's drawn edges
    (:meth:`atlas.viewer.views.View.strengths`), whatever the threshold.

    Parameters
    ----------
    node : str
        The region's node name in the view (an Allen acronym, ``X_L`` for the left hemisphere).
    name : str
        The region's full Allen name (e.g. ``"Primary motor area"``).
    division : str
        Its major brain division (e.g. ``"Isocortex"``); ``""`` for a graph placed by hand.
    role : str
        Its role in the view: ``"sensory"``, ``"memory"``, ``"motor"`` (a LayeredGraph's input,
        hidden and motor layers), else the Graph's own role of the node (the atlas role where the
        Graph has none; ``"other"`` for a graph placed by hand without roles).
    in_strength, out_strength : float
        Sums of the weights of its incoming / outgoing edges.
    n_in, n_out : int
        Numbers of its incoming / outgoing edges.
    clusters : tuple of int
        The (1-based) link communities that contain it, where known; empty otherwise.
    top_targets, top_sources : tuple of (str, float), optional
        Its strongest targets / sources, strongest first (at most :data:`TOP_LISTED`); default none.

    Examples
    --------
    >>> info = RegionInfo("MOp", "Primary motor area", "Isocortex", "motor", 4.96, 0.855, 18, 27, (3, 7),
    ...                   top_targets=(("MOs", 0.288),))
    >>> info.n_in + info.n_out, info.top_targets[0][0]
    (45, 'MOs')
    """

    node: str
    name: str
    division: str
    role: str
    in_strength: float
    out_strength: float
    n_in: int
    n_out: int
    clusters: tuple[int, ...]
    top_targets: tuple[tuple[str, float], ...] = ()
    top_sources: tuple[tuple[str, float], ...] = ()

    def to_markdown(self) -> str:
        """The panel's text: name, division and role, strengths, top targets and sources, link communities.

        Returns
        -------
        str
            Markdown, one fact per line (lines end in two spaces, markdown's line break); at most
            :data:`MAX_LISTED` link communities are listed, then their number in all.
        """
        clusters = ", ".join(map(str, self.clusters[:MAX_LISTED])) or "none"
        if len(self.clusters) > MAX_LISTED:
            clusters += f", ... ({len(self.clusters)} in all)"

        def listed(pairs):
            return ", ".join(f"{n} {w:.3g}" for n, w in pairs) or "none"

        return (f"**{self.node}**: {self.name}  \n division {self.division}, role {self.role}  \n"
                f"in-strength {self.in_strength:.3g} ({self.n_in} edges), "
                f"out-strength {self.out_strength:.3g} ({self.n_out} edges)  \n"
                f"top targets: {listed(self.top_targets)}  \ntop sources: {listed(self.top_sources)}  \n"
                f"link communities: {clusters}")


def _top(nodes, others, weights, k: int = TOP_LISTED) -> tuple[tuple[str, float], ...]:
    order = np.argsort(-weights, kind="stable")[:k]
    return tuple((nodes[int(others[j])], float(weights[j])) for j in order)


class Viewer:
    """A view drawn on a viser ``server`` (every tab) or on one of its ``client`` tabs.

    Regions are drawn at their centroids in the Allen Common Coordinate Framework [2]_ with their
    meshes inside the brain outline, connections of the mouse connectome [1]_ (or of any view) as
    line segments with arrowheads. Creating a viewer draws the light and the brain outline and
    sets the camera; :meth:`show` draws a view. Every method is safe to call from GUI callbacks
    (one lock guards the scene). :meth:`start` makes one on a new server.

    A click anywhere in the scene selects the centroid sphere, else the region mesh, under the
    pointer (picked on the server from the click's ray). Hovering shows nothing: viser reports
    clicks to Python but not hovers, and outlines a hovered clickable node whole (the one merged
    mesh of every region), so no scene node is made clickable.

    Parameters
    ----------
    server : viser.ViserServer
        The running server the scene lives on.
    client : viser.ClientHandle, optional
        One browser tab of ``server``: the viewer draws on that tab only, with its own scene,
        selection and camera. Default None: on the server's shared scene (every tab).
    threshold : float, optional
        Edges weaker than this are not drawn, >= 0 (0 draws every edge); default
        :data:`atlas.viewer.scene.DEFAULT_THRESHOLD` (0.05).
    color_by : {"role", "allen", "division"} or None, optional
        How regions are coloured: by role (a LayeredGraph's layers), by the Allen atlas colours or
        by brain division (the only one for a graph placed by hand is role). Default None: each view
        in its own default (:attr:`atlas.viewer.views.View.default_color_by`: division for the
        whole connectome and other graphs without layers, role for a LayeredGraph) until
        :meth:`set_color_by` chooses one.
    camera : {"oblique", "dorsal", "lateral", "anterior"}, optional
        The camera preset; default ``"oblique"``.
    page_camera : bool, optional
        True leaves a tab's camera where its page opened it (a link's camera, which viser's page
        reads from the URL) until a preset is chosen: nothing is framed on connection, so no
        preset sent then can land after the link's pose. Default False.
    meshes : bool, optional
        Whether the region meshes are shown (they are built either way); default True.
    panel_px : int, optional
        Width of viser's control panel in pixels, which camera presets frame the brain left of;
        default :data:`PANEL_PX` (320), 0 for a page without a panel (screenshots).

    Raises
    ------
    topokit.errors.ConstraintError
        When ``threshold`` is negative or not a number.
    topokit.errors.UnknownNameError
        When ``color_by`` or ``camera`` is not one of its choices (naming them).

    See Also
    --------
    atlas.viewer.gui.build_gui : The control panel of a viewer.
    atlas.viewer.screenshot.snapshot : A PNG of a view, the viewer started and stopped for it.

    References
    ----------
    .. [1] Oh, S. W. et al. (2014). A mesoscale connectome of the mouse brain. Nature 508,
       207-214. https://doi.org/10.1038/nature13186
    .. [2] Wang, Q. et al. (2020). The Allen Mouse Brain Common Coordinate Framework: a 3D
       reference atlas. Cell 181, 936-953. https://doi.org/10.1016/j.cell.2020.04.007

    Examples
    --------
    >>> from atlas.viewer import Viewer, views
    >>> viewer = Viewer.start(port=0, quiet=True, threshold=0.1)
    >>> seconds = viewer.show(views.preset("net46"))
    >>> viewer.scene_counts()["regions"], viewer.drawn_summary()["drawn"]
    (46, 208)
    >>> viewer.select("MOp").n_out
    27
    >>> viewer.stop()
    """

    def __init__(self, server, client=None, *, threshold: float = scene.DEFAULT_THRESHOLD, color_by: str | None = None,
                 camera: str = "oblique", page_camera: bool = False, meshes: bool = True, panel_px: int = PANEL_PX):
        check_options(threshold, color_by, camera)
        self.server, self.client = server, client
        self.api = server if client is None else client  # where the scene and the GUI go
        self.threshold, self.camera, self.panel_px = float(threshold), camera, panel_px
        self._chosen_color, self.color_by = color_by, color_by or "role"  # chosen colouring (None: each view's), current
        self._page_camera = bool(page_camera and client is not None)  # presets wait for a choice
        self.show_meshes, self.show_centroids, self.show_edges = bool(meshes), True, True
        self.hemisphere, self.hidden = "both", frozenset()
        self.view: View | None = None
        self.selected: RegionInfo | None = None
        self._places = self._meshes = None
        self._quiet = False
        self._lock = threading.RLock()
        self._on_change = []
        self._nodes: dict = {}  # scene-node name -> handle, for everything the viewer draws
        # node -> its link communities, for views that carry none (the GUI sets it when it can)
        self.memberships = None
        self.api.scene.set_up_direction("+z")
        self.api.scene.configure_default_lights(cast_shadow=False)
        # No environment map: in software WebGL its image-based lighting made a frame of the whole
        # connectome about 5x slower (bench/viewer.py); a hemisphere light gives the same brightness.
        self.api.scene.configure_environment_map(None)
        self._add(self.api.scene.add_light_hemisphere("/light", sky_color=(255, 255, 255), ground_color=LIGHT_GROUND,
                                                     intensity=LIGHT_INTENSITY))
        vertices = _world_mesh(None)[0]
        self._outline = vertices[:: max(1, len(vertices) // 4000)]  # enough points to frame the brain
        self._frame = self._outline
        self._add(self.api.scene.add_glb("/brain", _outline_glb(), cast_shadow=False, receive_shadow=False))
        self.api.scene.on_click()(self._clicked)
        if not self._page_camera:
            self.set_camera(camera)

    @classmethod
    def start(cls, host: str = LOOPBACK, port: int = 8080, *, quiet: bool = False, **options) -> Viewer:
        """A viewer on a new viser server (options checked first); :meth:`stop` ends the server.

        Parameters
        ----------
        host : str, optional
            The address to listen on; default ``"127.0.0.1"`` (this machine only). viser has no
            authentication: another address lets anyone who reaches the port drive the viewer.
        port : int, optional
            The port, or the next free one of the following :data:`atlas.viewer.server.PORT_TRIES`;
            0 lets the operating system pick one. Default 8080.
        quiet : bool, optional
            Print nothing (no port or host warnings, no viser banner, no "Server stopped");
            default False.
        **options
            ``threshold``, ``color_by``, ``camera``, ``meshes`` and ``panel_px``, as :class:`Viewer`.

        Returns
        -------
        Viewer
            The viewer, drawing on the server's shared scene (every tab); :attr:`url` opens it.

        Raises
        ------
        topokit.errors.ConstraintError
            When an option is out of range, or every port tried is in use (pass another ``port``,
            or 0), or ``host`` cannot be listened on.
        topokit.errors.UnknownNameError
            When ``color_by`` or ``camera`` is not one of its choices.
        """
        check_options(options.get("threshold", scene.DEFAULT_THRESHOLD), options.get("color_by"),
                      options.get("camera", "oblique"))
        viewer = cls(start_server(host, port, quiet=quiet), **options)
        viewer._quiet = quiet
        return viewer

    @property
    def url(self) -> str:
        """The address a browser opens the viewer at, e.g. ``http://127.0.0.1:8080/``.

        A server on every address (``0.0.0.0``) is given as 127.0.0.1, an IPv6 host in brackets.
        """
        return url_of(self.server)

    @property
    def regions(self):
        """The current view's region table (node, acronym, name, division, role, centroid um)."""
        return self._places

    # -- drawing ----------------------------------------------------------------------------------
    def show(self, view: View) -> float:
        """Replace the scene by ``view`` (regions hidden before stay hidden where the view has them).

        Parameters
        ----------
        view : atlas.viewer.views.View
            What to draw: Allen regions at their centroids with meshes, or a graph placed by hand
            (:func:`atlas.viewer.views.positioned`: no outline, no meshes, framed on its nodes).

        Returns
        -------
        float
            The seconds it took to build and send the scene.
        """
        t0 = time.perf_counter()
        with self._lock:
            # a graph placed by hand has no Allen colours
            self.color_by = (self._chosen_color or view.default_color_by) if view.allen else "role"
            places, self._positions = layout(view)
            self.hidden = self.hidden & frozenset(view.nodes)
            self.view, self._places, self.selected = view, places, None
            self._meshes = RegionMeshes.of(places, coarse=view.n_nodes > DETAIL_REGIONS) if view.allen else None
            self._nodes["/brain"].visible = view.allen
            frame = self._outline if view.allen else self._positions
            if frame is not self._frame:  # a graph placed by hand, or back to the brain
                self._frame = frame
                if not self._page_camera:
                    self.set_camera(self.camera)
            self._redraw()
        self._notify()
        return time.perf_counter() - t0

    def _redraw(self) -> None:
        """Draw the current view anew (regions, context, edges) with the current hidden regions."""
        self._remove("/regions/", "/edges/")
        self.shown = scene.shown_regions(self._places.node, self._places.hemisphere, self.hidden, self.hemisphere)
        self._draw_regions()
        self._draw_context()
        self._draw_edges()
        self.api.flush()

    def _draw_regions(self) -> None:
        colors = scene.region_colors(self._places, self.color_by)
        vertices, faces = _sphere()
        self._sphere_rows = rows = np.flatnonzero(self.shown)  # the region each sphere instance draws
        if not len(rows):
            return
        self._add(self.api.scene.add_batched_meshes_simple(
            "/regions/centroids", vertices, faces, batched_wxyzs=np.tile([1.0, 0, 0, 0], (len(rows), 1)),
            batched_positions=self._positions[rows], batched_colors=colors[rows], lod="off", cast_shadow=False,
            receive_shadow=False, visible=self.show_centroids))
        self._draw_meshes(colors)
        if self.view.n_nodes <= DETAIL_REGIONS:
            for node, p in zip(self._places.node[rows], self._positions[rows]):
                self._add(self.api.scene.add_label(f"/regions/labels/{node}", node, font_screen_scale=0.7,
                                                   position=tuple(float(x) for x in p + SPHERE_RADIUS_MM)))

    def _draw_meshes(self, colors) -> None:
        if self._meshes is None or not self.shown.any():
            return
        self._add(self.api.scene.add_glb(
            "/regions/meshes", self._meshes.glb(colors, shown=self.shown), cast_shadow=False, receive_shadow=False,
            visible=self.show_meshes))

    def _draw_context(self) -> None:
        """The context view's edges (the connectome under a community), thin and grey."""
        context = self.view.context
        if context is None:
            return
        table = placement(context.nodes)
        shown = scene.shown_regions(table.node, table.hemisphere, self.hidden, self.hemisphere)
        geom = scene.edge_geometry(scene.ccf_to_world(table[["ap", "dv", "ml"]].to_numpy()), context.sources,
                                   context.targets, context.weights, None, self.threshold,
                                   only=shown[context.sources] & shown[context.targets])
        if geom.n_segments:
            self._add(self.api.scene.add_line_segments(
                "/edges/context", geom.points, scene.srgb_to_linear(scene.DIM_COLOR), thickness=CONTEXT_EDGE_PX,
                thickness_units="screen", visible=self.show_edges))

    def _segments(self, name: str, geom: scene.EdgeGeometry, px: float, arrows: bool = True) -> None:
        if not geom.n_segments:
            return
        self._add(self.api.scene.add_line_segments(
            name, geom.points, scene.srgb_to_linear(geom.segment_colors), thickness=px, thickness_units="screen",
            visible=self.show_edges))
        if arrows:
            positions, wxyzs = scene.arrow_poses(geom.points)
            vertices, faces = _cone()
            self._add(self.api.scene.add_batched_meshes_simple(
                f"{name}_arrows", vertices, faces, batched_wxyzs=wxyzs, batched_positions=positions,
                batched_colors=geom.colors, lod="off", cast_shadow=False, receive_shadow=False,
                visible=self.show_edges))

    def _draw_edges(self) -> None:
        """Every edge over the threshold; while a region is selected the others are dimmed and its
        out- and in-edges drawn on top in two colours."""
        v = self.view
        self._remove("/edges/all", "/edges/selected", "/regions/selected_label")
        both_shown = self.shown[v.sources] & self.shown[v.targets]
        self.edges = scene.edge_geometry(self._positions, v.sources, v.targets, v.weights, v.signs, self.threshold,
                                         only=both_shown)
        if self.selected is None:
            self._segments("/edges/all", self.edges, EDGE_PX)
            return
        i = v.nodes.index(self.selected.node)
        dim = scene.EdgeGeometry(self.edges.points, np.tile(np.uint8(scene.DIM_COLOR), (self.edges.n_segments, 1)),
                                 self.edges.edge_index)
        self._segments("/edges/all", dim, EDGE_PX, arrows=False)
        focus = scene.edge_geometry(self._positions, v.sources, v.targets, v.weights, v.signs, self.threshold,
                                    only=v.touches(i) & both_shown)
        out = (v.sources[focus.edge_index] == i)[:, None]
        colors = np.where(out, scene.FOCUS_COLORS["out"], scene.FOCUS_COLORS["in"]).astype(np.uint8)
        self._segments("/edges/selected", scene.EdgeGeometry(focus.points, colors, focus.edge_index), SELECTED_EDGE_PX)
        if v.n_nodes > DETAIL_REGIONS:
            self._add(self.api.scene.add_label("/regions/selected_label", self.selected.node,
                                               position=tuple(float(x) for x in self._positions[i] + SPHERE_RADIUS_MM)))

    # -- interaction ------------------------------------------------------------------------------
    def set_threshold(self, threshold: float) -> None:
        """Draw only the edges of at least ``threshold`` (the context's too) and tell the listeners.

        Parameters
        ----------
        threshold : float
            The edge-strength threshold, >= 0 (0 draws every edge).

        Raises
        ------
        topokit.errors.ConstraintError
            When ``threshold`` is negative or not a number.
        """
        threshold = check_threshold(threshold)
        with self._lock:
            self.threshold = threshold
            if self.view is not None:
                self._remove("/edges/context")
                self._draw_context()
                self._draw_edges()
        self._notify()

    def set_color_by(self, by: str) -> None:
        """Recolour the regions (centroid spheres and meshes) and tell the listeners; the choice holds
        for the views shown later (instead of each view's default).

        Parameters
        ----------
        by : {"role", "allen", "division"}
            By role (a LayeredGraph's layers as sensory / memory / motor), by the Allen atlas colours
            or by brain division.

        Raises
        ------
        topokit.errors.UnknownNameError
            When ``by`` is not one of the three.
        topokit.errors.ConstraintError
            When ``by`` is not ``"role"`` and the view is a graph placed by hand (no Allen colours).
        """
        check_choice("colouring", by, scene.COLOR_BY)
        with self._lock:
            if self.view is not None and not self.view.allen and by != "role":  # refused before anything changes
                raise ConstraintError(f"{self.view.name or 'this graph'!r} is not placed on the Allen atlas: it has no "
                                      "Allen or division colours; colour it by role")
            self._chosen_color = self.color_by = by
            if self.view is not None:
                colors = scene.region_colors(self._places, by)
                if "/regions/centroids" in self._nodes:
                    self._nodes["/regions/centroids"].batched_colors = colors[self._sphere_rows]
                self._remove("/regions/meshes")
                self._draw_meshes(colors)
        self._notify()

    def set_hidden(self, nodes=(), hemisphere: str | None = None) -> None:
        """Hide these regions (the others shown) and, unless ``hemisphere`` is ``both``, every region
        of the other hemisphere, with their edges; a hidden selected region is deselected.

        Parameters
        ----------
        nodes : collection of str
            Regions of the current view to hide (``X_L`` for a left-hemisphere node); empty shows all.
        hemisphere : {"both", "right", "left"}, optional
            Which hemisphere to draw; None keeps the current choice.

        Returns
        -------
        None
        """
        hidden = frozenset(nodes)
        if hemisphere is not None:
            check_choice("hemisphere", hemisphere, scene.HEMISPHERES)
        with self._lock:
            if self.view is not None and not hidden <= set(self.view.nodes):
                unknown = sorted(hidden - set(self.view.nodes))
                raise ConstraintError(f"{', '.join(map(repr, unknown))} {'is' if len(unknown) == 1 else 'are'} not "
                                      f"in {named('the view', self.view.name)}: hide regions of its {self.view.n_nodes} "
                                      "(Viewer.regions.node)")
            self.hidden = hidden
            self.hemisphere = self.hemisphere if hemisphere is None else hemisphere
            if self.view is not None:
                self._redraw()
                if self.selected is not None and not self.shown[self.view.nodes.index(self.selected.node)]:
                    self.select(None)
        self._notify()

    def set_visible(self, *, meshes: bool | None = None, centroids: bool | None = None,
                    edges: bool | None = None) -> None:
        """Show or hide the region meshes, the centroid spheres and the edges (labels stay).

        Only the visibility changes (nothing is redrawn), the listeners are told (the panel's
        checkboxes follow), and the choice holds for the views shown later.

        Parameters
        ----------
        meshes, centroids, edges : bool or None, optional
            Whether to show the region meshes, the centroid spheres, the edges (with their
            arrowheads and the context's edges); None (the default) leaves that one as it is.
        """
        with self._lock:
            for attr, value, prefix in (("show_meshes", meshes, "/regions/meshes"),
                                        ("show_centroids", centroids, "/regions/centroids"),
                                        ("show_edges", edges, "/edges/")):
                if value is None:
                    continue
                setattr(self, attr, bool(value))
                for name, handle in self._nodes.items():
                    if name.startswith(prefix):
                        handle.visible = bool(value)
        self._notify()

    def select(self, node: str | None) -> RegionInfo | None:
        """Select a region of the current view (None clears): panel facts, its edges in focus.

        While a region is selected the other edges are drawn dimmed and its out- and in-edges on top
        in two colours (:data:`atlas.viewer.scene.FOCUS_COLORS`); the listeners are told.

        Parameters
        ----------
        node : str or None
            A node of the current view (``X_L`` for a left-hemisphere region); None clears the
            selection.

        Returns
        -------
        RegionInfo or None
            What the panel shows about the region; None when cleared or no view is shown.

        Raises
        ------
        topokit.errors.UnknownNameError
            When ``node`` is not a node of the current view (with the closest names).
        """
        with self._lock:
            if node is None or self.view is None:
                self.selected = None
            elif node not in self.view.nodes:
                raise UnknownNameError(f"region of {named('the view', self.view.name)}", node, self.view.nodes)
            else:
                v, i = self.view, self.view.nodes.index(node)
                row = self._places.iloc[i]
                s_in, s_out = v.strengths()
                out, into = v.sources == i, v.targets == i
                self.selected = RegionInfo(node, row["name"], row.division, row.role, float(s_in[i]), float(s_out[i]),
                                           int(into.sum()), int(out.sum()), self._clusters_of(node),
                                           _top(v.nodes, v.targets[out], v.weights[out]),
                                           _top(v.nodes, v.sources[into], v.weights[into]))
            if self.view is not None:
                self._draw_edges()
            selected = self.selected
        self._notify()
        return selected

    def _notify(self) -> None:
        for callback in self._on_change:
            callback(self)

    def _clusters_of(self, node: str) -> tuple[int, ...]:
        if node in self.view.clusters or self.memberships is None:
            return tuple(self.view.clusters.get(node, ()))
        return tuple(self.memberships(node))

    def on_change(self, callback) -> None:
        """Call ``callback(viewer)`` after every change of view, selection, threshold or colouring.

        Also after :meth:`set_hidden` and :meth:`set_visible`; not after :meth:`set_camera`.
        Callbacks run in the thread that made the change, in the order they were added.

        Parameters
        ----------
        callback : callable
            Called with this viewer as its only argument; its return value is ignored.
        """
        self._on_change.append(callback)

    def _clicked(self, event) -> None:
        """A click in the scene: select the region whose centroid sphere, else whose mesh, its ray meets
        first (of those drawn); a click on nothing changes nothing."""
        with self._lock:
            row = None
            if self.view is not None and self.show_centroids and len(self._sphere_rows):
                i = scene.pick_region(event.ray_origin, event.ray_direction, self._positions[self._sphere_rows],
                                      SPHERE_RADIUS_MM * 1.5)
                row = None if i is None else int(self._sphere_rows[i])
            if row is None and self._meshes is not None and self.show_meshes:
                row = self._meshes.pick(event.ray_origin, event.ray_direction, self.shown)
            if row is not None:
                self.select(self.view.nodes[row])

    def drawn_summary(self) -> dict:
        """Edges drawn at the current threshold and the strongest edge (for the status line).

        Needs a view shown (:meth:`show`).

        Returns
        -------
        dict
            ``drawn``: the number of edges drawn (at least the threshold, both ends shown; int);
            ``joining_shown``: the edges other than self-loops with both ends shown, whatever
            their weight (int; 0 means the hemisphere or the hidden regions, not the threshold,
            leave nothing to draw); ``strongest``: the largest weight of those edges (float; 0.0
            when there is none).

        Raises
        ------
        topokit.errors.ConstraintError
            When no view has been shown yet.
        """
        v = self.view
        if v is None:
            raise ConstraintError("no view is shown yet: call Viewer.show(view) first")
        both_shown = self.shown[v.sources] & self.shown[v.targets]
        drawn = int((scene.drawable(v.sources, v.targets, v.weights, self.threshold) & both_shown).sum())
        joining = both_shown & (v.sources != v.targets)
        return {"drawn": drawn, "joining_shown": int(joining.sum()), "strongest": float(v.weights[joining].max(initial=0.0))}

    def set_camera(self, preset: str) -> None:
        """Move this tab's camera (a server viewer: every tab's and new tabs') to a preset view.

        The preset frames the brain outline (a graph placed by hand: its nodes) for each tab's
        aspect ratio, left of the control panel (``panel_px``).

        Parameters
        ----------
        preset : {"oblique", "dorsal", "lateral", "anterior"}
            The camera preset (:data:`atlas.viewer.scene.CAMERA_PRESETS`).

        Raises
        ------
        topokit.errors.UnknownNameError
            When ``preset`` is not one of them.
        """
        check_choice("camera preset", preset, scene.CAMERA_PRESETS)
        self.camera, self._page_camera = preset, False
        cameras = [self.client.camera] if self.client is not None else [
            self.server.initial_camera, *(c.camera for c in self.server.get_clients().values())]
        for camera in cameras:
            width = getattr(camera, "image_width", 0) or 0
            height = getattr(camera, "image_height", 0) or 0
            aspect = width / height if width and height else 1.6
            panel = min(0.5, self.panel_px / width) if width else self.panel_px / 1280
            position, look_at, up = scene.camera_pose(preset, self._frame, fov=FOV, aspect=aspect, panel=panel)
            camera.fov = FOV
            camera.position = tuple(position)  # position first: setting it shifts look_at along
            camera.look_at = tuple(look_at)
            if hasattr(camera, "up_direction"):
                camera.up_direction = tuple(up)
            else:
                camera.up = tuple(up)

    # -- bookkeeping ------------------------------------------------------------------------------
    def _add(self, handle):
        self._nodes[handle.name] = handle
        return handle

    def _remove(self, *prefixes: str) -> None:
        for name in [n for n in self._nodes if n.startswith(prefixes)]:
            self._nodes.pop(name).remove()

    def handle(self, name: str):
        """The scene handle the viewer holds under ``name`` (e.g. ``/edges/all``), or None.

        Parameters
        ----------
        name : str
            A scene-node name: ``/brain``, ``/light``, ``/regions/centroids``, ``/regions/meshes``,
            ``/regions/labels/<node>``, ``/edges/all``, ``/edges/all_arrows``, ``/edges/selected``,
            ``/edges/context``, ...

        Returns
        -------
        viser.SceneNodeHandle or None
            The handle (its ``visible``, ``remove()`` ...), or None when the viewer draws nothing
            under that name now.
        """
        return self._nodes.get(name)

    def scene_counts(self) -> dict:
        """Scene nodes the viewer holds, mesh faces, and what they draw.

        Returns
        -------
        dict of str to int
            ``scene_nodes`` (handles held), ``mesh_faces`` (faces of the view's region meshes,
            all regions), ``regions`` and ``edges_in_view`` (the view's), ``segments_drawn``
            (edge segments drawn now); the last four are 0 before a view is shown.
        """
        return {"scene_nodes": len(self._nodes),
                "mesh_faces": 0 if self._meshes is None else len(self._meshes.faces),
                "regions": 0 if self.view is None else self.view.n_nodes,
                "edges_in_view": 0 if self.view is None else self.view.n_edges,
                "segments_drawn": 0 if self.view is None else self.edges.n_segments}

    def stop(self) -> None:
        """Stop the server (all its tabs)."""
        stop_server(self.server, quiet=self._quiet)
