"""End to end: every recipe of the stage issues (real assets) and every sample recipe is
mixed with all its clips, written, validated, imported by Blender, and its report is
within the bounds the stage issues set."""

import json

import numpy as np
import pytest
from scipy.spatial import cKDTree

from conftest import REAL_MIXES, ROOT, mixed, mixed_sample, sample_marks, validate
from skinmixer import save
from skinmixer.gltf import read
from skinmixer.metrics import model_mesh_metrics, weight_metrics
from skinmixer.skinning import pose
from skinmixer.transfer import weight_map

SAMPLE_RECIPES = sorted(p.name[:-len(".mix.json")] for p in (ROOT / "sample_assets").glob("*.mix.json"))
CASES = ([pytest.param(f"real:{n}", marks=pytest.mark.slow) for n in sorted(REAL_MIXES)]
         + [pytest.param(f"sample:{n}", marks=sample_marks(n)) for n in SAMPLE_RECIPES])
_cache = {}


@pytest.fixture(params=CASES)
def written(request, tmp_path_factory):
    """(result, path of the written glb) of one case: the session's shared mix, written once."""
    case = request.param
    if case not in _cache:
        kind, name = case.split(":")
        r = mixed(name) if kind == "real" else mixed_sample(name)
        path = tmp_path_factory.mktemp("e2e") / f"{name}.glb"
        save(r.model, path)
        _cache[case] = (r, path)
    return _cache[case]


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
            rel = 0.1 if key == "junction_edge_ratio" else 1e-3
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
    w = weight_metrics(back, {n: plan.models[n] for n in s.models}, {n: weight_map(plan, n) for n in s.models})
    assert w["max_influences"] == r.report["weights"]["max_influences"] <= 4
    assert w["preserved_weight_l1"] < 1e-6


_reports = {}


def test_output_validates(written):
    path = str(written[1])
    if path not in _reports:
        # One validator start for every case written so far (after the tests above wrote them).
        todo = [str(p) for _, p in _cache.values() if str(p) not in _reports]
        _reports.update((rep["file"], rep) for rep in validate(*todo))
    rep = _reports[path]
    errors = [m for m in rep["messages"] if m["severity"] == 0]
    assert rep["errors"] == 0, f"{rep['file']}: {errors[:5]}"


_blender_infos = {}


def test_blender_imports_it_with_every_clip(written):
    from test_blender import _blender_many
    r, path = written
    clip = r.model.clips[0].name
    if path not in _blender_infos:
        # One Blender start for every case written so far (after the tests above wrote them).
        todo = [(p, p.with_suffix(".blender.json"), res.model.clips[0].name, 0.3)
                for res, p in _cache.values() if p not in _blender_infos]
        _blender_infos.update(_blender_many(todo))
    info = _blender_infos[path]
    assert isinstance(info, dict), info
    assert set(info["bones"]) == set(r.model.skeleton.names)
    assert all(any(a.startswith(c.name) for a in info["actions"]) for c in r.model.clips)
    ours = pose(r.model, clip, 0.3)
    theirs = np.array(info["posed"])
    diag = np.linalg.norm(np.ptp(ours, axis=0))
    assert cKDTree(ours).query(theirs)[0].max() / diag < 1e-4


_godot_seen = {}


def test_godot_imports_it_with_every_clip(written, tmp_path_factory):
    """Godot 3 (a real engine, headless) imports the output: the same bones in the same order
    with the same parents, every clip with its length, and every joint's world transform at
    two times per clip within 1e-4 (of the diagonal, for positions) of our own evaluation."""
    from godot_client import GODOT_SUMMARY, compare, godot_import
    r, path = written
    if path not in _godot_seen:
        # One Godot project and import for every case written so far.
        todo = [p for _, p in _cache.values() if p not in _godot_seen]
        _godot_seen.update(zip(todo, godot_import(todo, tmp_path_factory.mktemp("godot"))))
    found = compare(path, _godot_seen[path])
    GODOT_SUMMARY.append((path.name, found))
    assert found["bones"] == r.model.skeleton.n_joints and found["clips"] == len(r.model.clips)
    assert found["worst"] < 1e-4, found
