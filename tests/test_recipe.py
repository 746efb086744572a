"""Recipes: the file and inline forms, and one clean error per kind of mistake."""

import json
from pathlib import Path

import pytest

from conftest import ROOT
from skinmixer.cli import main
from skinmixer.pipeline import plan_recipe
from skinmixer.recipe import RecipeError, inline_recipe, load_recipe, parse_recipe

SAMPLES = ROOT / "sample_assets"


def _write(tmp_path, data, name="r.mix.json"):
    p = tmp_path / name
    p.write_text(data if isinstance(data, str) else json.dumps(data))
    return p


def _base():
    return {"models": {"human": {"path": str(SAMPLES / "humanoid.glb")}, "dog": {"path": str(SAMPLES / "quadruped.glb")}},
            "actions": [{"op": "attach", "target": "human:pelvis", "source": "dog:tail_01"}]}


def test_sample_recipes_parse():
    for p in sorted(SAMPLES.glob("*.mix.json")):
        r = load_recipe(p)
        assert r.actions and all(s.path.exists() for s in r.models.values())


def test_inline_form_matches_file_form(tmp_path):
    inline = inline_recipe([str(SAMPLES / "humanoid.glb"), str(SAMPLES / "quadruped.glb")],
                           attach=["humanoid:pelvis=quadruped:tail_01"], scale=["quadruped=auto"])
    assert inline.actions[0].op == "attach" and str(inline.actions[0].target) == "humanoid:pelvis"
    assert inline.models["quadruped"].scale == "auto"
    plan = plan_recipe(inline)
    assert plan.skeleton.n_joints == 27 + 4 - 1


def _edit(fn):
    d = _base()
    fn(d)
    return d


BAD = {
    "not_json": ("{oops", "invalid JSON"),
    "no_models": ({"actions": []}, "models: must be an object"),
    "unknown_field": (_edit(lambda d: d.update(colour="red")), "colour: unknown field"),
    "bad_op": (_edit(lambda d: d["actions"][0].update(op="glue")), "actions[0].op"),
    "unknown_model": (_edit(lambda d: d["actions"][0].update(target="cat:pelvis")), "actions[0].target: unknown model 'cat'"),
    "no_colon": (_edit(lambda d: d["actions"][0].update(target="pelvis")), "must look like \"model:joint\""),
    "replace_no_source": (_edit(lambda d: d["actions"][0].pop("source") and d["actions"][0].update(op="replace")),
                          "actions[0].source: is required for replace"),
    "remove_with_source": (_edit(lambda d: d["actions"].append({"op": "remove", "target": "human:thigh.l",
                                                                 "source": "dog:tail_01"})), "remove takes only a target"),
    "same_model": (_edit(lambda d: d["actions"][0].update(source="human:head")), "must be in another model"),
    "bad_scale": (_edit(lambda d: d["models"]["dog"].update(scale=-2)), "models.dog.scale"),
    "bad_pose": (_edit(lambda d: d["models"]["dog"].update(pose={"tail_01": [1, 2]})), "models.dog.pose.tail_01"),
    "bad_blend": (_edit(lambda d: d["actions"][0].update(op="replace", blend="mix")), "actions[0].blend"),
    "bad_animations": (_edit(lambda d: d.update(animations=5)), "animations"),
    "not_linked": (_edit(lambda d: d["models"].update(cat={"path": str(SAMPLES / "bird.glb")})), "models.cat: is not linked"),
    "cycle": (_edit(lambda d: d["actions"].append({"op": "attach", "target": "dog:pelvis", "source": "human:head"})),
              "cycle"),
    "empty_actions": (_edit(lambda d: d.update(actions=[])), "actions: is empty"),
}
# These need the skeletons: checked by make_plan.
BAD_JOINTS = {
    "unknown_joint": (_edit(lambda d: d["actions"][0].update(target="human:pelvsi")), "did you mean 'pelvis'"),
    "inside_removed": (_edit(lambda d: d["actions"].insert(0, {"op": "remove", "target": "human:spine_01"})
                             or d["actions"][1].update(target="human:head")), "already removed by actions[0]"),
    "root_replace": (_edit(lambda d: d["actions"][0].update(op="replace", target="human:root")), "at the root"),
    "root_detach": (_edit(lambda d: d["actions"].append({"op": "detach", "target": "human:root"})), "keeps everything"),
    "parent_of_root": (_edit(lambda d: d["actions"][0].update(source="dog:root", include_parent=True)), "is a root"),
    "unknown_pose_joint": (_edit(lambda d: d["models"]["dog"].update(pose={"tial": [0, 0, 10]})), "models.dog.pose.tial"),
    "unreadable_model": (_edit(lambda d: d["models"]["dog"].update(path="missing.glb")), "models.dog.path"),
}


@pytest.mark.parametrize("name", sorted(BAD) + sorted(BAD_JOINTS))
def test_bad_recipe_one_line_exit_2(tmp_path, name, capsys):
    data, expected = BAD.get(name) or BAD_JOINTS[name]
    p = _write(tmp_path, data)
    with pytest.raises(RecipeError) as e:
        plan_recipe(p)
    assert expected in str(e.value) and str(p) in str(e.value), str(e.value)
    assert main(["plan", str(p)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and expected in err and "Traceback" not in err


def test_inline_errors(capsys):
    h, q = str(SAMPLES / "humanoid.glb"), str(SAMPLES / "quadruped.glb")
    with pytest.raises(RecipeError, match="TARGET=SOURCE"):
        inline_recipe([h, q], attach=["humanoid:pelvis"])
    with pytest.raises(RecipeError, match="--scale"):
        inline_recipe([h, q], attach=["humanoid:pelvis=quadruped:tail_01"], scale=["dog=2"])
    assert main(["plan", h, q, "--attach", "humanoid:pelvis=quadruped:tail_01"]) == 0
    assert "pelvis  <- humanoid:pelvis + quadruped:tail_01  (fused)" in capsys.readouterr().out


def test_parse_keeps_fields():
    r = parse_recipe(_edit(lambda d: d["actions"][0].update(include_parent=True)) | {"name": "x",
                     "animations": ["dog:walk"]}, ROOT, "t")
    assert r.actions[0].include_parent and r.animations == [("dog", "walk")] and r.name == "x"


def test_completion_options_are_parsed_and_checked():
    from skinmixer.options import Completion
    base = {"models": {"a": "a.glb", "b": "b.glb"}, "actions": [{"op": "attach", "target": "a:x", "source": "b:y"}]}
    assert parse_recipe(base, Path(".")).completion == Completion()
    r = parse_recipe(dict(base, completion={"window": [0.5, 0], "jump_cost": 0, "crossfade": 0}), Path("."))
    assert r.completion == Completion((0.5, 0.0), 0.0, 0)
    for bad, field_ in [({"window": [0.2]}, "completion.window"), ({"window": [2, 0]}, "completion.window"),
                        ({"jump_cost": -1}, "completion.jump_cost"), ({"crossfade": 2.5}, "completion.crossfade"),
                        ({"fade": 1}, "completion.fade"), ([], "completion")]:
        with pytest.raises(RecipeError) as e:
            parse_recipe(dict(base, completion=bad), Path("."), "r.mix.json")
        assert e.value.field == field_ and str(e.value).startswith("r.mix.json: " + field_)


def test_fusion_and_bone_map_options_are_parsed_and_checked():
    from skinmixer.options import BoneMapOptions, FusionParams
    base = {"models": {"a": "a.glb", "b": "b.glb"}, "actions": [{"op": "attach", "target": "a:x", "source": "b:y"}]}
    r = parse_recipe(base, Path("."))
    assert r.fusion == FusionParams() and r.bone_map == BoneMapOptions()
    r = parse_recipe(dict(base, fusion={"trim": 2, "max_grid_cells": 10000}, bone_map={"valence": 0.5}), Path("."))
    assert r.fusion.trim == 2.0 and r.fusion.max_grid_cells == 10000 and r.fusion.agree == FusionParams().agree
    assert r.bone_map.valence == 0.5 and r.bone_map.method == "skinmixer"
    r = parse_recipe(dict(base, bone_map={"method": "paper", "names": 0.7}), Path("."))
    assert r.bone_map.criteria().names == 0 and r.bone_map.criteria().sides == 0 and r.bone_map.names == 0.7
    for key, bad, field_ in [("fusion", {"trim": 0}, "fusion.trim"), ("fusion", {"trim": "big"}, "fusion.trim"),
                             ("fusion", {"max_grid_cells": 1.5}, "fusion.max_grid_cells"),
                             ("fusion", {"voxel": 1}, "fusion.voxel"), ("fusion", [], "fusion"),
                             ("bone_map", {"geometric": -1}, "bone_map.geometric"),
                             ("bone_map", {"geometric": float("nan")}, "bone_map.geometric"),
                             ("bone_map", {"method": "Paper"}, "bone_map.method"),
                             ("bone_map", {"method": 1}, "bone_map.method")]:
        with pytest.raises(RecipeError) as e:
            parse_recipe(dict(base, **{key: bad}), Path("."), "r.mix.json")
        assert e.value.field == field_ and str(e.value).startswith("r.mix.json: " + field_)
        assert "\n" not in str(e.value)


def test_every_option_and_key_is_documented():
    from skinmixer.options import BoneMapOptions, Completion, FusionParams, options_reference
    doc = (ROOT / "docs" / "recipes.md").read_text()
    for cls in (FusionParams, BoneMapOptions, Completion):
        for name, default, _ in options_reference(cls):
            assert f"`{name}`" in doc, f"docs/recipes.md lacks {cls.__name__}.{name}"
    for key in ("name", "models", "actions", "animations", "path", "scale", "pose", "offset", "contact",
                "include_parent", "blend", "replace", "attach", "remove", "detach"):
        assert f"`{key}`" in doc, key
    assert "docs/recipes.md" in (ROOT / "README.md").read_text()


def test_input_errors_cross_a_process_boundary():
    """A mix run in a process pool raises its input error in the parent as itself: the errors
    pickle (an error that does not breaks the pool instead)."""
    import pickle
    from skinmixer.errors import GltfError, UnsupportedError
    from skinmixer.recipe import RecipeError
    for e in (RecipeError("x.mix.json", "actions[0].target", "no such joint"), GltfError("a.glb", "accessors[3]", "bad"),
              UnsupportedError("a.glb", "", "Draco compression")):
        back = pickle.loads(pickle.dumps(e))
        assert type(back) is type(e) and str(back) == str(e) and back.__dict__ == e.__dict__
