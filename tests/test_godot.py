"""Godot as a client: the recipe import plugin (integrations/godot), run headless in Debian's
Godot 3.2 (the end-to-end outputs' own import check is in test_pipeline.py)."""

import json
import shutil
import subprocess
import time
from pathlib import Path

import numpy as np
import pytest

from conftest import ROOT
from godot_client import CHECK, compare, godot_exe, godot_export_pack, godot_run
from skinmixer.gltf import read, write

ADDON = ROOT / "integrations" / "godot" / "godot3" / "addons" / "skinmixer"
SAMPLES = ROOT / "sample_assets"
EXE = Path(shutil.which("skinmixer") or Path(__file__).parents[1] / ".venv" / "bin" / "skinmixer")


def _project(tmp_path, recipes: dict) -> Path:
    """A Godot 3 project with the plugin enabled, the skinmixer executable set, and the
    recipes {file name: recipe dict}; the inputs stay outside the project."""
    p = tmp_path / "project"
    shutil.copytree(ADDON, p / "addons" / "skinmixer")
    (p / "project.godot").write_text(
        'config_version=4\n[application]\nconfig/name="skinmixer-plugin-test"\n'
        '[editor_plugins]\nenabled=PoolStringArray( "skinmixer" )\n'
        f'[skinmixer]\nexecutable="{EXE}"\n')
    for name, rec in recipes.items():
        (p / name).write_text(json.dumps(rec, indent=2))
    return p


def _centaur(inputs: Path, **horse) -> dict:
    rec = json.loads((SAMPLES / "centaur.mix.json").read_text())
    for spec in rec["models"].values():
        src = SAMPLES / spec["path"]
        if not (inputs / src.name).exists():
            inputs.mkdir(exist_ok=True)
            shutil.copyfile(src, inputs / src.name)
        spec["path"] = str(inputs / src.name)
    rec["models"]["horse"].update(horse)
    return rec


def _seen(project: Path, res: str) -> dict:
    out = project / "seen.json"
    log = godot_run(project, "-s", str(CHECK), env={"SKINMIXER_GODOT_FILES": res, "SKINMIXER_GODOT_OUT": str(out)})
    assert "SKINMIXER_GODOT_CHECK_DONE" in log, log[-3000:]
    return json.loads(out.read_text())[0]


def _imported(project: Path, recipe: str) -> tuple[Path, Path]:
    """(the glb the plugin mixed, its report) for a recipe of the project."""
    glb = list((project / ".import").glob(f"{recipe}-*.glb"))
    assert len(glb) == 1, sorted(p.name for p in (project / ".import").iterdir())
    return glb[0], glb[0].with_suffix(".report.json")


def test_plugin_imports_a_recipe_as_the_mixed_scene(tmp_path):
    godot_exe()
    p = _project(tmp_path, {"centaur.mix.json": _centaur(tmp_path / "inputs")})
    log = godot_export_pack(p, ["centaur.mix.json"])
    assert list((p / ".import").glob("centaur.mix.json-*.scn")), log[-3000:]
    glb, report = _imported(p, "centaur.mix.json")
    # The plugin ran the tool: its glb is the recipe's mix, byte for byte.
    ref = tmp_path / "ref.glb"
    subprocess.run([str(EXE), "--quiet", "mix", str(p / "centaur.mix.json"), "-o", str(ref)], check=True)
    assert glb.read_bytes() == ref.read_bytes()
    # The recipe loads as a scene with the mixed skeleton and every clip, and its joints move
    # as ours do.
    seen = _seen(p, "res://centaur.mix.json")
    found = compare(glb, seen)
    assert found["bones"] == 42 and found["clips"] == 6 and found["worst"] < 1e-4
    assert json.loads(report.read_text())["mesh"]["open_seam_edges"] == 0


def test_plugin_reports_the_one_line_error_and_refuses_other_json(tmp_path):
    godot_exe()
    bad = _centaur(tmp_path / "inputs")
    bad["actions"][0]["target"] = "horse:nekc_01"
    p = _project(tmp_path, {"bad.mix.json": bad, "data.json": {"not": "a recipe"}})
    log = godot_export_pack(p, ["bad.mix.json", "data.json"])
    assert not list((p / ".import").glob("bad.mix.json-*.scn"))
    line = next(x for x in log.splitlines() if "skinmixer failed on res://bad.mix.json" in x)
    assert "(exit 2): skinmixer: error:" in line and "nekc_01" in line and "did you mean 'neck_01'" in line
    assert "res://data.json: not a SkinMixer recipe" in log


def _wait_for(cond, seconds: float, what: str, proc):
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        if cond():
            return
        assert proc.poll() is None, f"the editor exited while waiting for {what}"
        time.sleep(0.2)
    raise AssertionError(f"gave up waiting {seconds} s for {what}")


def test_open_editor_reimports_when_the_recipe_or_an_input_changes(tmp_path):
    """The editor stays open (as an artist's would); the recipe is edited, then an input glb
    is replaced: each time the plugin re-mixes and the scene changes accordingly."""
    exe = godot_exe()
    inputs = tmp_path / "inputs"
    p = _project(tmp_path, {"centaur.mix.json": _centaur(inputs)})
    godot_export_pack(p, ["centaur.mix.json"])                  # the first import
    glb, report = _imported(p, "centaur.mix.json")
    before = read(glb)
    editor = subprocess.Popen([exe, "--path", str(p), "--editor"], stdout=subprocess.PIPE,
                              stderr=subprocess.STDOUT, text=True)
    try:
        stamps = p / ".import" / "skinmixer-inputs.json"
        stamp = stamps.read_text()
        time.sleep(1.0)
        (p / "centaur.mix.json").write_text(json.dumps(_centaur(inputs, scale=1.2), indent=2))
        _wait_for(lambda: stamps.read_text() != stamp, 60, "the recipe's re-import", editor)
        scaled = read(glb)
        # The horse is smaller: its rest skeleton's height shrinks by 1.2 / 1.6.
        h0, h1 = (np.ptp(m.mesh.positions[:, 1]) for m in (before, scaled))
        assert h1 < 0.9 * h0
        stamp = stamps.read_text()
        human = read(inputs / "humanoid.glb")
        human.clips = human.clips[:1]
        write(human, inputs / "humanoid.glb")
        _wait_for(lambda: stamps.read_text() != stamp, 60, "the input's re-import", editor)
        assert len(read(glb).clips) == len(scaled.clips) - (len(read(SAMPLES / "humanoid.glb").clips) - 1)
    finally:
        editor.kill()
        (tmp_path / "editor.log").write_text(editor.communicate()[0])


def _as_godot_sees(path: Path) -> dict:
    """What check.gd would print for a glb, made from our own evaluation (no Godot)."""
    from godot_client import godot_name, skin_joint_names
    from skinmixer.skinning import global_transforms, local_poses
    m = read(path)
    sk = m.skeleton
    order = [sk.names.index(n) for n in skin_joint_names(path)]
    where = {j: i for i, j in enumerate(order)}
    bones = [[sk.names[j], where.get(sk.parents[j], -1)] for j in order]
    anims = []
    for c in m.clips:
        samples = []
        for t in (0.3 * c.end, 0.7 * c.end):
            G = global_transforms(sk, *local_poses(sk, c, np.array([t])))[0][order]
            flat = np.concatenate([np.swapaxes(G[:, :3, :3], 1, 2).reshape(-1, 9), G[:, :3, 3]], axis=1)
            samples.append({"time": t, "world": flat.tolist()})
        anims.append({"name": godot_name(c.name), "length": c.end, "samples": samples})
    return {"file": str(path), "bones": bones, "animations": anims}


def test_compare_catches_what_differs(tmp_path):
    """The import check can fail: a joint moved, a clip missing or a parent changed in what
    the engine saw is reported."""
    path = SAMPLES / "humanoid.glb"
    seen = _as_godot_sees(path)
    assert compare(path, seen)["worst"] < 1e-9
    moved = json.loads(json.dumps(seen))
    moved["animations"][1]["samples"][0]["world"][5][10] += 1e-3 * 2.0     # an origin, ~1e-3 of the diagonal
    assert compare(path, moved)["worst"] > 1e-4
    fewer = dict(seen, animations=seen["animations"][1:])
    with pytest.raises(AssertionError, match="clips"):
        compare(path, fewer)
    reparented = json.loads(json.dumps(seen))
    reparented["bones"][3][1] = 0
    with pytest.raises(AssertionError, match="parent differs"):
        compare(path, reparented)
