"""Viewer drawing speed: ours next to the scene construction of the viewer before issue 16.

Ours draws the whole connectome as a handful of scene nodes (a hemisphere light in place of
viser's environment map, outline, batched centroid spheres, one merged region mesh with vertex
colours at a lower level of detail, one line-segments object and one batched mesh of arrowheads). The legacy scene is what the viewer built before: the same
outline, viser's default environment map, spheres of 320 faces, one translucent mesh per region at full detail (213 of them) and one
line-segments object. Both are timed on a loopback server (scene nodes, faces, seconds to build
and send) and, with ``--browser``, in headless Chromium (software WebGL): seconds from a view
switch, and from a threshold change, to a stable picture (two consecutive renders agree), next to
the time to a stable picture when nothing changed (the cost of rendering the scene itself).

``--cold-start`` times what a person waits for instead: ``topokit view`` launched as a new process,
a headless Chromium page (1280 x 800) opened as soon as it prints its URL, until the panel's status
line is up and two page screenshots in a row agree (a stable picture); with ``--baseline REV`` the
same for the code at git revision ``REV`` (a temporary worktree), runs alternating, each code run
once unmeasured first (Python's and numba's caches filled, as on a second launch). Written to
``bench/results/viewer_cold_start.json``.

    python -m bench.viewer [--repeats 3] [--browser]
    python -m bench.viewer --cold-start [--baseline REV] [--repeats 3]
"""

from __future__ import annotations

import argparse
import contextlib
import io
import os
import queue
import statistics
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

import numpy as np
import trimesh

from atlas.viewer import app, scene, screenshot, views
from atlas.viewer.app import Viewer
from bench._common import repeat_seconds, write_results

SIZE = (400, 640)  # rendered height, width
COLD_SIZE = (1280, 800)  # width, height of the cold-start page
LAUNCH = "from brain_topokit.cli.main import main; raise SystemExit(main())"


class LegacyScene:
    """The scene construction of the viewer before issue 16, kept here as the baseline."""

    def __init__(self, server):
        self.server = server
        vertices, faces = app._world_mesh(None)
        server.scene.add_mesh_simple("/legacy_brain", vertices, faces, color=app.OUTLINE_COLOR,
                                     opacity=app.OUTLINE_OPACITY, side="back", cast_shadow=False, receive_shadow=False)

    def show(self, view: views.View, threshold: float = scene.DEFAULT_THRESHOLD) -> dict:
        s = self.server.scene
        s.remove_by_name("/legacy")
        s.add_frame("/legacy", show_axes=False)
        places = views.placement(view.nodes, view.roles)
        self.positions = scene.ccf_to_world(places[["ap", "dv", "ml"]].to_numpy())
        colors = scene.region_colors(places, "role")
        sphere = trimesh.creation.icosphere(subdivisions=2, radius=app.SPHERE_RADIUS_MM)
        vertices, faces = sphere.vertices.astype(np.float32), sphere.faces.astype(np.uint32)
        s.add_batched_meshes_simple("/legacy/centroids", vertices, faces, np.tile([1.0, 0, 0, 0], (len(colors), 1)),
                                    self.positions, batched_colors=colors, lod="off", cast_shadow=False,
                                    receive_shadow=False)
        n_faces = 0
        for node, acronym, side, color in zip(places.node, places.acronym, places.hemisphere, colors):
            vertices, faces = app._world_mesh(acronym, side)
            n_faces += len(faces)
            s.add_mesh_simple(f"/legacy/meshes/{node}", vertices, faces, color=tuple(int(c) for c in color),
                              opacity=app.REGION_OPACITY, cast_shadow=False, receive_shadow=False)
        self.view = view
        self.set_threshold(threshold)
        return {"scene_nodes": 2 + len(places) + 2, "mesh_faces": n_faces}

    def set_threshold(self, threshold: float) -> None:
        v = self.view
        geom = scene.edge_geometry(self.positions, v.sources, v.targets, v.weights, None, threshold)
        self.server.scene.add_line_segments("/legacy/edges", geom.points, geom.segment_colors, thickness=2.0,
                                            thickness_units="screen")
        self.server.flush()


def _stable_seconds(client, action) -> float:
    """Seconds from starting ``action()`` to a stable rendered frame in the client."""
    t0 = time.perf_counter()
    action()
    screenshot.settled_render(client, SIZE[1], SIZE[0], timeout=600)
    return time.perf_counter() - t0


def _browser(label: str, server, show, threshold, repeats: int) -> dict:
    """Median seconds to a stable picture after showing the connectome, after a threshold change, and
    with no change at all (the floor: two renders of the scene as it stands)."""
    with screenshot.headless_page(f"http://127.0.0.1:{server.get_port()}/", SIZE[1], SIZE[0]):
        client = screenshot.wait_for_client(server, timeout=120)
        client.get_render(*SIZE, transport_format="png", timeout=600)  # the page is up
        first = [_stable_seconds(client, show) for _ in range(repeats)]
        steps = [0.5 if k % 2 == 0 else 0.05 for k in range(repeats)]
        change = [_stable_seconds(client, lambda t=t: threshold(t)) for t in steps]
        idle = [_stable_seconds(client, lambda: None) for _ in range(repeats)]
    return {f"{label}_connectome_s": statistics.median(first), f"{label}_threshold_s": statistics.median(change),
            f"{label}_unchanged_s": statistics.median(idle)}


def _url_of(proc, out: queue.Queue) -> None:
    for line in proc.stdout:
        if " at http://" in line:
            out.put(line.split(" at ", 1)[1].split()[0])
            return


def cold_start(code: Path, timeout: float = 300.0) -> dict:
    """Seconds from launching ``topokit view`` (the code in folder ``code``) to its URL printed, to
    the panel's status line in the page, and to a stable picture (the first of two screenshots in a
    row that agree has returned)."""
    import numpy as np
    from PIL import Image

    t0 = time.perf_counter()
    proc = subprocess.Popen([sys.executable, "-c", LAUNCH, "view", "--port", "0"], cwd=code, text=True,
                            stdout=subprocess.PIPE, stderr=subprocess.DEVNULL,
                            env={**os.environ, "PYTHONPATH": str(code)})
    try:
        found: queue.Queue = queue.Queue()
        threading.Thread(target=_url_of, args=(proc, found), daemon=True).start()
        url = found.get(timeout=timeout)
        url_s = time.perf_counter() - t0
        with screenshot.headless_page(url, *COLD_SIZE) as page:
            page.get_by_text("connectome: 213 regions").wait_for(timeout=1000 * timeout)
            panel_s = time.perf_counter() - t0
            previous, shot_s = None, None
            while time.perf_counter() - t0 < timeout:
                image = np.asarray(Image.open(io.BytesIO(page.screenshot())).convert("RGB"), np.int16)
                taken = time.perf_counter() - t0  # the frame is on the page once its screenshot returns
                if previous is not None and np.abs(image - previous).mean() < 1.0 \
                        and screenshot.content_fraction(image) > 0.05:
                    break
                previous, shot_s = image, taken
                time.sleep(0.25)
        return {"url_s": url_s, "panel_s": panel_s, "stable_s": shot_s}
    finally:
        proc.terminate()
        proc.wait(30)


@contextlib.contextmanager
def _worktree(revision: str):
    """A temporary git worktree of ``revision`` (removed afterwards)."""
    root = Path(__file__).resolve().parent.parent
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "baseline"
        subprocess.run(["git", "-C", str(root), "worktree", "add", "--detach", str(path), revision], check=True,
                       capture_output=True)
        try:
            yield path
        finally:
            subprocess.run(["git", "-C", str(root), "worktree", "remove", "--force", str(path)], check=True)


def cold_starts(baseline: str | None, repeats: int) -> dict:
    """:func:`cold_start` of this checkout (and of ``baseline``), alternating, medians and every run."""
    ours = Path(__file__).resolve().parent.parent
    with _worktree(baseline) if baseline else contextlib.nullcontext() as theirs:
        codes = {"ours": ours, **({"baseline": theirs} if baseline else {})}
        for code in codes.values():
            cold_start(code)  # unmeasured: compiles the .pyc and numba caches of that checkout
        runs = {label: [] for label in codes}
        for _ in range(repeats):
            for label, code in codes.items():
                runs[label].append(cold_start(code))
    result = {label: {key: statistics.median(r[key] for r in rs) for key in rs[0]} | {"runs": rs}
              for label, rs in runs.items()}
    return {"size": "x".join(map(str, COLD_SIZE)), "baseline_revision": baseline, **result}


def main(argv=None) -> dict:
    parser = argparse.ArgumentParser(prog="python -m bench.viewer", description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--browser", action="store_true", help="also time stable pictures in headless Chromium")
    parser.add_argument("--cold-start", action="store_true", help="time topokit view from launch to a stable picture")
    parser.add_argument("--baseline", metavar="REV", help="with --cold-start: also the code at this git revision")
    args = parser.parse_args(argv)
    command = "python -m bench.viewer " + " ".join(sys.argv[1:] if argv is None else argv)
    if args.cold_start:
        results = {**cold_starts(args.baseline, args.repeats), "command": command}
        write_results("viewer_cold_start", results)
        return results

    import viser

    full = views.connectome()
    viewer = Viewer.start(port=0, quiet=True)
    bare = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
    legacy = LegacyScene(bare)
    try:
        per_view = {}
        for source in views.SOURCES:
            t0 = time.perf_counter()
            view = views.build(source)
            build_s = time.perf_counter() - t0  # first build: computes and caches the view
            switch_s = statistics.median(viewer.show(view) for _ in range(args.repeats))
            per_view[source] = {"name": view.name, **viewer.scene_counts(), "first_build_s": build_s,
                                "switch_s": switch_s}
        ours_s = statistics.median(repeat_seconds(lambda: viewer.show(full), args.repeats))
        ours = viewer.scene_counts()
        legacy_s = statistics.median(repeat_seconds(lambda: legacy.show(full), args.repeats))
        legacy_counts = legacy.show(full)
        server_side = {"ours_s": ours_s, "ours_scene_nodes": ours["scene_nodes"], "ours_mesh_faces": ours["mesh_faces"],
                       "legacy_s": legacy_s, "legacy_scene_nodes": legacy_counts["scene_nodes"],
                       "legacy_mesh_faces": legacy_counts["mesh_faces"]}
        browser = None
        if args.browser:
            bare.scene.remove_by_name("/legacy")
            viewer._remove("/regions/", "/edges/")
            browser = {**_browser("ours", viewer.server, lambda: viewer.show(full), viewer.set_threshold, args.repeats),
                       **_browser("legacy", bare, lambda: legacy.show(full), legacy.set_threshold, args.repeats)}
            browser["connectome_speedup"] = browser["legacy_connectome_s"] / browser["ours_connectome_s"]
            browser["threshold_speedup"] = browser["legacy_threshold_s"] / browser["ours_threshold_s"]
    finally:
        viewer.stop()
        bare.stop()
    results = {"views": per_view, "connectome_server": server_side, "browser_stable_picture": browser,
               "command": command}
    write_results("viewer", results)
    return results


if __name__ == "__main__":
    main()
