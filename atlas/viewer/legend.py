"""The legend of what a viewer draws: region colours, edge colours, direction, as HTML (the panel's
and the exported page's)."""

from __future__ import annotations

from atlas.viewer import scene


def _swatch(rgb, text: str) -> str:
    return (f'<span style="display:inline-block;width:0.8em;height:0.8em;background:{scene.rgb_to_hex(rgb)};'
            f'margin-right:0.3em;border-radius:2px"></span>{text}')


def legend_html(viewer) -> str:
    """The legend of what the viewer draws now: region colours, edge colours, direction."""
    v = viewer.view
    if v is None:
        return ""
    rows = [f"<b>Regions by {viewer.color_by}</b>"]
    if viewer.color_by == "allen":
        rows.append("each region in its Allen CCF colour")
    else:
        rows += [_swatch(rgb, name) for name, rgb in scene.region_legend(viewer.regions, viewer.color_by)]
    if viewer.color_by == "role":
        rows.append("<i>the network roles of Wang et al. 2024 (the SNN's input / hidden / motor layers), not "
                    "anatomy: colour by division for Allen's anatomy</i>")
    rows.append("<b>Edges</b>")
    lo, hi = max(viewer.threshold, scene.threshold_range(v.weights)[0]), viewer.drawn_summary()["strongest"]
    if viewer.selected is not None:
        node = viewer.selected.node
        rows += [_swatch(scene.FOCUS_COLORS["out"], f"out of {node}"), _swatch(scene.FOCUS_COLORS["in"], f"into {node}"),
                 _swatch(scene.DIM_COLOR, "other edges")]
    elif v.signs is None:
        stops = ", ".join(scene.rgb_to_hex(c) for c in scene.STRENGTH_MAP)
        rows += ["strength (log scale; the data has no signs)",
                 f'<div style="height:0.7em;background:linear-gradient(to right,{stops})"></div>'
                 f'<div style="display:flex;justify-content:space-between"><span>{lo:.3g}</span>'
                 f'<span>{hi:.3g}</span></div>']
    else:
        rows += [_swatch(scene.SIGN_COLORS[1], "excitatory"), _swatch(scene.SIGN_COLORS[-1], "inhibitory"),
                 f"fainter = weaker ({lo:.3g} to {hi:.3g}); {v.signs_legend}"]
    if v.context is not None:
        rows.append(_swatch(scene.DIM_COLOR, f"{v.context.name} (context, unsigned)"))
    rows.append("arrowhead at the target; A&rarr;B and B&rarr;A side by side")
    return '<div style="font-size:0.8em;line-height:1.35">' + "<br>".join(rows) + "</div>"
