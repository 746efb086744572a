"""`skinmixer build`: a folder of recipes, unchanged ones skipped, failures isolated."""

import json

import pytest

from conftest import ROOT
from skinmixer.cli import main

SAMPLES = ROOT / "sample_assets"


@pytest.mark.slow
def test_build_twice_and_a_failure(tmp_path, capsys):
    src = tmp_path / "recipes"
    src.mkdir()
    for name in ("humanoid_tail", "mermaid"):          # the two quickest sample mixes
        d = json.loads((SAMPLES / f"{name}.mix.json").read_text())
        for m in d["models"].values():
            m["path"] = str(SAMPLES / m["path"])
        (src / f"{name}.mix.json").write_text(json.dumps(d))
    (src / "broken.mix.json").write_text('{"models": {}}')
    out = tmp_path / "out"
    assert main(["--quiet", "build", str(src), "--out-dir", str(out)]) == 2      # one recipe is bad
    first = json.loads(capsys.readouterr().out)
    assert len(first["built"]) == 2 and len(first["failed"]) == 1 and "models" in first["failed"][0]["error"]
    assert (out / "mermaid.glb").exists() and (out / "humanoid_tail.report.json").exists()
    (src / "broken.mix.json").unlink()
    assert main(["--quiet", "build", str(src), "--out-dir", str(out)]) == 0
    second = json.loads(capsys.readouterr().out)
    assert second["built"] == [] and len(second["skipped"]) == 2
    # A changed input rebuilds only the recipes that use it.
    d = json.loads((src / "humanoid_tail.mix.json").read_text())
    d["name"] = "tail2"
    (src / "humanoid_tail.mix.json").write_text(json.dumps(d))
    assert main(["--quiet", "build", str(src), "--out-dir", str(out)]) == 0
    third = json.loads(capsys.readouterr().out)
    assert [b["recipe"].endswith("humanoid_tail.mix.json") for b in third["built"]] == [True]
    assert len(third["skipped"]) == 1


def test_build_of_a_small_recipe_then_skipped_then_rebuilt(tmp_path, capsys):
    """The quick loop's build: a bird's wing on the dolphin (the quickest mix of the samples)
    built beside a broken recipe, skipped while unchanged, rebuilt once its file changes."""
    src, out = tmp_path / "recipes", tmp_path / "out"
    src.mkdir()
    recipe = {"name": "winged_dolphin",
              "models": {"fish": {"path": str(SAMPLES / "dolphin.glb")}, "bird": {"path": str(SAMPLES / "bird.glb")}},
              "actions": [{"op": "attach", "target": "fish:body", "source": "bird:wing_01.l"}]}
    (src / "winged_dolphin.mix.json").write_text(json.dumps(recipe))
    (src / "broken.mix.json").write_text('{"models": {}}')
    assert main(["--quiet", "build", str(src), "--out-dir", str(out)]) == 2
    first = json.loads(capsys.readouterr().out)
    assert len(first["built"]) == 1 and len(first["failed"]) == 1 and "models" in first["failed"][0]["error"]
    assert (out / "winged_dolphin.glb").exists() and (out / "winged_dolphin.report.json").exists()
    (src / "broken.mix.json").unlink()
    assert main(["--quiet", "build", str(src), "--out-dir", str(out)]) == 0
    second = json.loads(capsys.readouterr().out)
    assert second["built"] == [] and len(second["skipped"]) == 1
    (src / "winged_dolphin.mix.json").write_text(json.dumps(dict(recipe, animations=["fish:swim"])))
    assert main(["--quiet", "build", str(src), "--out-dir", str(out)]) == 0
    third = json.loads(capsys.readouterr().out)
    assert len(third["built"]) == 1 and third["skipped"] == []


def _dolphin_recipe(name="winged_dolphin"):
    return {"name": name,
            "models": {"fish": {"path": "dolphin.glb"}, "bird": {"path": "bird.glb"}},
            "actions": [{"op": "attach", "target": "fish:body", "source": "bird:wing_01.l"}], "animations": "none"}


def test_two_recipes_writing_one_output_are_refused(tmp_path, capsys):
    import shutil
    src = tmp_path / "recipes"
    for sub in ("a", "b"):
        (src / sub).mkdir(parents=True)
        for f in ("dolphin.glb", "bird.glb"):
            shutil.copy(SAMPLES / f, src / sub / f)
        (src / sub / "w.mix.json").write_text(json.dumps(_dolphin_recipe()))
    assert main(["build", str(src), "--out-dir", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert "both write" in err and "a/w.mix.json" in err and "b/w.mix.json" in err and len(err.splitlines()) == 1
    assert not (tmp_path / "out" / "winged_dolphin.glb").exists()


def test_a_moved_project_rebuilds_nothing(tmp_path, capsys):
    """The manifest names recipes and outputs relative to the output folder."""
    import shutil
    proj = tmp_path / "proj"
    (proj / "recipes").mkdir(parents=True)
    for f in ("dolphin.glb", "bird.glb"):
        shutil.copy(SAMPLES / f, proj / "recipes" / f)
    (proj / "recipes" / "w.mix.json").write_text(json.dumps(_dolphin_recipe()))
    assert main(["--quiet", "build", str(proj / "recipes"), "--out-dir", str(proj / "out")]) == 0
    assert len(json.loads(capsys.readouterr().out)["built"]) == 1
    manifest = json.loads((proj / "out" / ".skinmixer-build.json").read_text())
    assert list(manifest) == ["../recipes/w.mix.json"] and manifest["../recipes/w.mix.json"]["output"] == "winged_dolphin.glb"
    moved = tmp_path / "elsewhere"
    shutil.move(str(proj), str(moved))
    assert main(["--quiet", "build", str(moved / "recipes"), "--out-dir", str(moved / "out")]) == 0
    again = json.loads(capsys.readouterr().out)
    assert again["built"] == [] and len(again["skipped"]) == 1


@pytest.mark.slow
def test_parallel_build_reports_each_recipe_as_it_finishes(tmp_path, capsys):
    import shutil
    src = tmp_path / "recipes"
    src.mkdir()
    for f in ("dolphin.glb", "bird.glb"):
        shutil.copy(SAMPLES / f, src / f)
    for k in range(2):
        (src / f"w{k}.mix.json").write_text(json.dumps(_dolphin_recipe(f"w{k}")))
    assert main(["--log-format", "json", "build", str(src), "--out-dir", str(tmp_path / "out"), "--jobs", "2"]) == 0
    lines = [json.loads(x) for x in capsys.readouterr().err.splitlines()]
    built = [x for x in lines if x["stage"] == "build"]
    assert len(built) == 2 and all(x["message"].startswith("built ") for x in built)


@pytest.mark.slow
def test_concurrent_builds_into_one_folder_keep_each_others_entries(tmp_path):
    """Two builds of different recipe sets into one --out-dir at once: the manifest is merged
    under a lock, so neither run loses the other's entry (both used to read it at the start
    and write it at the end: the later write dropped the earlier build's recipes)."""
    import subprocess
    import sys
    out = tmp_path / "out"
    procs = []
    for k in range(2):
        src = tmp_path / f"set{k}"
        src.mkdir()
        rec = _dolphin_recipe(f"w{k}")
        for m in rec["models"].values():
            m["path"] = str(SAMPLES / m["path"])
        (src / f"w{k}.mix.json").write_text(json.dumps(rec))
        procs.append(subprocess.Popen([sys.executable, "-m", "skinmixer", "--quiet", "build", str(src), "--out-dir",
                                       str(out)], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True))
    for p in procs:
        assert p.wait(timeout=300) == 0, p.stderr.read()
    manifest = json.loads((out / ".skinmixer-build.json").read_text())
    assert sorted(manifest) == ["../set0/w0.mix.json", "../set1/w1.mix.json"]
    assert not [f for f in out.iterdir() if f.name.endswith(".tmp")]
