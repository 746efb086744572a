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
