"""The shipped Oh et al. 2014 connectome, region table, roles and CCF meshes.

Expected numbers come from outside the code: the counts stated in ../shared/data/README.md (taken
from the published matrices), anatomy (CP projects to SNr, not back), the paper's NET lists, and the
raw CSV files themselves where ../shared/data exists.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from topokit.errors import ConstraintError, UnknownNameError

import atlas
from atlas.connectome import DATA
from tests.support.paths import ROOT


def test_213_regions_in_matrix_order(connectome):
    table = atlas.regions()
    assert len(table) == 213 == connectome.graph.n_nodes
    assert list(table.acronym) == list(connectome.graph.nodes)
    assert list(table.acronym) == sorted(table.acronym)  # the published matrices are sorted
    assert table.structure_id.is_unique and table.acronym.is_unique


def test_division_counts_match_the_structure_table():
    # Counts from connectivity_matrix_structures_295_with_domains.csv (data README).
    expected = {"Isocortex": 38, "OLF": 11, "HPF": 11, "CTXsp": 7, "STR": 12, "PAL": 8, "TH": 35,
                "HY": 20, "MB": 21, "P": 13, "MY": 25, "CB": 12}
    assert atlas.regions().division.value_counts().to_dict() == expected


def test_nonzero_cell_counts(connectome):
    assert connectome.graph.adjacency.nnz == 16_954  # diagonal included
    assert connectome.graph.n_self_loops > 0
    assert atlas.load_connectome("contra").graph.adjacency.nnz == 15_868
    assert atlas.load_connectome("ipsi", self_loops=False).graph.n_self_loops == 0


def test_pvalue_rule_counts_match_oh2014():
    assert atlas.load_connectome("ipsi", "pvalue", alpha=0.05).graph.n_edges == 3_123
    assert atlas.load_connectome("contra", "pvalue", alpha=0.05).graph.n_edges == 2_451
    assert atlas.load_connectome("both", "pvalue", alpha=0.05).graph.n_edges == 3_123 + 2_451


def test_weight_rule_is_a_threshold(connectome):
    w = connectome.graph.adjacency.toarray()
    for threshold in (0.01, 0.1, 1.0):
        strong = atlas.load_connectome("ipsi", "weight", min_weight=threshold).graph
        assert strong.n_edges == int((w >= threshold).sum())


def test_rows_are_sources(connectome):
    g = connectome.graph
    assert g.weight("CP", "SNr") > 0  # the striatonigral projection
    assert g.weight("SNr", "CP") == 0  # SNr does not project back to the striatum


def test_pvalues_absent_exactly_where_weight_is_zero():
    for side in ("ipsi", "contra"):
        c = atlas.load_connectome(side)
        w = c.graph.adjacency.toarray()
        assert np.array_equal(np.isnan(c.pvalues), w == 0)
        present = c.pvalues[~np.isnan(c.pvalues)]
        assert ((present >= 0) & (present <= 1)).all()


def test_shipped_matrices_equal_the_raw_csvs(shared_data):
    for side in ("ipsi", "contra"):
        w = pd.read_csv(shared_data / "oh2014" / f"W_{side}.csv", index_col=0)
        p = pd.read_csv(shared_data / "oh2014" / f"PValue_{side}.csv", index_col=0)
        c = atlas.load_connectome(side)
        assert list(w.index) == list(c.graph.nodes)
        np.testing.assert_array_equal(c.graph.adjacency.toarray(), w.to_numpy())
        raw_p = p.to_numpy(float)
        assert np.array_equal(np.isinf(raw_p), w.to_numpy() == 0)  # the raw files mark "absent" by +inf
        np.testing.assert_array_equal(np.isnan(c.pvalues), np.isinf(raw_p))
        np.testing.assert_array_equal(c.pvalues[np.isfinite(raw_p)], raw_p[np.isfinite(raw_p)])


def test_both_hemispheres_graph():
    both = atlas.load_connectome("both")
    assert both.graph.n_nodes == 426
    assert both.graph.nodes[213] == "AAA_L"
    a = both.graph.adjacency.toarray()
    assert not a[213:].any()  # no injections in the left hemisphere
    np.testing.assert_array_equal(a[:213, :213], atlas.load_connectome("ipsi").graph.adjacency.toarray())
    np.testing.assert_array_equal(a[:213, 213:], atlas.load_connectome("contra").graph.adjacency.toarray())
    assert both.pvalues.shape == (213, 426)


def test_subgraph_by_acronyms(connectome):
    sub = connectome.subgraph(["SNr", "CP", "MOp"])
    assert sub.graph.nodes == ("SNr", "CP", "MOp")
    assert list(sub.regions.acronym) == ["SNr", "CP", "MOp"]
    full = connectome.graph.adjacency.toarray()
    i = [connectome.graph.index(a) for a in ("SNr", "CP", "MOp")]
    np.testing.assert_array_equal(sub.graph.adjacency.toarray(), full[np.ix_(i, i)])
    np.testing.assert_array_equal(sub.pvalues, connectome.pvalues[np.ix_(i, i)])
    assert sub.graph.roles == ("memory", "memory", "motor")


def test_unknown_acronym_suggests_case_insensitive_match_first(connectome):
    with pytest.raises(UnknownNameError, match=r"'MOP'; did you mean 'MOp'") as info:
        connectome.subgraph(["MOP"])
    assert info.value.suggestions[0] == "MOp"
    with pytest.raises(UnknownNameError, match="'VISp'"):
        atlas.resolve_acronyms(["visp"])
    assert atlas.resolve_acronyms("MOp") == ["MOp"]  # one acronym, not its letters


def test_bad_loader_arguments_raise_our_errors():
    with pytest.raises(UnknownNameError, match="'ipsi'"):
        atlas.load_connectome("ipsilateral")
    with pytest.raises(UnknownNameError, match="'pvalue'"):
        atlas.load_connectome("ipsi", "pvalues")
    with pytest.raises(ConstraintError, match="min_weight"):
        atlas.load_connectome("ipsi", "weight")
    with pytest.raises(ConstraintError, match="alpha"):
        atlas.load_connectome("ipsi", "pvalue", alpha=0)


# -- roles -------------------------------------------------------------------------------------
def test_paper_role_examples():
    role = dict(zip(*atlas.regions()[["acronym", "role"]].to_numpy().T))
    for a in ("SSp-bfd", "SSp-m", "VISp", "AUDp", "AOB"):
        assert role[a] == "sensory", a
    for a in ("MOp", "DN", "V"):
        assert role[a] == "motor", a
    for a in ("CA1", "CA3", "DG", "CP", "ACB", "GPe", "GPi", "STN", "SNr"):
        assert role[a] == "memory", a
    assert set(role.values()) == {"sensory", "memory", "motor", "other"}


@pytest.mark.parametrize("net", [31, 46, 49])
def test_paper_networks_inputs_are_sensory_and_outputs_motor(net):
    role = dict(zip(*atlas.regions()[["acronym", "role"]].to_numpy().T))
    table = pd.read_csv(DATA / "bt_snn" / f"Circuit-{net}_regions.csv")
    assert {role[a] for a in table.acronym[table.input == 1]} == {"sensory"}
    assert {role[a] for a in table.acronym[table.output == 1]} == {"motor"}
    assert "motor" not in {role[a] for a in table.acronym[table.intermediate == 1]}


def test_roles_are_overridable():
    table = atlas.regions(roles={"CL": "other", "PO": "sensory"})
    role = dict(zip(table.acronym, table.role))
    assert role["CL"] == "other" and role["PO"] == "sensory"
    c = atlas.load_connectome(role_rule=lambda acronym, division: "motor" if division == "CB" else "other")
    assert c.graph.role_of("DN") == "motor" and c.graph.role_of("MOp") == "other"
    with pytest.raises(UnknownNameError, match="'sensory'"):
        atlas.regions(roles={"CL": "sensor"})
    with pytest.raises(UnknownNameError, match="'CL'"):
        atlas.regions(roles={"cl": "other"})


# -- meshes ------------------------------------------------------------------------------------
def _centroid(row, side):
    return np.array([row[f"ap_um_{side}"], row[f"dv_um_{side}"], row[f"ml_um_{side}"]])


def test_every_region_has_a_mesh_containing_its_centroids():
    for row in atlas.regions().to_dict("records"):
        for side in ("right", "left"):
            mesh = atlas.region_mesh(row["acronym"], side)
            assert len(mesh.faces) >= 100, row["acronym"]
            lo, hi = mesh.bounds
            c = _centroid(row, side)
            assert ((lo <= c) & (c <= hi)).all(), (row["acronym"], side, c, lo, hi)
        assert row["ml_um_right"] > atlas.MIDLINE_ML_UM > row["ml_um_left"], row["acronym"]


def test_hemisphere_split_at_the_midline():
    for acronym in ("CP", "ACAd", "MOp"):  # ACAd touches the midline, CP and MOp do not
        right, left = atlas.region_mesh(acronym, "right"), atlas.region_mesh(acronym, "left")
        assert right.vertices[:, 2].min() >= 5700 and left.vertices[:, 2].max() <= 5700, acronym
        assert right.is_watertight and left.is_watertight, acronym  # the midline cut is capped
        both = atlas.region_mesh(acronym, "both")
        assert both.volume == pytest.approx(right.volume + left.volume)
        np.testing.assert_array_equal(both.bounds, [np.minimum(right.bounds[0], left.bounds[0]),
                                                    np.maximum(right.bounds[1], left.bounds[1])])
    acad = atlas.region_mesh("ACAd", "right")
    assert acad.vertices[:, 2].min() == 5700  # cut exactly on the midline
    assert acad.volume == pytest.approx(atlas.region_mesh("ACAd", "left").volume, rel=0.1)  # near-symmetric
    assert atlas.brain_outline("right").volume == pytest.approx(atlas.brain_outline().volume / 2, rel=0.02)


def test_sub_parts_share_the_sub_mesh_and_meshes_are_copies():
    a, b = atlas.region_mesh("SUBd", "both"), atlas.region_mesh("SUBv", "both")
    np.testing.assert_array_equal(a.vertices, b.vertices)
    a.vertices[:] = 0  # a caller's edits never reach the cache
    assert atlas.region_mesh("SUBd", "both").vertices.any()
    assert atlas.region_mesh("MOp").metadata["acronym"] == "MOp"


def test_brain_outline_encloses_every_region():
    lo, hi = atlas.brain_outline().bounds
    assert (hi - lo > [12000, 7000, 10000]).all()  # mouse brain: ~13.2 x 8 x 11.4 mm box
    for acronym in ("MOB", "PYR", "CP", "SCs"):
        rlo, rhi = atlas.region_mesh(acronym, "both").bounds
        assert (rlo >= lo - 50).all() and (rhi <= hi + 50).all(), acronym
    with pytest.raises(UnknownNameError, match="'right'"):
        atlas.brain_outline("rigth")


def test_decimated_meshes_stay_close_to_the_originals(shared_data):
    import trimesh

    folder = shared_data / "ccf" / "meshes"
    index = pd.read_csv(folder / "index.csv").set_index("structure_id")
    table = atlas.mesh_table()
    for sid in (672, 382, 423, 126, 997):  # CP, CA1, CA2 (the worst volume change), PVp (obj), root
        raw = trimesh.load(folder / index.loc[sid, "file"], force="mesh", process=False)
        assert (table[table.structure_id == sid].n_faces_original == len(raw.faces)).all()
        shipped = atlas.brain_outline() if sid == 997 else atlas.region_mesh(
            atlas.regions().set_index("mesh_id").loc[sid, "acronym"], "both")
        np.testing.assert_allclose(shipped.bounds, raw.bounds, atol=25)
        assert shipped.volume == pytest.approx(raw.volume, rel=0.02)


def test_shipped_data_is_small():
    total = sum(p.stat().st_size for p in Path(str(DATA)).rglob("*") if p.is_file())
    assert total <= 15e6


def test_both_hemispheres_subgraph_keeps_the_left_copies():
    both = atlas.load_connectome("both")
    sub = both.subgraph(["CP", "SNr"])
    assert sub.graph.nodes == ("CP", "SNr", "CP_L", "SNr_L")
    i = [both.graph.index(a) for a in sub.graph.nodes]
    np.testing.assert_array_equal(sub.graph.adjacency.toarray(), both.graph.adjacency.toarray()[np.ix_(i, i)])
    np.testing.assert_array_equal(sub.pvalues, both.pvalues[np.ix_(i[:2], i)])


def test_edge_table(connectome):
    frame = connectome.to_frame()
    assert len(frame) == 16_954
    assert frame.p_value.notna().all()  # every edge has a measured p-value
    row = frame[(frame.source == "CP") & (frame.target == "SNr")].iloc[0]
    assert row.weight == connectome.graph.weight("CP", "SNr") and row.source_role == "memory"
    assert (frame.p_value < 0.05).sum() == 3_123


def test_build_script_reproduces_the_shipped_files(tmp_path, shared_data):
    """Provenance: the maintainer script rebuilds atlas/data byte for byte from ../shared/data."""
    import subprocess
    import sys

    pytest.importorskip("fast_simplification")
    subprocess.run([sys.executable, str(ROOT / "tools" / "build_atlas_data.py"), "--shared", str(shared_data),
                    "--out", str(tmp_path)], check=True, capture_output=True)
    shipped = Path(str(DATA))
    # atlas/data/elegans comes from another script (tools/build_elegans_data.py, from the cect wheel)
    names = sorted(p.relative_to(shipped) for p in shipped.rglob("*")
                   if p.is_file() and p.relative_to(shipped).parts[0] != "elegans")
    assert names == sorted(p.relative_to(tmp_path) for p in tmp_path.rglob("*") if p.is_file())
    for name in names:
        assert (tmp_path / name).read_bytes() == (shipped / name).read_bytes(), name
