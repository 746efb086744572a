"""A real client: Blender 3.4 imports what we write (bones, vertex groups, actions, pose)."""

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from scipy.spatial import cKDTree

from conftest import asset, mixed_sample, tool_missing
from skinmixer.gltf import read, write
from skinmixer.skinning import pose

SCRIPT = Path(__file__).parent / "blender" / "inspect_glb.py"


def _blender(glb, out, clip, time):
    exe = shutil.which("blender")
    if exe is None:
        tool_missing("blender not installed (apt-get install blender python3-numpy); .ci/run installs it")
    r = subprocess.run([exe, "-b", "--factory-startup", "--python-exit-code", "1", "--python", str(SCRIPT), "--",
                        str(glb), str(out), clip, str(time)], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stdout[-3000:] + r.stderr[-3000:]
    return json.loads(Path(out).read_text())


# inspect_glb.py run on each job in turn inside one Blender: it starts from the factory
# settings every time, as a fresh Blender does.
_MANY = """import json, runpy, sys, traceback
jobs = json.loads(sys.argv[sys.argv.index("--") + 1])
for job in jobs:
    sys.argv = [sys.argv[0], "--", *job]
    try:
        runpy.run_path(SCRIPT, run_name="__main__")
    except Exception:
        with open(job[1] + ".error", "w") as f:
            f.write(traceback.format_exc())
"""


def _blender_many(jobs) -> dict:
    """``_blender`` for many (glb, out, clip, time) jobs with one Blender start (about a second
    each otherwise): {glb: what inspect_glb.py wrote, or the error text of that job}."""
    exe = shutil.which("blender")
    if exe is None:
        tool_missing("blender not installed (apt-get install blender python3-numpy); .ci/run installs it")
    args = [(str(glb), str(out), clip, str(time)) for glb, out, clip, time in jobs]
    code = _MANY.replace("SCRIPT", repr(str(SCRIPT)))
    r = subprocess.run([exe, "-b", "--factory-startup", "--python-exit-code", "1", "--python-expr", code, "--",
                        json.dumps(args)], capture_output=True, text=True, timeout=300 * len(jobs))
    assert r.returncode == 0, r.stdout[-3000:] + r.stderr[-3000:]
    found = {}
    for (glb, *_), (_, info, _, _) in zip(jobs, args):
        error = Path(info + ".error")
        found[glb] = error.read_text() if error.exists() else json.loads(Path(info).read_text())
    return found


@pytest.mark.parametrize("name,clip,time", [("cesium_man", "", 1.0), ("fox", "Walk", 0.5)])
def test_blender_imports_our_output(tmp_path, name, clip, time):
    m = read(asset(name))
    clip = next(c.name for c in m.clips if c.name.startswith(clip))
    glb = tmp_path / f"{name}.glb"
    write(m, glb)
    info = _blender(glb, tmp_path / "info.json", clip, time)
    assert set(info["bones"]) == set(m.skeleton.names)
    for j, name_ in enumerate(m.skeleton.names):
        p = m.skeleton.parents[j]
        assert info["bones"][name_] == (m.skeleton.names[p] if p >= 0 else None)
    weighted = {m.skeleton.names[j] for j in np.unique(m.skin.joints[m.skin.weights > 0])}
    assert weighted <= set(info["vertex_groups"])
    assert all(any(a.startswith(c.name) for a in info["actions"]) for c in m.clips)
    # Blender's evaluated mesh against our CPU LBS, as point sets (Blender reorders vertices).
    ours = pose(m, clip, time)
    theirs = np.array(info["posed"])
    diag = np.linalg.norm(np.ptp(ours, axis=0))
    d1 = cKDTree(ours).query(theirs)[0].max() / diag
    d2 = cKDTree(theirs).query(ours)[0].max() / diag
    print(f"blender vs CPU LBS, {name}: {max(d1, d2):.2e} of the bbox diagonal")
    assert max(d1, d2) < 1e-4, (d1, d2)


def test_blender_imports_a_mix(tmp_path):
    from conftest import mixed_sample
    from skinmixer import save
    r = mixed_sample("centaur")                        # the session's mix, only read here
    glb = tmp_path / "centaur.glb"
    save(r.model, glb)
    info = _blender(glb, tmp_path / "info.json", "horse.walk", 0.3)
    assert set(info["bones"]) == set(r.model.skeleton.names)
    assert all(any(a.startswith(c.name) for a in info["actions"]) for c in r.model.clips)
    ours = pose(r.model, "horse.walk", 0.3)
    theirs = np.array(info["posed"])
    diag = np.linalg.norm(np.ptp(ours, axis=0))
    assert cKDTree(ours).query(theirs)[0].max() / diag < 1e-4


ADDON = Path(__file__).parents[1] / "integrations" / "blender" / "skinmixer_addon.py"


@pytest.mark.blender
@pytest.mark.slow
def test_blender_addon_imports_a_recipe_and_exports_inputs(tmp_path):
    """The add-on, installed and enabled as a user would in Blender 3.4 (headless): File >
    Import > SkinMixer recipe runs the mix and imports the glb with its actions; a broken
    recipe gives the tool's one-line error; the export writes the armature as a glb input
    that our reader accepts."""
    exe = shutil.which("blender")
    if exe is None:
        tool_missing("blender not installed (apt-get install blender python3-numpy); .ci/run installs it")
    tool = Path(sys.executable).with_name("skinmixer")
    samples = Path(__file__).parents[1] / "sample_assets"
    rec = json.loads((samples / "centaur.mix.json").read_text())
    for spec in rec["models"].values():
        spec["path"] = str(samples / spec["path"])
    recipe, bad = tmp_path / "centaur.mix.json", tmp_path / "bad.mix.json"
    recipe.write_text(json.dumps(rec))
    rec["actions"][0]["source"] = "human:spine_10"
    bad.write_text(json.dumps(rec))
    out, info = tmp_path / "inputs", tmp_path / "addon.json"
    # The add-on installs into a user scripts folder of the test's own, not the machine's.
    env = dict(os.environ, BLENDER_USER_SCRIPTS=str(tmp_path / "scripts"), BLENDER_USER_CONFIG=str(tmp_path / "config"))
    r = subprocess.run([exe, "-b", "--factory-startup", "--python-exit-code", "1", "--python",
                        str(SCRIPT.with_name("addon_check.py")), "--", str(ADDON), str(tool), str(recipe), str(bad),
                        str(out), str(info)], capture_output=True, text=True, timeout=300, env=env)
    assert r.returncode == 0, r.stdout[-3000:] + r.stderr[-3000:]
    seen = json.loads(info.read_text())
    assert seen["menus"] == {"import": True, "export": True}
    m = mixed_sample("centaur").model
    assert seen["import"] == ["FINISHED"] and sorted(seen["bones"]) == sorted(m.skeleton.names)
    assert all(any(a.startswith(c.name) for a in seen["actions"]) for c in m.clips)
    assert seen["meshes"] >= 1
    assert "skinmixer failed on" in seen["bad"] and "skinmixer: error:" in seen["bad"] and "spine_10" in seen["bad"]
    assert seen["export"] == ["FINISHED"]
    written = sorted(out.glob("*.glb"))
    assert len(written) == 1
    back = read(written[0])
    assert sorted(back.skeleton.names) == sorted(m.skeleton.names) and len(back.clips) >= len(m.clips)
