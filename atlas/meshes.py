"""CCF v3 (2017) triangle meshes of the 213 Oh et al. 2014 regions and the whole-brain outline.

Coordinates are CCF micrometres with axes (AP, DV, ML): anterior -> posterior, dorsal -> ventral,
left -> right, midline at ML = 5700 um (Wang Q et al. 2020, Cell 181:936). Allen's meshes cover both
hemispheres. The build cuts each at the midline into a right half (ML >= 5700, the side of the
Oh 2014 injections, "ipsi") and a left half, each closed by a planar cap on the midline, so
``hemisphere="right"`` or ``"left"`` is a closed surface wherever the Allen mesh is; ``"both"`` is
the two halves together.

The shipped meshes are decimated by ``tools/build_atlas_data.py`` (quadric edge collapse,
fast-simplification); see ``mesh_table()`` for the faces kept per structure. SUBd and SUBv do not
exist in CCF 2017: both are drawn with the mesh of SUB (structure 502).
"""

from __future__ import annotations

from functools import lru_cache
from typing import TYPE_CHECKING

import numpy as np
import pandas as pd

from atlas.connectome import DATA, _region_table, resolve_acronyms
from topokit.errors import UnknownNameError
from topokit.validation import check_choice

if TYPE_CHECKING:  # trimesh is imported on first use: it costs 0.4 s
    import trimesh

MIDLINE_ML_UM = 5700.0
OUTLINE_ID = 997  # "root": the whole brain
MESH_HEMISPHERES = ("right", "left", "both")


@lru_cache(maxsize=1)
def _packed() -> dict[str, np.ndarray]:
    with (DATA / "ccf_meshes.npz").open("rb") as fh, np.load(fh, allow_pickle=False) as npz:
        return {k: npz[k] for k in npz.files}


def mesh_table() -> pd.DataFrame:
    """One row per shipped half mesh: structure id, side, shipped vertex/face counts and the faces
    of the original (bilateral) Allen mesh."""
    p = _packed()
    return pd.DataFrame({
        "structure_id": p["structure_id"],
        "side": p["side"],
        "n_vertices": np.diff(p["vertex_start"]),
        "n_faces": np.diff(p["face_start"]),
        "n_faces_original": p["n_faces_original"],
    })


@lru_cache(maxsize=None)
def _arrays(structure_id: int, hemisphere: str) -> tuple[np.ndarray, np.ndarray]:
    p = _packed()
    if hemisphere == "both":
        (rv, rf), (lv, lf) = _arrays(structure_id, "right"), _arrays(structure_id, "left")
        vertices, faces = np.vstack([rv, lv]), np.vstack([rf, lf + len(rv)])
    else:
        k = np.flatnonzero((p["structure_id"] == structure_id) & (p["side"] == hemisphere))
        if not len(k):
            raise UnknownNameError("mesh structure id", str(structure_id), sorted(set(map(str, p["structure_id"]))))
        k = int(k[0])
        v0, v1 = p["vertex_start"][k : k + 2]
        f0, f1 = p["face_start"][k : k + 2]
        vertices = float(p["origin_um"]) + p["vertices"][v0:v1].astype(np.float64) * float(p["quantum_um"])
        faces = p["faces"][f0:f1].astype(np.int64)
    vertices.setflags(write=False)
    faces.setflags(write=False)
    return vertices, faces


def _mesh(structure_id: int, hemisphere: str, metadata: dict) -> trimesh.Trimesh:
    import trimesh

    check_choice("mesh hemisphere", hemisphere, MESH_HEMISPHERES)
    vertices, faces = _arrays(structure_id, hemisphere)
    mesh = trimesh.Trimesh(vertices.copy(), faces.copy(), process=False)
    mesh.metadata.update(metadata, structure_id=structure_id, hemisphere=hemisphere, units="um",
                         axes=("AP", "DV", "ML"))
    return mesh


@lru_cache(maxsize=1)
def _region_meshes() -> dict[str, dict]:
    table = _region_table()
    return {a: {"mesh_id": int(m), "acronym": a, "name": n, "color_hex": c}
            for a, m, n, c in zip(table.acronym, table.mesh_id, table.name, table.color_hex)}


def region_mesh(acronym: str, hemisphere: str = "right") -> trimesh.Trimesh:
    """The CCF mesh of one of the 213 regions, in CCF um (AP, DV, ML); a fresh copy per call.

    ``hemisphere``: ``right`` (ML >= 5700, where the Oh 2014 injections were), ``left`` or ``both``.
    """
    (acronym,) = resolve_acronyms([acronym])
    info = dict(_region_meshes()[acronym])
    return _mesh(info.pop("mesh_id"), hemisphere, info)


def brain_outline(hemisphere: str = "both") -> trimesh.Trimesh:
    """The whole-brain surface (CCF structure 997, "root"), in CCF um (AP, DV, ML)."""
    return _mesh(OUTLINE_ID, hemisphere, {"acronym": "root", "name": "Whole brain", "color_hex": "B0B0B0"})
