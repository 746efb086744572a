"""Output skeleton S_R, birth records and bone maps on real skeleton pairs (paper sections 4, 5)."""

import json

import numpy as np
import pytest

from conftest import ASSETS, ROOT, asset
from skinmixer.cli import main
from skinmixer.options import BoneMapOptions
from skinmixer.pipeline import load_models
from skinmixer.plan import make_plan
from skinmixer.recipe import RecipeError, parse_recipe

SAMPLES = ROOT / "sample_assets"


def _plan(models: dict, actions: list, **kw):
    asset("fox")   # skip without the real assets
    spec = {k: ({"path": str(ASSETS / f"{v}.glb")} if isinstance(v, str) else
                dict(v[1], path=str(ASSETS / f"{v[0]}.glb"))) for k, v in models.items()}
    rec = parse_recipe({"models": spec, "actions": actions, **kw.pop("recipe", {})}, ROOT, "test")
    return make_plan(rec, load_models(rec), **kw)


def _map(plan, model, joint):
    tgt, conf = plan.bone_maps[model]
    j = plan.models[model].skeleton.index(joint)
    return plan.skeleton.names[tgt[j]], float(conf[j])


@pytest.fixture(scope="module")
def centaur():
    return _plan({"fox": ("fox", {"scale": 0.01}), "human": "mannequiny"},
                 [{"op": "replace", "target": "fox:b_Neck_04", "source": "human:spine_01"}])


def test_centaur_skeleton(centaur):
    sk = centaur.skeleton
    assert sk.n_joints == 24 - 2 + 36                  # |fox| - |sub(neck)| + |sub(spine_01)|
    assert (sk.parents < 0).sum() == 1
    fused = sk.index("b_Neck_04")
    assert {(o.model, o.joint) for o in centaur.origins[fused]} == {("fox", "b_Neck_04"), ("human", "spine_01")}
    assert sk.names[sk.parents[sk.index("spine_02")]] == "b_Neck_04"
    assert all(len(o) == 1 and o[0].confidence == 1 for j, o in enumerate(centaur.origins) if j != fused)
    assert np.all(sk.parents < np.arange(sk.n_joints))
    # The donor was moved so that the fused joint sits at the target's position.
    human = centaur.models["human"].skeleton
    assert np.allclose(human.bind_matrices[human.index("spine_01"), :3, 3], sk.bind_matrices[fused, :3, 3])


def test_centaur_bone_maps(centaur):
    assert _map(centaur, "fox", "b_Head_05")[0] in ("neck_01", "head")
    assert _map(centaur, "fox", "b_Neck_04") == ("b_Neck_04", 1.0)
    assert _map(centaur, "human", "spine_01") == ("b_Neck_04", 1.0)
    # The human's pelvis, under the fused spine_01, lands on the fox's spine below its neck,
    # or (by its name, the default since names count) on the fox's pelvis, b_Hip_01.
    name, conf = _map(centaur, "human", "pelvis")
    assert name in ("b_Spine02_03", "b_Spine01_02", "b_Hip_01") and 0 < conf < 1
    for model, (tgt, conf) in centaur.bone_maps.items():
        assert (tgt >= 0).all() and ((conf > 0) & (conf <= 1)).all()


def test_arm_swap_maps_arm_to_arm():
    p = _plan({"human": "mannequiny", "cesium": "cesium_man"},
              [{"op": "replace", "target": "human:upperarm.l", "source": "cesium:Skeleton_arm_joint_L__4_"}])
    assert p.skeleton.n_joints == 45 - 15 + 3
    assert _map(p, "human", "upperarm.l") == ("upperarm.l", 1.0)
    assert _map(p, "human", "lowerarm.l")[0] == "Skeleton_arm_joint_L__3_"
    assert _map(p, "human", "hand.l")[0] == "Skeleton_arm_joint_L__2_"
    # cesium's own body lands on the corresponding human joints.
    for src, dst in [("leg_joint_L_1", "thigh.l"), ("leg_joint_R_2", "calf.r"), ("Skeleton_neck_joint_1", "neck_01")]:
        assert _map(p, "cesium", src)[0] == dst


def test_tail_attach():
    p = _plan({"human": "mannequiny", "fox": ("fox", {"scale": 0.01})},
              [{"op": "attach", "target": "human:pelvis", "source": "fox:b_Tail01_012"}])
    assert p.skeleton.n_joints == 45 + 3 - 1
    pelvis = p.skeleton.index("pelvis")
    assert [o.joint for o in p.origins[pelvis]] == ["pelvis", "b_Tail01_012"]
    assert p.skeleton.names[p.skeleton.parents[p.skeleton.index("b_Tail02_013")]] == "pelvis"
    assert p.geometry["human"].all() and p.kept["human"].all()


def test_three_model_composite_on_samples():
    rec = parse_recipe({"models": {"human": "humanoid.glb", "bird": "bird.glb", "dog": "quadruped.glb"},
                        "actions": [
                            {"op": "attach", "target": "human:spine_03", "source": "bird:wing_01.l", "include_parent": True},
                            {"op": "attach", "target": "human:spine_03", "source": "bird:wing_01.r", "include_parent": True},
                            {"op": "attach", "target": "human:pelvis", "source": "dog:tail_01"}]}, SAMPLES, "t")
    p = make_plan(rec, load_models(rec))
    assert p.skeleton.n_joints == 27 + 4 + 4 + 3
    chest = p.skeleton.index("spine_03")
    assert {o.model for o in p.origins[chest]} == {"human", "bird"}
    kids = [p.skeleton.names[c] for c in p.skeleton.children()[chest]]
    assert {"wing_01.l", "wing_01.r", "neck_01"} <= set(kids)
    assert p.geometry["bird"][p.models["bird"].skeleton.index("chest")] == False   # fusion node only


def test_remove_and_detach():
    p = _plan({"human": "mannequiny"}, [{"op": "remove", "target": "human:thigh.l"}])
    sk = p.models["human"].skeleton
    assert p.skeleton.n_joints == 45 - 4 + 1
    assert p.kept["human"][sk.index("thigh.l")] and not p.geometry["human"][sk.index("thigh.l")]
    assert _map(p, "human", "calf.l")[1] < 1
    p = _plan({"human": "mannequiny"}, [{"op": "detach", "target": "human:spine_01"}])
    assert p.skeleton.n_joints == 36 and p.skeleton.names[0] == "spine_01" and (p.skeleton.parents < 0).sum() == 1


def test_options_change_the_map(centaur):
    p = _plan({"fox": ("fox", {"scale": 0.01}), "human": "mannequiny"},
              [{"op": "replace", "target": "fox:b_Neck_04", "source": "human:spine_01"}],
              options=BoneMapOptions(geometric=0, topological=1, parametric=0, valence=0))
    assert _map(p, "fox", "b_Head_05")[0] == "spine_02"      # topology alone picks the nearest joint
    # The same options from the recipe's "bone_map" object.
    q = _plan({"fox": ("fox", {"scale": 0.01}), "human": "mannequiny"},
              [{"op": "replace", "target": "fox:b_Neck_04", "source": "human:spine_01"}],
              recipe={"bone_map": {"geometric": 0, "topological": 1, "parametric": 0, "valence": 0}})
    assert _map(q, "fox", "b_Head_05")[0] == "spine_02"


def test_plan_json_and_cli(capsys):
    assert main(["--quiet", "plan", str(SAMPLES / "centaur.mix.json"), "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    names = [j["name"] for j in d["joints"]]
    assert len(names) == len(set(names)) == 42
    assert {m for m in d["bone_maps"]} == {"horse", "human"}
    assert all(isinstance(v[1], float) and v[0] in names for m in d["bone_maps"].values() for v in m.values())
    fused = next(j for j in d["joints"] if j["name"] == "neck_01")
    assert [o["model"] for o in fused["origin"]] == ["horse", "human"]
    assert main(["plan", str(SAMPLES / "mermaid.mix.json")]) == 0
    out = capsys.readouterr().out
    assert "head  <- fish:head + human:spine_01  (fused)" in out and "human_head  <- human:head" in out


def test_a_donor_offset_moves_the_grafted_part_only():
    """A recipe ``offset`` on a grafted model moves its part from where the fused joint lands
    (issue 14: pull a part out of a body, or onto it); the receiver stays."""
    def plan(human=None, dog=None):
        models = {"human": {"path": "humanoid.glb", **(human or {})}, "dog": {"path": "quadruped.glb", **(dog or {})}}
        rec = parse_recipe({"models": models, "actions": [{"op": "attach", "target": "human:pelvis",
                                                           "source": "dog:tail_01"}]}, SAMPLES, "test")
        return make_plan(rec, load_models(rec))
    plain, moved = plan(), plan(dog={"offset": [0, 0.03, -0.05]})
    assert np.array_equal(moved.models["human"].mesh.positions, plain.models["human"].mesh.positions)
    part = plain.geometry["dog"][plain.models["dog"].skin.joints].all(axis=1)
    d = moved.models["dog"].mesh.positions[part] - plain.models["dog"].mesh.positions[part]
    assert part.any() and np.allclose(d, [0, 0.03, -0.05], atol=1e-9)
    with pytest.raises(RecipeError) as e:
        plan(human={"offset": [1, 0, 0]})
    assert e.value.field == "models.human.offset"
    with pytest.raises(RecipeError) as e:
        plan(dog={"offset": [1, 0]})
    assert e.value.field == "models.dog.offset"


def _auto(actions):
    rec = parse_recipe({"models": {"h": {"path": "humanoid.glb"}, "d": {"path": "quadruped.glb", "scale": "auto"}},
                        "actions": actions}, ROOT / "sample_assets")
    return rec, load_models(rec)


def test_part_kinds_ignore_prefix_side_digits_and_case():
    from skinmixer.plan import _part_kind
    assert {_part_kind(n) for n in ("UpperArm.L", "upperarm_r", "upperarm.l", "Left_UpperArm")} == {"upperarm"}
    assert _part_kind("mixamorig:LeftArm") == _part_kind("arm.R") == "arm"
    assert _part_kind("Tail1") == _part_kind("tail_01") == "tail" and _part_kind("Neck1") != _part_kind("Abdomen")


def test_scale_auto_matches_a_replaced_part_else_the_heights():
    """"auto" on a replace of like parts (an arm for an arm) sizes the donated part like the
    part it replaces; on an attach (a tail: the receiver has none) it matches the heights."""
    from skinmixer.normalize import height, normalize
    from skinmixer.plan import _part_size, auto_scale, prepare_models
    rec, raw = _auto([{"op": "replace", "target": "h:upperarm.l", "source": "d:upperarm.l"}])
    ready = prepare_models(rec, raw)
    k, why = auto_scale(rec, "d", normalize(raw["d"]), {"h": ready["h"]})
    assert "matched to the size of h:upperarm.l" in why
    assert np.isclose(_part_size(ready["d"], "upperarm.l"), _part_size(ready["h"], "upperarm.l"), rtol=1e-6)
    rec, raw = _auto([{"op": "attach", "target": "h:pelvis", "source": "d:tail_01"}])
    ready = prepare_models(rec, raw)
    assert "height matched to h's" in auto_scale(rec, "d", normalize(raw["d"]), {"h": ready["h"]})[1]
    assert np.isclose(height(ready["d"]), height(ready["h"]), rtol=1e-6)


@pytest.mark.slow
def test_bone_maps_on_the_labelled_set_across_studios():
    """Issue 15's labelled set (tests/bone_map_labels.py: 84 obvious donor-to-receiver pairs
    over 7 mixes of skeletons from 5 studios) is well formed, and the maps get at least the
    share they got: 81 (96 %, the issue's target is 90 %) by default, the paper's criteria with
    the joints' names and sides (names 0.5, sides 0.5, a sided joint kept off centre ones: 67
    without that, at names 0.3), and 31 of 84 with ``bone_map.method: "paper"``. A guard against
    getting worse."""
    import sys
    from bone_map_labels import LABELS
    sys.path.insert(0, str(ROOT / "benchmarks"))
    from bone_maps import score
    from skinmixer.gltf import read
    right, total = {"paper": 0, "skinmixer": 0}, 0
    for name, (models, actions, donor, labels) in LABELS.items():
        for spec in models.values():
            asset(spec["path"][:-4])
        names = set(read(asset(models[donor]["path"][:-4])).skeleton.names)
        assert set(labels) <= names, (name, set(labels) - names)
        for mode in right:
            r, n, _ = score(name, mode)
            right[mode] += r
        total += n
    assert total >= 60 and right["paper"] >= 31 and right["skinmixer"] >= 81, (right, total)


def _chain_skeleton(names, parents, points):
    from skinmixer.model import Skeleton
    P = np.asarray(points, dtype=np.float64)
    par = np.asarray(parents, dtype=np.int64)
    local = np.where((par >= 0)[:, None], P - P[np.maximum(par, 0)], P)
    bind = np.tile(np.eye(4), (len(P), 1, 1))
    bind[:, :3, 3] = P
    J = len(P)
    return Skeleton(list(names), par, local, np.tile([0.0, 0, 0, 1], (J, 1)), np.ones((J, 3)), bind)


def test_sides_keep_a_sided_joint_off_the_centre():
    """A leg whose first joint sits at the hip socket (cesium_man's ``leg_joint_L_1``) onto a
    rig with a centre pelvis joint and then the thigh: without the sides, the chain shifts by
    one (the socket onto the pelvis); with them (the default), the socket maps onto the thigh;
    ``method: "paper"`` ignores them."""
    from skinmixer.options import BoneMapOptions
    from skinmixer.plan import bone_map
    donor = _chain_skeleton(["root", "leg_1_L", "leg_2_L", "leg_3_L"], [-1, 0, 1, 2],
                            [[0, 1, 0], [0.1, 0.95, 0], [0.1, 0.5, 0], [0.1, 0.05, 0]])
    out = _chain_skeleton(["root", "Body", "UpperLeg.L", "LowerLeg.L", "Foot.L"], [-1, 0, 1, 2, 3],
                          [[0, 1.05, 0], [0, 1.0, 0], [0.1, 0.9, 0], [0.1, 0.5, 0], [0.1, 0.05, 0]])
    start = np.array([0, -1, -1, -1])
    plain, _ = bone_map(donor, out, start, BoneMapOptions(names=0, sides=0))
    sided, _ = bone_map(donor, out, start, BoneMapOptions())
    paper, _ = bone_map(donor, out, start, BoneMapOptions(method="paper"))
    assert out.names[plain[1]] == "Body" and np.array_equal(paper, plain)
    assert [out.names[t] for t in sided[1:]] == ["UpperLeg.L", "LowerLeg.L", "Foot.L"]


def test_a_remove_takes_the_foot_hung_off_the_root_with_its_leg():
    """Game rigs hang feet off the root as IK targets: removing a leg left its foot (a
    spider's foot tip, a rat's paw) floating, with a junction closing it. A joint whose mesh
    region borders more on the removed joints' than on the rest goes with them; the body
    the leg hangs from (an ancestor) stays."""
    from types import SimpleNamespace
    from shapes import quad_grid
    from skinmixer.plan import _orphans
    V, F = quad_grid(6)                              # a strip: body x < 2, leg 2-4, foot x >= 5
    x = V[:, 0]
    dom = np.where(x < 2, 0, np.where(x < 5, 1, 2))
    m = SimpleNamespace(mesh=SimpleNamespace(positions=V.astype(float), triangles=F),
                        skin=SimpleNamespace(joints=np.stack([dom, dom], axis=1), weights=np.tile([1.0, 0.0], (len(V), 1))),
                        skeleton=SimpleNamespace(parents=np.array([-1, 0, 0])))
    assert _orphans(m, np.array([False, True, False])).tolist() == [False, False, True]
    assert not _orphans(m, np.array([False, False, False])).any()


@pytest.mark.slow
@pytest.mark.parametrize("asset_name,leg", [("quaternius/Spider", "FrontLeg.L"), ("quaternius/Rat", "FrontUpLeg.L")])
def test_removing_a_game_leg_leaves_no_foot_behind(asset_name, leg):
    from skinmixer.pipeline import mix
    asset(asset_name)
    r = mix({"models": {"a": {"path": str(ASSETS / f"{asset_name}.glb")}}, "actions": [{"op": "remove", "target": f"a:{leg}"}],
             "animations": "none"})
    m = r.report["mesh"]
    assert m["bodies"] == 1 and m["open_seam_edges"] == 0, m
    assert "floating_body" not in [w["code"] for w in r.report["warnings"]]
    foot = r.plan.models["a"].skeleton.index(leg.replace("UpLeg", "Foot").replace("Leg", "Foot"))
    assert not r.plan.geometry["a"][foot]
