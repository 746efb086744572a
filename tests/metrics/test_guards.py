"""The report's warnings (skinmixer.metrics.guards): none on the clean mixes, each code on a
recipe (or a deliberately broken output) made to trigger it, and --strict exits 3."""

import copy
import json

import numpy as np
import pytest

from conftest import ASSETS, REAL_MIXES, ROOT, asset, mixed, mixed_sample, mixed_still
from skinmixer.cli import main
from skinmixer.metrics.guards import animation_warnings, mesh_warnings, motion_warnings
from skinmixer.metrics.mesh import junction_faces
from skinmixer.pipeline import mix
from skinmixer.report import animation_section, mesh_section

SAMPLES = ROOT / "sample_assets"


# Issue 16's bounds on completed motion, which most mixes do not meet yet: each is said (one
# warning listing the clips), and kept apart from the warnings a clean mix never gives.
MOTION = {"foot_slide", "foot_below_ground", "self_intersection"}


def _codes(report):
    return sorted({w["code"] for w in report["warnings"]})


def _clean(report):
    """The mix's warnings but issue 16's, which must be exactly what its clips' figures say."""
    motion = [w for w in report["warnings"] if w["code"] in MOTION]
    assert motion == motion_warnings(report["animations"])
    return [w for w in report["warnings"] if w["code"] not in MOTION]


@pytest.mark.parametrize("name", ["centaur", "winged_humanoid"])
def test_clean_sample_mixes_have_no_warnings(name):
    assert _clean(mixed_sample(name).report) == []


@pytest.mark.slow
@pytest.mark.parametrize("name", sorted(REAL_MIXES))
def test_clean_real_mixes_have_no_warnings(name):
    assert _clean(mixed(name).report) == []


def test_an_oversized_junction_warns():
    """More junction faces than ten times the faces the inputs blend: the warning, with the
    figures; at or under the ratio, nothing."""
    from skinmixer.metrics.guards import JUNCTION_RATIO, junction_warnings
    w = junction_warnings({"junction_faces": 2330, "fuzzy_faces": 200, "faces": 4662})
    assert [x["code"] for x in w] == ["junction_oversized"] and w[0]["ratio"] > JUNCTION_RATIO
    assert junction_warnings({"junction_faces": 472, "fuzzy_faces": 70, "faces": 3130}) == []
    assert junction_warnings({"junction_faces": 0, "faces": 10}) == []


def _write(recipe, folder, name):
    path = folder / f"{name}.mix.json"
    path.write_text(json.dumps(dict(recipe, name=name)))
    return path


def _big_dog_tail():
    """The dog ten times too big for the humanoid it gives its tail to."""
    return {"models": {"human": {"path": str(SAMPLES / "humanoid.glb")},
                       "dog": {"path": str(SAMPLES / "quadruped.glb"), "scale": 10}},
            "actions": [{"op": "attach", "target": "human:pelvis", "source": "dog:tail_01"}], "animations": "none"}


def _coarse_tail():
    """The sample tail on a field grid of 2000 cells: the voxel must grow."""
    recipe = json.loads((SAMPLES / "humanoid_tail.mix.json").read_text())
    for spec in recipe["models"].values():
        spec["path"] = str(SAMPLES / spec["path"])
    return dict(recipe, animations="none", fusion={"max_grid_cells": 2000})


def test_a_scale_mismatch_is_said_with_the_scale_that_would_match(tmp_path, capsys):
    # The preview runs the skeleton stages and the report's checks, not the (slow) fusion.
    r = mix(_big_dog_tail(), preview=True)
    w = next(w for w in r.report["warnings"] if w["code"] == "scale_mismatch")
    assert w["model"] == "dog" and w["height_ratio"] > 3 and w["suggested_scale"] < 10
    # On stderr too, and --strict turns it into exit 3 (the files are still written).
    path, out = _write(_big_dog_tail(), tmp_path, "big"), tmp_path / "o.glb"
    assert main(["mix", str(path), "--preview", "-o", str(out), "--strict"]) == 3 and out.exists()
    assert "warning: scale_mismatch" in capsys.readouterr().err
    assert main(["--quiet", "mix", str(path), "--preview", "-o", str(out)]) == 0


def test_build_strict_exits_3_on_warnings(tmp_path, capsys):
    src = tmp_path / "mixes"
    src.mkdir()
    _write(_coarse_tail(), src, "coarse")
    assert main(["--quiet", "build", str(src), "--out-dir", str(tmp_path / "out"), "--strict"]) == 3
    summary = json.loads(capsys.readouterr().out)
    assert "grid_coarsened" in summary["built"][0]["warnings"]


def test_a_coarsened_grid_is_said():
    w = next(w for w in mix(_coarse_tail()).report["warnings"] if w["code"] == "grid_coarsened")
    assert w["voxel"] > w["nominal"]


@pytest.mark.slow
def test_a_piece_left_floating_by_a_remove_is_said():
    asset("robot_expressive")
    r = mix({"models": {"bot": {"path": str(ASSETS / "robot_expressive.glb")}},
             "actions": [{"op": "remove", "target": "bot:UpperLeg.L"}], "animations": "none"})
    w = next(w for w in r.report["warnings"] if w["code"] == "floating_body")
    assert w["bodies"] == 2 and 0 < w["floating_faces"] < 100


@pytest.mark.slow
def test_fan_caps_a_lost_part_and_an_oversized_junction_are_said():
    """The robot centaur (cesium_man's torso on the quadruped robot): 2,330 junction faces
    for 200 blended ones, fan caps, the torso mostly lost."""
    assert {"fallback_cap", "part_mostly_lost", "junction_oversized"} <= set(_codes(mixed_still("robot_centaur").report))


@pytest.mark.slow
def test_a_buried_junction_is_said():
    """The tail's junction pulled deep inside the humanoid's chest: hidden from outside."""
    r = copy.deepcopy(mixed_sample("humanoid_tail"))
    T = r.model.mesh.triangles
    centre = r.model.skeleton.bind_matrices[r.model.skeleton.index("spine_02"), :3, 3]    # inside the chest
    jv = np.unique(T[junction_faces(r.model)])
    r.model.mesh.positions[jv] = centre + 0.05 * (r.model.mesh.positions[jv] - centre)
    mesh = mesh_section(r.plan, r.surface, r.model)
    codes = {w["code"]: w for w in mesh_warnings(r.plan, r.surface, r.model, mesh)}
    assert codes["buried_junction"]["model"] == "human" and codes["buried_junction"]["inside_fraction"] > 0.75


def test_a_part_mostly_lost_is_said():
    r = copy.deepcopy(mixed_sample("centaur"))
    human = np.nonzero(r.surface.face_model == 1)[0]
    drop = np.zeros(r.model.mesh.n_faces, dtype=bool)
    drop[human[: int(0.8 * len(human))]] = True
    r.model.mesh.triangles = r.model.mesh.triangles[~drop]
    r.model.mesh.face_material = r.model.mesh.face_material[~drop]
    mesh = mesh_section(r.plan, r.surface, r.model)
    lost = [w for w in mesh_warnings(r.plan, r.surface, r.model, mesh) if w["code"] == "part_mostly_lost"]
    assert [w["model"] for w in lost] == ["human"]


def test_a_far_field_error_is_said():
    r = copy.deepcopy(mixed_sample("centaur"))
    clip = r.model.clip("human.wave")
    k = r.model.skeleton.index("lowerarm.l")
    for t in clip.tracks:
        if t.joint == k and t.path == "rotation":
            t.values = np.tile([0.0, 0.0, np.sin(0.5), np.cos(0.5)], (len(t.times), 1))
    warns = animation_warnings(animation_section(r.plan, r.surface, r.model))
    assert [w["clip"] for w in warns if w["code"] == "far_field"] == ["human.wave"]


def test_mesh_stretch_warns_beyond_what_the_sources_stretch():
    clip = {"name": "x.run", "far_field_error": 1e-8}
    assert animation_warnings([dict(clip, mesh_stretch=1.22, source_mesh_stretch=1.2)]) == []
    assert animation_warnings([dict(clip, mesh_stretch=1.08, source_mesh_stretch=1.0)]) == []
    w = animation_warnings([dict(clip, mesh_stretch=2.0, source_mesh_stretch=1.2)])
    assert [x["code"] for x in w] == ["mesh_stretch"] and w[0]["clip"] == "x.run"
    for a in mixed_sample("centaur").report["animations"]:
        assert 1.0 <= a["source_mesh_stretch"] and a["mesh_stretch"] <= max(1.1, a["source_mesh_stretch"] + 0.05)


def test_motion_beyond_issue_16s_bounds_is_said_once_per_code():
    """Feet that slide (either way) beyond 0.1 diag/s and a fifth of the driver's speed, a
    foot under the ground, parts inside each other: one warning each, naming every clip over
    the bound and the worst; within the bounds, nothing."""
    ok = {"far_field_error": 0.0, "foot_slide": 0.05, "driver_foot_speed": 0.0, "foot_below_ground": 0.001,
          "self_intersection": 0.005}
    assert animation_warnings([dict(ok, name="a.idle")]) == []
    fast = dict(ok, name="a.run", foot_slide=-0.3, driver_foot_speed=2.0)     # 15 % of a fast driver
    assert animation_warnings([fast]) == []
    clips = [dict(ok, name="a.walk", foot_slide=0.4), dict(fast, foot_slide=-0.9),
             dict(ok, name="a.fall", foot_below_ground=0.02, self_intersection=0.06),
             dict(ok, name="a.jump", self_intersection=0.03)]
    w = {x["code"]: x for x in animation_warnings(clips)}
    assert sorted(w) == sorted(MOTION)
    assert w["foot_slide"]["clips"] == ["a.walk", "a.run"] and w["foot_slide"]["worst_clip"] == "a.run"
    assert w["foot_slide"]["worst"] == pytest.approx(0.9)
    assert w["foot_below_ground"]["clips"] == ["a.fall"]
    assert w["self_intersection"]["clips"] == ["a.fall", "a.jump"] and "2 of 4 clips" in w["self_intersection"]["message"]


def test_a_scale_mismatch_of_a_unit_factor_names_the_units():
    """A donor 100x the receiver's height reads as centimetres against metres, and the message
    gives the command-line form of the fix too."""
    from skinmixer.gltf import read
    from skinmixer.normalize import height, normalize
    k = 100 * height(normalize(read(SAMPLES / "humanoid.glb"))) / height(normalize(read(SAMPLES / "quadruped.glb")))
    rec = _big_dog_tail()
    rec["models"]["dog"]["scale"] = k
    w = next(w for w in mix(rec, preview=True).report["warnings"] if w["code"] == "scale_mismatch")
    assert abs(w["height_ratio"] - 100) < 1e-3 and "(centimetres against metres?)" in w["message"]
    assert "--scale dog=" in w["message"] and abs(w["suggested_scale"] * 100 - k) < 1e-6 * k


@pytest.mark.slow
def test_a_part_lost_whole_is_said_so():
    """The alpaca's tail on the platformer's hips, the alpaca sized to the platformer: a stub
    half inside the hips, none of it kept. The warning says the part is gone, not that
    "most" of it was blended away."""
    asset("quaternius/Alpaca")
    asset("quaternius/platformer_Character")
    r = mix({"models": {"h": {"path": str(ASSETS / "quaternius/platformer_Character.glb")},
                        "a": {"path": str(ASSETS / "quaternius/Alpaca.glb"), "scale": "auto"}},
             "actions": [{"op": "attach", "target": "h:Hips", "source": "a:Tail1"}], "animations": "none"})
    w = next(w for w in r.report["warnings"] if w["code"] == "part_mostly_lost")
    assert w["model"] == "a" and w["kept"] == 0 and "gone" in w["message"] and "offset" in w["message"]
