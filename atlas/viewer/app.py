"""The browser's scene: draws a :class:`~atlas.viewer.views.View` into a viser server.

A view costs a handful of scene nodes whatever its size: the whole-brain outline (one mesh), one
batched mesh holding every centroid sphere, one line-segments object holding every edge (all
16,954 - 213 drawable cells of the full connectome in one), one for the selected region's edges
and one label; plus one mesh per region when region meshes are shown (``atlas.meshes``).
"""

from __future__ import annotations

import threading
import time
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
import trimesh

from atlas import meshes
from atlas.viewer import scene
from atlas.viewer.server import LOOPBACK, start_server, url_of
from atlas.viewer.views import View, placement
from topokit.errors import UnknownNameError
from topokit.validation import check_choice

SPHERE_RADIUS_MM = 0.12
FOV = np.deg2rad(45.0)
MAX_LISTED = 20  # link communities listed in the region panel
EDGE_PX, SELECTED_EDGE_PX = 2.0, 4.0
# The outline draws only its far (back) faces: a translucent mesh still writes depth in three.js,
# so its near faces would hide the region meshes behind them.
OUTLINE_COLOR, OUTLINE_OPACITY, REGION_OPACITY = (150, 150, 160), 0.12, 0.45


@lru_cache(maxsize=512)
def _world_mesh(acronym: str | None, hemisphere: str = "right") -> tuple[np.ndarray, np.ndarray]:
    mesh = meshes.brain_outline() if acronym is None else meshes.region_mesh(acronym, hemisphere=hemisphere)
    return scene.ccf_to_world(mesh.vertices), np.asarray(mesh.faces, dtype=np.uint32)


@lru_cache(maxsize=1)
def _sphere() -> tuple[np.ndarray, np.ndarray]:
    ico = trimesh.creation.icosphere(subdivisions=2, radius=SPHERE_RADIUS_MM)
    return ico.vertices.astype(np.float32), ico.faces.astype(np.uint32)


@dataclass(frozen=True)
class RegionInfo:
    """What the info panel shows about one clicked or searched region of the current view."""

    node: str
    name: str
    division: str
    role: str
    in_strength: float
    out_strength: float
    n_in: int
    n_out: int
    clusters: tuple[int, ...]

    def to_markdown(self) -> str:
        clusters = ", ".join(map(str, self.clusters[:MAX_LISTED])) or "none"
        if len(self.clusters) > MAX_LISTED:
            clusters += f", ... ({len(self.clusters)} in all)"
        return (f"**{self.node}**: {self.name}  \n division {self.division}, role {self.role}  \n"
                f"in-strength {self.in_strength:.3g} ({self.n_in} edges), "
                f"out-strength {self.out_strength:.3g} ({self.n_out} edges)  \n link communities: {clusters}")


def _check_color_by(by: str) -> None:
    check_choice("colouring", by, scene.COLOR_BY)


class Viewer:
    """A viser server showing one view at a time; every method is safe to call from GUI callbacks."""

    def __init__(self, host: str = LOOPBACK, port: int = 8080, *, threshold: float = scene.DEFAULT_THRESHOLD,
                 color_by: str = "role", camera: str = "oblique", quiet: bool = False):
        _check_color_by(color_by)
        scene.camera_pose(camera)  # checks the preset before a server is started
        self.server = start_server(host, port, quiet=quiet)
        self.threshold, self.color_by, self.camera = threshold, color_by, camera
        self.show_meshes = self.show_centroids = self.show_edges = True
        self.view: View | None = None
        self.selected: RegionInfo | None = None
        self._places = None
        self._lock = threading.RLock()
        self._on_select = []
        self._nodes: dict = {}  # scene-node name -> handle, for everything the viewer draws
        # node -> its link communities, for views that carry none (the GUI sets it when it can)
        self.memberships = None
        self.server.scene.set_up_direction("+z")
        self.server.scene.configure_default_lights(cast_shadow=False)
        self._set_camera(self.server.initial_camera, camera)
        vertices, faces = _world_mesh(None)
        self._add(self.server.scene.add_mesh_simple(
            "/brain", vertices, faces, color=OUTLINE_COLOR, opacity=OUTLINE_OPACITY, side="back",
            cast_shadow=False, receive_shadow=False))

    @property
    def url(self) -> str:
        return url_of(self.server)

    @property
    def regions(self):
        """The current view's region table (node, acronym, name, division, role, centroid um)."""
        return self._places

    # -- drawing ----------------------------------------------------------------------------------
    def show(self, view: View) -> float:
        """Replace the scene by ``view``; returns the seconds it took (build + send)."""
        t0 = time.perf_counter()
        with self._lock:
            places = placement(view.nodes, view.roles)
            self.view, self._places, self.selected = view, places, None
            self._remove("/regions/", "/edges/")
            self._positions = scene.ccf_to_world(places[["ap", "dv", "ml"]].to_numpy())
            self._draw_regions()
            self._draw_edges()
            self._draw_selection()
            self.server.flush()
        self._notify(None)  # the old view's selection is gone
        return time.perf_counter() - t0

    def _draw_regions(self) -> None:
        colors = scene.region_colors(self._places, self.color_by)
        vertices, faces = _sphere()
        n = len(self._positions)
        spheres = self._add(self.server.scene.add_batched_meshes_simple(
            "/regions/centroids", vertices, faces, batched_wxyzs=np.tile([1.0, 0, 0, 0], (n, 1)),
            batched_positions=self._positions, batched_colors=colors, lod="off", cast_shadow=False,
            receive_shadow=False, visible=self.show_centroids))
        spheres.on_click(self._clicked_sphere)
        for node, acronym, side, color in zip(self._places.node, self._places.acronym, self._places.hemisphere, colors):
            vertices, faces = _world_mesh(acronym, side)
            handle = self._add(self.server.scene.add_mesh_simple(
                f"/regions/meshes/{node}", vertices, faces, color=tuple(int(c) for c in color),
                opacity=REGION_OPACITY, cast_shadow=False, receive_shadow=False, visible=self.show_meshes))
            handle.on_click(lambda event, node=node: self.select(node))

    def _draw_edges(self) -> None:
        v = self.view
        geom = scene.edge_geometry(self._positions, v.sources, v.targets, v.weights, v.signs, self.threshold)
        self.edges = geom
        self._remove("/edges/all")
        if geom.n_segments:
            self._add(self.server.scene.add_line_segments(
                "/edges/all", geom.points, scene.srgb_to_linear(geom.colors), thickness=EDGE_PX,
                thickness_units="screen", visible=self.show_edges))

    def _draw_selection(self) -> None:
        self._remove("/edges/selected", "/regions/label")
        if self.selected is None:
            return
        v, i = self.view, self.view.nodes.index(self.selected.node)
        geom = scene.edge_geometry(self._positions, v.sources, v.targets, v.weights, v.signs, self.threshold,
                                   only=v.touches(i))
        if geom.n_segments:
            self._add(self.server.scene.add_line_segments("/edges/selected", geom.points,
                                                          scene.srgb_to_linear(geom.colors),
                                                          thickness=SELECTED_EDGE_PX, thickness_units="screen"))
        self._add(self.server.scene.add_label("/regions/label", self.selected.node,
                                              position=tuple(float(x) for x in self._positions[i] + SPHERE_RADIUS_MM)))

    # -- interaction ------------------------------------------------------------------------------
    def set_threshold(self, threshold: float) -> None:
        with self._lock:
            self.threshold = float(threshold)
            if self.view is not None:
                self._draw_edges()
                self._draw_selection()

    def set_color_by(self, by: str) -> None:
        _check_color_by(by)
        with self._lock:
            self.color_by = by
            if self.view is None:
                return
            colors = scene.region_colors(self._places, by)
            with self.server.atomic():  # recolour in place: re-sending 213 meshes costs ~25x more
                self._nodes["/regions/centroids"].batched_colors = colors
                for node, color in zip(self._places.node, colors):
                    self._nodes[f"/regions/meshes/{node}"].color = tuple(int(c) for c in color)

    def set_visible(self, *, meshes: bool | None = None, centroids: bool | None = None,
                    edges: bool | None = None) -> None:
        with self._lock:
            for attr, value, prefix in (("show_meshes", meshes, "/regions/meshes/"),
                                        ("show_centroids", centroids, "/regions/centroids"),
                                        ("show_edges", edges, "/edges/all")):
                if value is None:
                    continue
                setattr(self, attr, bool(value))
                for name, handle in self._nodes.items():
                    if name.startswith(prefix):
                        handle.visible = bool(value)

    def select(self, node: str | None) -> RegionInfo | None:
        """Select a region of the current view (None clears): panel facts, its edges highlighted."""
        with self._lock:
            if node is None or self.view is None:
                self.selected = None
            elif node not in self.view.nodes:
                raise UnknownNameError(f"region of the view {self.view.name!r}", node, self.view.nodes)
            else:
                v, i = self.view, self.view.nodes.index(node)
                row = self._places.iloc[i]
                s_in, s_out = v.strengths()
                self.selected = RegionInfo(node, row["name"], row.division, row.role, float(s_in[i]),
                                          float(s_out[i]), int((v.targets == i).sum()), int((v.sources == i).sum()),
                                          self._clusters_of(node))
            self._draw_selection()
            selected = self.selected
        self._notify(selected)
        return selected

    def _notify(self, selected) -> None:
        for callback in self._on_select:
            callback(selected)

    def _clusters_of(self, node: str) -> tuple[int, ...]:
        if node in self.view.clusters or self.memberships is None:
            return tuple(self.view.clusters.get(node, ()))
        return tuple(self.memberships(node))

    def on_select(self, callback) -> None:
        """Call ``callback(selection_or_None)`` after every selection change."""
        self._on_select.append(callback)

    def _clicked_sphere(self, event) -> None:
        i = event.instance_index
        if i is None:
            i = scene.pick_region(event.ray_origin, event.ray_direction, self._positions, SPHERE_RADIUS_MM * 1.5)
        if i is not None:
            self.select(self.view.nodes[i])

    def set_camera(self, preset: str) -> None:
        """Move every connected client's camera (and new clients') to a preset view."""
        self.camera = preset
        self._set_camera(self.server.initial_camera, preset)
        for client in self.server.get_clients().values():
            with client.atomic():
                self._set_camera(client.camera, preset)

    @staticmethod
    def _set_camera(camera, preset: str) -> None:
        position, look_at, up = scene.camera_pose(preset)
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
        """The scene handle the viewer holds under ``name`` (e.g. ``/edges/all``), or None."""
        return self._nodes.get(name)

    def scene_counts(self) -> dict:
        """Scene nodes the viewer holds, region meshes among them, and what they draw."""
        names = list(self._nodes)
        return {"scene_nodes": len(names),
                "region_meshes": sum(n.startswith("/regions/meshes/") for n in names),
                "regions": 0 if self.view is None else self.view.n_nodes,
                "edges_in_view": 0 if self.view is None else self.view.n_edges,
                "segments_drawn": 0 if self.view is None else self.edges.n_segments}

    def stop(self) -> None:
        self.server.stop()
