"""``topokit view``: the interactive 3D connectome browser (atlas.viewer), or a PNG of it."""

from __future__ import annotations

import argparse

HELP = "browse the connectome, a preset or a graph file in 3D (viser), or save a PNG or a standalone HTML"

HOST_HELP = ("address to bind (default 127.0.0.1: this machine only). 0.0.0.0 exposes the viewer to "
             "every machine that can reach this port, with no authentication: use it only on a trusted "
             "network, or keep the default and forward the port (ssh -L 8080:127.0.0.1:8080 HOST)")


def _canonical(choices):
    """``--preset`` names as the docs and reports print them, in any case: NET-46, net-46, Net46, NET-Rand."""
    import re

    def key(name: str) -> str:
        return re.sub(r"[-_ ]", "", name.lower())

    known = {key(c): c for c in choices}
    return lambda name: known.get(key(name), name)


def register(subparsers) -> None:
    from atlas.viewer.scene import CAMERA_PRESETS, COLOR_BY, DEFAULT_THRESHOLD, READABLE_EDGES
    from atlas.viewer.views import PRESETS

    p = subparsers.add_parser(
        "view", help=HELP,
        description="Start the 3D connectome browser and print its URL (Ctrl-C stops it). With "
        "--screenshot, render the first view in headless Chromium, write the PNG and exit.")
    p.add_argument("graph_file", nargs="?", help="graph file (CSV matrix, edge list, GraphML) whose nodes "
                   "are Allen region acronyms, X_L for the left hemisphere (e.g. MOp_L); drawn unsigned, "
                   "coloured by strength; default: the whole shipped connectome (not with --preset)")
    sources = ["connectome", "both-hemispheres", *PRESETS, "netrand", "community", "candidate"]
    p.add_argument("--preset", choices=sources, type=_canonical(sources), metavar="{" + ",".join(sources) + "}",
                   help="start with this view (community: --height/--community; candidate: --rank; netrand: --seed)")
    p.add_argument("--height", type=float, default=0.8, help="link-community cut height, 0..1 (default 0.8, as the paper)")
    p.add_argument("--community", type=int, default=None, help="link community number, 1 = largest (default: the "
                   "largest with at most 60 regions; community 1 at h=0.8 holds 200 of the 213)")
    p.add_argument("--rank", type=int, default=1, help="topokit.select candidate rank, 1 = best (default 1)")
    p.add_argument("--seed", type=int, default=0, help="NET-Rand seed (default 0)")
    p.add_argument("--host", default="127.0.0.1", help=HOST_HELP)
    p.add_argument("--port", type=int, default=8080, help="port (default 8080; the next free one if taken; "
                   "0 = any free port)")
    p.add_argument("--threshold", type=float, default=None,
                   help=f"hide edges weaker than this, >= 0 (default {DEFAULT_THRESHOLD}, as in the paper, or for a view "
                   f"that would draw more than {READABLE_EDGES} edges at it, e.g. the whole connectome, the threshold of "
                   f"its {READABLE_EDGES} strongest; the slider shows more; 0 shows all)")
    p.add_argument("--color-by", choices=COLOR_BY, default=None, help="region colours (default: division, Allen's "
                   "anatomy, for the whole connectome and other graphs without layers; role, the network layers of "
                   "Wang et al., for NET-31/46/49, NET-Rand and select candidates)")
    p.add_argument("--camera", choices=CAMERA_PRESETS, default="oblique", help="initial camera")
    p.add_argument("--no-meshes", action="store_true", help="centroid spheres only")
    p.add_argument("--screenshot", metavar="OUT.png", help="write a PNG of the view and exit (renders in "
                   "headless Chromium on a private loopback port; --host/--port are not used)")
    p.add_argument("--html", metavar="OUT.html", help="write the view's 3D scene as one standalone HTML file "
                   "(opens in a browser without the viewer: orbit and zoom, no panel) and exit")
    p.add_argument("--size", default="1280x800", type=_size, help="screenshot size WIDTHxHEIGHT (default 1280x800)")
    p.set_defaults(run=run)


def _size(text: str) -> tuple[int, int]:
    try:
        width, height = (int(x) for x in text.lower().split("x"))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected WIDTHxHEIGHT such as 1280x800, got {text!r}") from None
    if not (16 <= width <= 8192 and 16 <= height <= 8192):
        raise argparse.ArgumentTypeError(f"size must be between 16 and 8192 pixels a side, got {text!r}")
    return width, height


def run(args) -> int:
    import threading

    from topokit.errors import ConstraintError

    from atlas.viewer import scene, screenshot, views
    from atlas.viewer.app import check_options, prepare
    from atlas.viewer.gui import serve_tabs
    from atlas.viewer.server import serve_until_interrupted, start_server, url_of

    if args.graph_file and args.preset:
        raise ConstraintError(f"give a graph file or --preset, not both (got {args.graph_file!r} and "
                              f"--preset {args.preset}); the panel switches between them once the viewer runs")
    if args.screenshot and args.html:
        raise ConstraintError("give --screenshot or --html, not both (run the command twice for both files)")
    check_options(scene.DEFAULT_THRESHOLD if args.threshold is None else args.threshold, args.color_by, args.camera)
    from brain_topokit.cli.checks import output_file

    for flag in ("--screenshot", "--html"):  # a missing or unwritable folder, or a folder given as the file
        if getattr(args, flag[2:]):
            output_file(getattr(args, flag[2:]), flag)
    source = args.preset or ("file" if args.graph_file else "connectome")
    if args.community is None and source == "community":
        args.community = views.readable_community(views.check_height(args.height))
    first = views.build(source, height=args.height, community_k=args.community, rank=args.rank, seed=args.seed,
                        path=args.graph_file)  # every check happens before a server starts
    if args.threshold is None:  # the paper's threshold, or fewer edges where it draws a hairball
        args.threshold = scene.readable_threshold(first.sources, first.targets, first.weights)
    if args.screenshot:
        path = screenshot.snapshot(first, args.screenshot, width=args.size[0], height=args.size[1], camera=args.camera,
                                   color_by=args.color_by, threshold=args.threshold, meshes=not args.no_meshes)
        print(f"wrote {path} ({first.name}: {first.n_nodes} regions, {first.n_edges} edges)")
        return 0
    if args.html:
        from atlas.viewer.export import export_html

        path = export_html(first, args.html, camera=args.camera, color_by=args.color_by, threshold=args.threshold,
                           meshes=not args.no_meshes)
        print(f"wrote {path} ({first.name}: {first.n_nodes} regions, {first.n_edges} edges)")
        return 0
    server = start_server(args.host, args.port)
    threading.Thread(target=prepare, args=(first,), daemon=True).start()  # while the first page loads
    serve_tabs(server, {"threshold": args.threshold, "color_by": args.color_by, "camera": args.camera,
                        "meshes": not args.no_meshes},
               initial=source, path=args.graph_file, height=args.height, community_k=args.community,
               rank=args.rank, seed=args.seed)
    serve_until_interrupted(server.stop, announce=f"topokit view: {first.name} at {url_of(server)}  "
                            "(each browser tab has its own view; Ctrl-C to stop)")
    print("topokit view: stopped")
    return 0
