"""Automatic contact (skinmixer.contact): a grafted part placed away from what it is grafted
on slides back until it touches, and says so; parts that touch stay where they are."""

import json

import igl
import numpy as np
import pytest

from conftest import ROOT, asset
from skinmixer.contact import part_surface
from skinmixer.geometry.edges import mean_edge_length
from skinmixer.gltf import read
from skinmixer.normalize import height
from skinmixer.pipeline import mix, plan_recipe
from skinmixer.recipe import RecipeError, load_recipe

SAMPLES = ROOT / "sample_assets"


def _tail(tmp_path, **dog):
    rec = json.loads((SAMPLES / "humanoid_tail.mix.json").read_text())
    rec["models"]["dog"].update(dog)
    for spec in rec["models"].values():
        spec["path"] = str(SAMPLES / spec["path"])
    return rec


def _away(rec):
    """An offset that takes the tail well behind the body: a quarter of the human's height."""
    plan = plan_recipe(rec)
    return [0.0, 0.0, -0.25 * height(plan.models["human"])]


def test_parts_that_touch_are_not_moved(tmp_path):
    assert plan_recipe(_tail(tmp_path)).contacts == []


def test_a_floating_tail_slides_back_until_it_touches(tmp_path):
    rec = _tail(tmp_path)
    rec["models"]["dog"]["offset"] = _away(rec)
    plan = plan_recipe(rec)
    assert len(plan.contacts) == 1
    c = plan.contacts[0]
    assert (c.donor, c.target) == ("dog", "human") and c.gap > 2 * c.edge
    # It comes back towards where the plain graft put it (the offset points -z).
    assert c.translation[2] > 0
    r = mix(dict(rec, animations="none"))
    codes = [w["code"] for w in r.report["warnings"]]
    assert "auto_contact" in codes and "floating_body" not in codes
    assert r.report["mesh"]["bodies"] == 1 and r.report["mesh"]["open_seam_edges"] == 0
    w = next(w for w in r.report["warnings"] if w["code"] == "auto_contact")
    assert np.allclose(w["translation"], c.translation) and "offset" in w["message"]


def test_contact_false_leaves_it_floating_and_says_so(tmp_path):
    rec = _tail(tmp_path, contact=False)
    rec["models"]["dog"]["offset"] = _away(rec)
    assert plan_recipe(rec).contacts == []
    r = mix(dict(rec, animations="none"))
    assert "floating_body" in [w["code"] for w in r.report["warnings"]]


def test_an_action_offset_moves_only_its_graft(tmp_path):
    rec = _tail(tmp_path, contact=False)
    off = _away(rec)
    a = plan_recipe(rec)
    rec["actions"][0]["offset"] = off
    b = plan_recipe(rec)
    moved = b.models["dog"].skeleton.bind_matrices[:, :3, 3] - a.models["dog"].skeleton.bind_matrices[:, :3, 3]
    tail = [b.models["dog"].skeleton.index(j) for j in ("tail_01",)]
    assert np.allclose(moved[tail], off)
    assert np.allclose(b.models["human"].mesh.positions, a.models["human"].mesh.positions)


def test_recipe_checks_contact_and_action_offset(tmp_path):
    rec = _tail(tmp_path, contact="yes")
    p = tmp_path / "r.mix.json"
    p.write_text(json.dumps(rec))
    with pytest.raises(RecipeError, match="contact: must be true or false"):
        load_recipe(p)
    rec = _tail(tmp_path)
    rec["actions"].append({"op": "remove", "target": "human:hand.l", "offset": [0, 0, 1]})
    p.write_text(json.dumps(rec))
    with pytest.raises(RecipeError, match="offset: only applies to replace and attach"):
        load_recipe(p)


def test_the_cut_is_the_border_of_the_kept_side():
    plan = plan_recipe(SAMPLES / "humanoid_tail.mix.json")
    dog = plan.models["dog"]
    faces, cut = part_surface(dog, plan.geometry["dog"])
    assert len(faces) and cut.any() and cut.sum() < 0.2 * len(np.unique(faces))


def test_the_cut_of_a_segmented_robot_is_beside_its_removed_pieces():
    """beetle_bot's pieces are rigid: no face spans the cut, so the cut is the kept vertices
    within one edge length of a removed piece."""
    m = read(asset("beetle_bot"))
    geometry = np.ones(m.skeleton.n_joints, dtype=bool)
    kids = m.skeleton.children()
    stack = [m.skeleton.index("middle_upper_leg.L")]
    while stack:
        j = stack.pop()
        geometry[j] = False
        stack += list(kids[j])
    faces, cut = part_surface(m, geometry)
    kept = np.unique(faces)
    assert 0 < cut.sum() < 0.5 * len(kept)
    removed = ~(m.skin.weight_on(geometry) >= 0.5)[m.mesh.triangles].any(axis=1)
    d2, _, _ = igl.point_mesh_squared_distance(m.mesh.positions[cut], m.mesh.positions, m.mesh.triangles[removed])
    assert np.sqrt(d2.max()) <= mean_edge_length(m.mesh.positions, faces) + 1e-9


def test_a_moved_replace_still_moves_exactly_in_its_own_clips():
    """A replace's fused joint pivots where the donor's joint went (offset or contact): the
    donor's part turns about its own joint in its own clips, so the far field stays exact
    (it was the offset over the diagonal, 0.13 on a deer-taur moved by contact)."""
    rec = json.loads((SAMPLES / "centaur.mix.json").read_text())
    for spec in rec["models"].values():
        spec["path"] = str(SAMPLES / spec["path"])
    donor = rec["actions"][0]["source"].split(":")[0]
    h = height(plan_recipe(rec).models[donor])
    rec["models"][donor]["offset"] = [0.0, 0.08 * h, 0.05 * h]
    clip = next(c.name for c in plan_recipe(rec).models[donor].clips)
    r = mix(dict(rec, animations=[f"{donor}:{clip}"]))
    assert r.report["animations"][0]["far_field_error"] < 1e-5


def test_wings_sunk_in_a_chest_are_not_floating():
    """Quaternius' wasp wings attached to the cyberpunk's chest: their roots sit inside the
    chest, no wing vertex near its surface. They are attached, not floating: no
    ``floating_body`` warning, one body (before: 3 bodies, 2 floating pieces)."""
    from conftest import ASSETS
    asset("quaternius/Wasp")
    asset("quaternius/cyberpunk_Character")
    rec = {"name": "wings", "animations": "none",
           "models": {"hum": {"path": str(ASSETS / "quaternius/cyberpunk_Character.glb")},
                      "wasp": {"path": str(ASSETS / "quaternius/Wasp.glb"), "scale": "auto"}},
           "actions": [{"op": "attach", "target": "hum:Chest", "source": "wasp:Wing.L"},
                       {"op": "attach", "target": "hum:Chest", "source": "wasp:Wing.R"}]}
    r = mix(rec)
    assert r.report["mesh"]["bodies"] == 1, r.report["mesh"]
    assert "floating_body" not in [w["code"] for w in r.report["warnings"]]


@pytest.mark.slow
def test_a_rigid_part_left_apart_by_the_fusion_is_moved_onto_its_target():
    """robot_expressive's arm on cesium_man (its pieces kept whole, so no cut loop): the
    contact before the fusion saw the arm within two edge lengths of the shoulder, but the
    shoulder's junction ends 1.6 voxels short of it, and the arm floated (``floating_body``,
    380 faces). The fused surface's check now moves a part with no cut loop by its nearest
    point onto its target's body and says so."""
    from conftest import mixed_still
    r = mixed_still("robot_arm_on_cesium")
    codes = [w["code"] for w in r.report["warnings"]]
    assert r.report["mesh"]["bodies"] == 1 and "floating_body" not in codes, r.report["mesh"]
    w = next(w for w in r.report["warnings"] if w["code"] == "auto_contact")
    assert w["model"] == "robot" and 0 < w["gap"] < np.linalg.norm(w["translation"])
