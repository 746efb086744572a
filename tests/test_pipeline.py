"""End to end: every recipe of the stage issues (real assets) and every sample recipe is
mixed with all its clips, written, validated, imported by Blender, and its report is
within the bounds the stage issues set."""

import json

import numpy as np
import pytest
from scipy.spatial import cKDTree

from conftest import REAL_MIXES, ROOT, assert_valid, mixed
from skinmixer import mix, save
from skinmixer.gltf import read
from skinmixer.metrics import model_mesh_metrics, weight_metrics
from skinmixer.skinning import pose

SAMPLE_RECIPES = sorted(p.name[:-len(".mix.json")] for p in (ROOT / "sample_assets").glob("*.mix.json"))
CASES = [f"real:{n}" for n in sorted(REAL_MIXES)] + [f"sample:{n}" for n in SAMPLE_RECIPES]
_cache = {}


@pytest.fixture(params=CASES)
def written(request, tmp_path_factory):
    """(result, path of the written glb) of one case, mixed once per session."""
    case = request.param
    if case not in _cache:
        kind, name = case.split(":")
        r = mixed(name) if kind == "real" else mix(ROOT / "sample_assets" / f"{name}.mix.json")
        path = tmp_path_factory.mktemp("e2e") / f"{name}.glb"
        save(r.model, path)
        _cache[case] = (r, path)
    return _cache[case]


def test_output_validates(written):
    assert_valid(written[1])


def test_report_is_within_the_stage_bounds(written):
    r, path = written
    rep = json.loads(json.dumps(r.report))                # the report must be plain JSON
    assert {"skeleton", "mesh", "weights", "animations", "timings_s"} <= set(rep)
    m = rep["mesh"]
    # Surface fusion: closed seam, no new holes or non-manifold edges, a graded, clean junction.
    assert m["open_seam_edges"] == 0 and m["non_manifold_edges_added"] == 0 and m["new_border_edges"] == 0
    assert m["boundary_loops_out"] == m["boundary_loops_surviving"]
    assert m["fallback_caps"] == 0
    assert 0.7 <= m["junction_edge_ratio"]["median"] <= 1.4 and m["junction_edge_ratio"]["p5"] > 0.35
    assert m["junction_min_angle_deg"]["median"] > 30 and m["junction_quad_ratio"] > 0.7
    # Weights: the artists' weights kept, at most 4 influences summing to 1.
    w = rep["weights"]
    assert w["max_influences"] <= 4 and w["max_sum_error"] < 1e-6 and w["preserved_weight_l1"] == 0
    # Animations: every input clip completed, the clip's own far field exact.
    assert len(rep["animations"]) == len(r.model.clips) > 0
    assert max(a["far_field_error"] for a in rep["animations"]) < 1e-5


def test_report_figures_hold_on_the_written_file_and_match_the_stage(written):
    """The mesh and weight figures, measured again on the glb as read back, are the report's;
    and they agree with what the stages say they did (a wrong metric or a wrong stage fails)."""
    r, path = written
    m, s, plan = r.report["mesh"], r.surface, r.plan
    back = read(path)
    inputs = {n: plan.models[n].mesh for n in s.models}
    again = model_mesh_metrics(back, inputs, s.facts["voxel"], plan.recipe.fusion)
    for key, value in again.items():
        if isinstance(value, dict):
            # The edge ratio's target is the nearest seam vertex's edge length: at a border
            # edge's midpoint both ends are nearest, and float32 rounding picks either.
            rel = 0.05 if key == "junction_edge_ratio" else 1e-3
            for k, v in value.items():
                assert v == pytest.approx(m[key][k], rel=rel, abs=1e-3), (key, k)
        else:
            assert value == m[key], key
    # Independent facts of the fusion stage.
    assert m["preserved_faces"] == m["preserved_faces_verbatim"] == int((s.face_model >= 0).sum())
    assert m["junction_faces"] == int((s.face_model < 0).sum())
    assert m["junction_quad_ratio"] >= 2 * s.facts["quad_pairs"] / m["junction_faces"] - 1e-12
    assert m["loops_paired"] + m["holes_opened"] >= m["loops_cut"]
    assert m["vertices"] == len(s.positions) and m["faces"] == len(s.triangles)
    # Weights, on the file: float32 rounding only.
    w = weight_metrics(back, {n: plan.models[n] for n in s.models}, {n: plan.bone_maps[n][0] for n in s.models})
    assert w["max_influences"] == r.report["weights"]["max_influences"] <= 4
    assert w["preserved_weight_l1"] < 1e-6


def test_blender_imports_it_with_every_clip(written, tmp_path):
    from test_blender import _blender
    r, path = written
    clip = r.model.clips[0].name
    info = _blender(path, tmp_path / "info.json", clip, 0.3)
    assert set(info["bones"]) == set(r.model.skeleton.names)
    assert all(any(a.startswith(c.name) for a in info["actions"]) for c in r.model.clips)
    ours = pose(r.model, clip, 0.3)
    theirs = np.array(info["posed"])
    diag = np.linalg.norm(np.ptp(ours, axis=0))
    assert cKDTree(ours).query(theirs)[0].max() / diag < 1e-4
