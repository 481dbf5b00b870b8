"""Viewer fluidity: scene nodes per view and view-switch time, next to a one-node-per-object baseline.

Ours draws a view as a handful of scene nodes (outline, one batched mesh of centroid spheres, one
line-segments object of all edges, a mesh per region). The baseline draws what a first attempt
would: the same outline, one icosphere per region and one line-segments node per edge (and no region
meshes, which only favours it on the server side). Both switch to the whole
connectome (213 regions, every edge >= 0.05) on a loopback server; ``--browser`` also times the
switch as a headless-Chromium client sees it (switch, then the first frame rendered after it).

    python -m bench.viewer [--repeats 3] [--browser]
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time

import numpy as np

from atlas.viewer import app, scene, screenshot, views
from atlas.viewer.app import Viewer
from bench._common import repeat_seconds, write_results



def naive_show(server, view: views.View, threshold: float = scene.DEFAULT_THRESHOLD) -> int:
    """The baseline: one scene node per region sphere and per edge. Returns the node count."""
    server.scene.remove_by_name("/naive")
    server.scene.add_frame("/naive", show_axes=False)
    outline_vertices, outline_faces = app._world_mesh(None)
    server.scene.add_mesh_simple("/naive/brain", outline_vertices, outline_faces, color=app.OUTLINE_COLOR,
                                 opacity=app.OUTLINE_OPACITY, side="back")
    places = views.placement(view.nodes, view.roles)
    positions = scene.ccf_to_world(places[["ap", "dv", "ml"]].to_numpy())
    colors = scene.region_colors(places, "role")
    for node, p, c in zip(view.nodes, positions, colors):
        server.scene.add_icosphere(f"/naive/regions/{node}", radius=0.12, color=tuple(int(x) for x in c),
                                   position=tuple(float(x) for x in p))
    geom = scene.edge_geometry(positions, view.sources, view.targets, view.weights, view.signs, threshold)
    for k, (points, rgb) in enumerate(zip(geom.points, geom.colors)):
        server.scene.add_line_segments(f"/naive/edges/{k}", points[None], rgb[None], thickness=2.0,
                                       thickness_units="screen")
    server.flush()
    return 2 + len(view.nodes) + geom.n_segments


def _median_seconds(fn, repeats: int) -> float:
    return statistics.median(repeat_seconds(fn, repeats))


def _switch_seconds(viewer, view, repeats: int) -> float:
    """Median seconds of ``viewer.show(view)`` coming from another view (NET-31 or the connectome)."""
    times = []
    for _ in range(repeats):
        viewer.show(views.preset("net31") if view.name != "NET-31" else views.connectome())
        times.append(viewer.show(view))
    return statistics.median(times)


def _client_switch(viewer_server, client, show, size=(400, 640)) -> float:
    """Seconds from starting a switch to holding the first frame the client rendered after it."""
    t0 = time.perf_counter()
    show()
    client.get_render(*size, transport_format="png", timeout=300)
    return time.perf_counter() - t0


def main(argv=None) -> dict:
    parser = argparse.ArgumentParser(prog="python -m bench.viewer", description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--browser", action="store_true", help="also time switches in headless Chromium")
    args = parser.parse_args(argv)

    viewer = Viewer(port=0, quiet=True)
    per_view = {}
    try:
        for source in views.SOURCES:
            t0 = time.perf_counter()
            view = views.build(source)
            build_s = time.perf_counter() - t0  # first build: computes and caches the view
            switch_s = _switch_seconds(viewer, view, args.repeats)
            per_view[source] = {"name": view.name, **viewer.scene_counts(), "first_build_s": build_s,
                                "switch_s": switch_s}
        full = views.connectome()
        ours_s = _median_seconds(lambda: viewer.show(full), args.repeats)
        ours_nodes = viewer.scene_counts()["scene_nodes"]

        import viser

        bare = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
        try:
            naive_nodes = naive_show(bare, full)
            naive_s = _median_seconds(lambda: naive_show(bare, full), args.repeats)
            browser = _browser_times(viewer, bare, full) if args.browser else None
        finally:
            bare.stop()
    finally:
        viewer.stop()
    results = {
        "views": per_view,
        "connectome_switch": {"ours_s": ours_s, "ours_scene_nodes": ours_nodes, "baseline_s": naive_s,
                              "baseline_scene_nodes": naive_nodes, "speedup": naive_s / ours_s,
                              "node_ratio": naive_nodes / ours_nodes},
        "browser_switch": browser,
        "command": "python -m bench.viewer " + " ".join(sys.argv[1:] if argv is None else argv),
    }
    write_results("viewer", results)
    return results


def _browser_times(viewer, bare, full) -> dict:
    """Switch-to-rendered-frame seconds in headless Chromium (software WebGL), ours vs the baseline,
    both drawing outline, centroids and edges (our region meshes hidden, as the baseline has none)."""
    viewer.set_visible(meshes=False)
    out = {}
    for label, server, show in (("ours", viewer.server, lambda: viewer.show(full)),
                                ("baseline", bare, lambda: naive_show(bare, full))):
        with screenshot.headless_page(f"http://127.0.0.1:{server.get_port()}/", 640, 400):
            client = screenshot.wait_for_client(server, timeout=120)
            client.get_render(400, 640, transport_format="png", timeout=300)  # page fully up
            out[f"{label}_s"] = float(np.median([_client_switch(server, client, show) for _ in range(2)]))
    out["speedup"] = out["baseline_s"] / out["ours_s"]
    return out


if __name__ == "__main__":
    main()
