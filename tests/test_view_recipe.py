"""`skinmixer view` on a recipe (issue 21): the mixes in the background with --watch, joint
picking, quick edits written back. Window tests run the real window under Xvfb; the pure
parts (picking, edits, overlay) are tested headless."""

import json
import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from conftest import ROOT, virtual_display
from skinmixer.gltf import read
from skinmixer.skinning import global_transforms, lbs, local_poses, skinning_matrices

SAMPLES = ROOT / "sample_assets"
SIZE = (1024, 768)


def _recipe(tmp_path, name, **models) -> Path:
    d = json.loads((SAMPLES / f"{name}.mix.json").read_text())
    for k, m in d["models"].items():
        m["path"] = str(SAMPLES / m["path"])
        m.update(models.get(k, {}))
    path = tmp_path / f"{name}.mix.json"
    path.write_text(json.dumps(d, indent=2))
    return path


@pytest.fixture(scope="module")
def display():
    with virtual_display() as d:
        yield d


def _view(display, *args, wait=True, timeout=180):
    cmd = [sys.executable, "-m", "skinmixer", "view", *map(str, args)]
    env = dict(os.environ, DISPLAY=display)
    if not wait:
        return subprocess.Popen(cmd, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    r = subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=timeout)
    assert r.returncode == 0, r.stderr[-3000:]
    return r


def _script(tmp_path, steps) -> Path:
    path = tmp_path / f"script-{len(list(tmp_path.glob('script-*')))}.json"
    path.write_text(json.dumps(steps))
    return path


def _pick(x, y, inputs=False) -> list:
    """Script: wait for the model, the rest pose, (the inputs,) the cursor at x, y, a click."""
    return [{"wait": "result"}, {"rest": True}, *([{"inputs": True}] if inputs else []), {"cursor": [x, y]},
            {"frames": 2}, {"click": True}, {"clipboard": True}, {"exit": True}]


def _events(log):
    return [json.loads(x) for x in log.read_text().splitlines()] if log.exists() else []


def _foreground(png) -> int:
    from PIL import Image
    img = np.asarray(Image.open(png).convert("RGB")).astype(int)[120:]       # below the overlay
    return int((np.abs(img - [237, 240, 245]).sum(axis=2) > 40).sum())


@pytest.mark.slow
@pytest.mark.gpu
def test_watch_remixes_on_save_and_keeps_the_last_good_result(tmp_path, display):
    """Open a recipe with --watch: the preview, then the full mix; the recipe is saved with
    a smaller horse and the window swaps the new mix in; a broken save shows its error and
    keeps that mix on screen. The window keeps drawing while the mixes run."""
    recipe = _recipe(tmp_path, "centaur")
    log, shots = tmp_path / "frames.jsonl", tmp_path / "shots"
    shots.mkdir()
    p = _view(display, recipe, "--watch", "--frame-log", log, "--shots", shots, "--exit-after-mixes", "3",
              "--screenshot", tmp_path / "last.png", wait=False)
    try:
        def wait_for(cond, what, seconds=120):
            end = time.monotonic() + seconds
            while time.monotonic() < end:
                if cond(_events(log)):
                    return
                assert p.poll() is None, p.stderr.read()[-3000:]
                time.sleep(0.1)
            raise AssertionError(f"no {what} within {seconds} s")

        full = lambda ev: [e for e in ev if e.get("event") == "result" and e["kind"] == "full"]   # noqa: E731
        wait_for(lambda ev: any(e.get("event") == "shot" for e in ev), "first full mix")
        d = json.loads(recipe.read_text())
        d["models"]["horse"]["scale"] = 1.0
        recipe.write_text(json.dumps(d, indent=2))
        wait_for(lambda ev: len(full(ev)) == 2 and sum(e.get("event") == "shot" for e in ev) == 2, "re-mix")
        d["actions"][0]["target"] = "horse:nekc_01"
        recipe.write_text(json.dumps(d, indent=2))
        wait_for(lambda ev: any(e.get("event") == "error" for e in ev), "the broken save's error")
        assert p.wait(timeout=60) == 0, p.stderr.read()[-3000:]
    finally:
        if p.poll() is None:
            p.kill()
    ev = _events(log)
    kinds = [e["kind"] for e in ev if e.get("event") == "result"]
    assert kinds == ["preview", "full", "preview", "full"]
    # A frame count bounds each swap: the full mix is on screen within a few seconds of frames
    # of the start, and of the save.
    first_full = next(e["frame"] for e in ev if e.get("event") == "result" and e["kind"] == "full")
    changed = next(e["frame"] for e in ev if e.get("event") == "changed")
    second_full = [e["frame"] for e in ev if e.get("event") == "result" and e["kind"] == "full"][1]
    assert first_full < 400 and 0 < second_full - changed < 400
    # The smaller horse covers less of the same camera's frame.
    a, b = _foreground(shots / "mix-1.png"), _foreground(shots / "mix-2.png")
    assert b < 0.85 * a, (a, b)
    # Responsive while a mix runs in the child process: frames keep coming, none stalls.
    busy = [e["dt"] for e in ev if "dt" in e and e["state"] == "full"][1:]
    assert len(busy) >= 10 and max(busy) < 0.5 and float(np.median(busy)) < 0.15, (len(busy), max(busy))
    error = next(e["error"] for e in ev if e.get("event") == "error")
    assert error.startswith("skinmixer: error:") and "nekc_01" in error
    # The last frame still shows the good mix, with the error in red in the overlay.
    from PIL import Image
    last = np.asarray(Image.open(tmp_path / "last.png").convert("RGB")).astype(int)
    assert _foreground(tmp_path / "last.png") > 0.8 * b
    red = (last[:200, :700, 0] > 200) & (last[:200, :700, 1] < 140) & (last[:200, :700, 2] < 130)
    assert red.sum() > 20


def _rest_joints(path):
    m = read(path)
    sk = m.skeleton
    G = global_transforms(sk, *local_poses(sk, None, [0.0]))[0]
    rest = lbs(m.mesh.positions, m.skin, skinning_matrices(sk, G))
    return m, G[:, :3, 3], (rest.min(0), rest.max(0))


@pytest.mark.slow
@pytest.mark.gpu
def test_picking_the_joint_under_the_cursor(tmp_path, display):
    """The cursor is put where a known joint projects (the camera's own projection, computed
    here); the hover names it and a click prints the reference: on a glb, and on a recipe's
    inputs side by side (the donor in the right half)."""
    from skinmixer_viewer.renderer import project
    m, joints, box = _rest_joints(SAMPLES / "humanoid.glb")
    j = m.skeleton.index("lowerarm.l")
    x, y = project(SIZE, joints[[j]], box)[0]
    r = _view(display, SAMPLES / "humanoid.glb", "--script", _script(tmp_path, _pick(x, y)))
    assert r.stdout.strip().splitlines() == ["humanoid:lowerarm.l", "clipboard: humanoid:lowerarm.l"]
    # The recipe's inputs: the human left, the dog right, each in half the window.
    recipe = _recipe(tmp_path, "humanoid_tail")
    dog, joints, box = _rest_joints(SAMPLES / "quadruped.glb")
    k = dog.skeleton.index("tail_02")
    x, y = project((SIZE[0] // 2, SIZE[1]), joints[[k]], box)[0]
    r = _view(display, recipe, "--script", _script(tmp_path, _pick(x + SIZE[0] // 2, y, inputs=True)))
    assert r.stdout.strip().splitlines() == ["dog:tail_02", "clipboard: dog:tail_02"]


@pytest.mark.slow
@pytest.mark.gpu
def test_a_nudge_writes_the_recipe_by_exactly_the_step_and_remixes(tmp_path, display):
    from skinmixer_viewer.recipe_edit import ANGLE_STEP, SCALE_STEP
    recipe = _recipe(tmp_path, "humanoid_tail")
    log = tmp_path / "frames.jsonl"
    script = _script(tmp_path, [{"wait": "full"}, {"key": "period"}, {"key": "1"}, {"wait": "full", "count": 2},
                                {"exit": True}])
    r = _view(display, recipe, "--watch", "--script", script, "--frame-log", log)
    d = json.loads(recipe.read_text())
    dog = d["models"]["dog"]
    assert dog["scale"] == pytest.approx(SCALE_STEP, abs=1e-9) and dog["pose"] == {"tail_01": [ANGLE_STEP, 0.0, 0.0]}
    assert r.stdout.splitlines() == [f"{recipe.name}: dog scale = {SCALE_STEP}",
                                     f"{recipe.name}: dog pose = [{ANGLE_STEP}, 0.0, 0.0]"]
    ev = _events(log)
    edits = [e["frame"] for e in ev if e.get("event") == "edit"]
    after = [e for e in ev if e.get("event") == "result" and e["kind"] == "full" and e["frame"] > max(edits)]
    assert len(edits) == 2 and len(after) == 1           # re-mixed with both edits


# --- headless ------------------------------------------------------------------------------

def test_pick_joint_prefers_the_joint_at_the_cursor():
    from skinmixer_viewer.picking import pick_joint
    screen = np.array([[100.0, 100], [100, 200], [100, 300], [200, 200]])
    parents = np.array([-1, 0, 1, 1])
    assert pick_joint(screen, parents, (100, 200)) == 1          # on joint 1: its bone, not its children's
    assert pick_joint(screen, parents, (104, 250)) == 2          # along the bone from 1 to 2
    assert pick_joint(screen, parents, (150, 203)) == 3
    assert pick_joint(screen, parents, (400, 400)) == -1         # nothing within reach
    assert pick_joint(np.zeros((0, 2)), np.zeros(0, dtype=int), (0, 0)) == -1


def test_nudges_are_exact_steps():
    from skinmixer_viewer.recipe_edit import editable_actions, nudge, offset_step
    d = {"models": {"a": {"path": "a.glb"}, "b": {"path": "b.glb", "scale": "auto"}},
         "actions": [{"op": "remove", "target": "a:x"}, {"op": "attach", "target": "a:hip", "source": "b:tail"}]}
    assert editable_actions(d) == [(1, "b", "tail")]
    assert nudge(d, "b", "scale", current_scale=2.0)["models"]["b"]["scale"] == 2.1
    assert nudge(d, "b", "scale", sign=-1, current_scale=2.1)["models"]["b"]["scale"] == pytest.approx(2.0)
    assert nudge(d, "b", "pose", axis=2, sign=-1, joint="tail")["models"]["b"]["pose"] == {"tail": [0.0, 0.0, -15.0]}
    off = nudge(d, "b", "offset", axis=1, diagonal=2.5)["models"]["b"]["offset"]
    assert off == [0.0, offset_step(2.5), 0.0] and offset_step(2.5) == 0.025
    assert d["models"]["b"] == {"path": "b.glb", "scale": "auto"}           # the input is not changed


def test_overlay_draws_text():
    from skinmixer_viewer.overlay import RED, draw_lines
    img = np.full((100, 300, 3), 240, dtype=np.uint8)
    out = draw_lines(img, [("skinmixer: error: x", RED)])
    assert out.shape == img.shape and (out != img).any() and (img == 240).all()
    assert ((out[..., 0] > 200) & (out[..., 1] < 140)).sum() > 5


@pytest.mark.slow
@pytest.mark.gpu
def test_inline_form_saves_the_recipe_it_edits(tmp_path, display):
    """`view A.glb B.glb --attach ... --save-recipe R`: the recipe `mix --save-recipe` writes,
    which the window then mixes and edits."""
    from skinmixer.cli import main
    h, q = SAMPLES / "humanoid.glb", SAMPLES / "quadruped.glb"
    ref = tmp_path / "ref.mix.json"
    assert main(["--quiet", "mix", str(h), str(q), "--attach", "humanoid:pelvis=quadruped:tail_01", "-o",
                 str(tmp_path / "x.glb"), "--save-recipe", str(ref)]) == 0
    saved = tmp_path / "view.mix.json"
    script = _script(tmp_path, [{"wait": "full"}, {"key": "period"}, {"wait": "full", "count": 2}, {"exit": True}])
    _view(display, h, q, "--attach", "humanoid:pelvis=quadruped:tail_01", "--save-recipe", saved, "--script", script)
    d, r = json.loads(saved.read_text()), json.loads(ref.read_text())
    assert d["models"]["quadruped"].pop("scale") == 1.05 and r["models"]["quadruped"].pop("scale", 1.0) == 1.0
    assert d == r


def test_view_refusals(tmp_path, capsys):
    from skinmixer.cli import main
    assert main(["view", str(SAMPLES / "humanoid.glb"), "--watch"]) == 2
    assert "--watch: only on a recipe" in capsys.readouterr().err
    bad = tmp_path / "bad.mix.json"
    bad.write_text('{"models": {}}')
    assert main(["view", str(bad)]) == 2                    # refused before any window opens
    assert "bad.mix.json" in capsys.readouterr().err


@pytest.mark.slow
def test_the_watch_sees_an_input_saved(tmp_path):
    """A MixSession with watching restarts its mixes when an input file (not only the recipe)
    is saved; a failure keeps the last result and names the error (headless: no window)."""
    from skinmixer_viewer.session import MixSession
    src = SAMPLES / "humanoid.glb"
    mine = tmp_path / "humanoid.glb"
    mine.write_bytes(src.read_bytes())
    d = json.loads((SAMPLES / "humanoid_tail.mix.json").read_text())
    d["models"]["human"]["path"] = str(mine)
    d["models"]["dog"]["path"] = str(SAMPLES / "quadruped.glb")
    recipe = tmp_path / "r.mix.json"
    recipe.write_text(json.dumps(d))
    s = MixSession(recipe, watch=True)
    try:
        def until(cond, seconds=120):
            end = time.monotonic() + seconds
            while time.monotonic() < end:
                res = s.poll()
                if cond(res):
                    return res
                time.sleep(0.05)
            raise AssertionError("timed out")
        assert until(lambda r: r is not None and r.kind == "full").model.skeleton.n_joints > 0
        assert s.changes == 0 and s.origins["pelvis"] == "human:pelvis"
        time.sleep(0.3)
        mine.write_bytes(b"not a glb")                   # a broken save of an input
        until(lambda r: s.error != "")
        assert s.changes == 1 and "humanoid.glb" in s.error and s.error.startswith("skinmixer: error:")
        mine.write_bytes(src.read_bytes())
        until(lambda r: r is not None and r.kind == "full")
        assert s.changes == 2 and s.error == ""
    finally:
        s.close()
