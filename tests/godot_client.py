"""Godot 3 as a real client: import glb files headless and compare what it sees with our own
evaluation (../shared/reference/godot-headless.md has the facts this relies on)."""

from __future__ import annotations

import json
import os
import re
import shutil
import struct
import subprocess
from pathlib import Path

import numpy as np

from conftest import tool_missing

CHECK = Path(__file__).parent / "godot" / "check.gd"

# (glb name, compare() result) of every output checked this session: conftest prints a summary.
GODOT_SUMMARY: list = []

# Godot's defaults bake clips at 15 fps and run a lossy optimizer; 120 fps and no optimizer
# keep every joint within ~1e-5 of the glTF sampler.
IMPORT = """[remap]
importer="scene"
[params]
animation/fps=120
animation/optimizer/enabled=false
"""
PRESETS = """[preset.0]
name="pck"
platform="Linux/X11"
runnable=true
export_filter="resources"
export_files=PoolStringArray( {files} )
include_filter=""
exclude_filter=""
[preset.0.options]
"""


def godot_exe() -> str:
    """The Godot 3 binary (Debian's godot3-server needs no display); skips without it."""
    for name in ("godot3-server", "godot3"):
        exe = shutil.which(name)
        if exe:
            return exe
    tool_missing("Godot 3 not installed (apt-get install godot3-server); .ci/run installs it")


def godot_run(project: Path, *args, env=None, timeout=300) -> str:
    """stdout + stderr of one Godot run in ``project``; its exit code says nothing (a failed
    script exits 0), so callers look for what it should have written."""
    e = {k: v for k, v in os.environ.items() if not k.startswith("XDG_") or v}
    e.update(env or {})
    try:
        r = subprocess.run([godot_exe(), "--path", str(project), *args], capture_output=True, text=True,
                           timeout=timeout, env=e)
    except subprocess.TimeoutExpired as err:
        raise AssertionError(f"godot {' '.join(args)} ran over {timeout} s: {err.stdout}") from None
    return r.stdout + r.stderr


def godot_export_pack(project: Path, files: list[str]) -> str:
    """Import every resource of ``project`` with a dummy pck export (``--editor --quit``
    never exits in Godot 3.2.3); returns the log."""
    listed = ", ".join(f'"res://{f}"' for f in files)
    (project / "export_presets.cfg").write_text(PRESETS.format(files=listed))
    return godot_run(project, "--export-pack", "pck", str(project / "import.pck"))


def godot_import(paths: list[Path], project: Path) -> list[dict]:
    """What Godot sees in each glb (check.gd's JSON: bones, animations, world transforms),
    all imported in one project."""
    project.mkdir(parents=True, exist_ok=True)
    (project / "project.godot").write_text('config_version=4\n[application]\nconfig/name="skinmixer-check"\n')
    names = []
    for i, p in enumerate(paths):
        names.append(f"model_{i}.glb")
        shutil.copyfile(p, project / names[-1])
        (project / f"{names[-1]}.import").write_text(IMPORT)
    log = godot_export_pack(project, names)
    for n in names:
        assert list((project / ".import").glob(f"{n}-*.scn")), f"Godot did not import {n}: {log[-2000:]}"
    out = project / "check.json"
    log = godot_run(project, "-s", str(CHECK), env={
        "SKINMIXER_GODOT_FILES": ";".join(f"res://{n}" for n in names), "SKINMIXER_GODOT_OUT": str(out)})
    assert "SKINMIXER_GODOT_CHECK_DONE" in log and out.exists(), log[-3000:]
    return json.loads(out.read_text())


def godot_name(name: str) -> str:
    """An animation name as Godot 3.2 rewrites it ('.' and '|' dropped)."""
    return re.sub(r"[.|]", "", name)


def skin_joint_names(path: Path) -> list[str]:
    """The node names of the first skin's joints, in order, read from the glb's JSON chunk."""
    data = Path(path).read_bytes()
    length = struct.unpack_from("<I", data, 12)[0]
    doc = json.loads(data[20:20 + length])
    return [doc["nodes"][j].get("name", "") for j in doc["skins"][0]["joints"]]


def compare(path: Path, seen: dict) -> dict:
    """Godot's view of one glb against ours: {"bones": count, "clips": count, "worst": largest
    difference of a joint's world transform (basis and origin) over every clip and sampled
    time, as a fraction of the rest skeleton's bounding-box diagonal}. Raises AssertionError
    naming what differs."""
    from skinmixer.gltf import read
    from skinmixer.skinning import global_transforms, local_poses

    assert "error" not in seen, f"{path}: Godot: {seen['error']}"
    m = read(path)
    sk = m.skeleton
    order = [sk.names.index(n) for n in skin_joint_names(path)]
    assert len(seen["bones"]) == len(order), f"{path}: Godot has {len(seen['bones'])} bones, we {len(order)}"
    where = {j: i for i, j in enumerate(order)}
    for i, (_, parent) in enumerate(seen["bones"]):
        p = sk.parents[order[i]]
        assert parent == (where[p] if p >= 0 else -1), f"{path}: bone {i} ({sk.names[order[i]]}) parent differs"
    rest = global_transforms(sk, *local_poses(sk, None, [0.0]))[0]
    diag = float(np.linalg.norm(np.ptp(rest[:, :3, 3], axis=0))) or 1.0
    godot = {a["name"]: a for a in seen["animations"]}
    assert len(godot) == len(m.clips), f"{path}: Godot has {len(godot)} clips, we {len(m.clips)}"
    worst = 0.0
    for clip in m.clips:
        a = godot.get(godot_name(clip.name))
        assert a is not None, f"{path}: clip {clip.name!r} missing in Godot ({sorted(godot)})"
        # Godot's clip runs from 0 to the last key on the glTF timeline (a clip may start later).
        assert abs(a["length"] - clip.end) < 1e-4 * max(1.0, clip.end), (path, clip.name, a["length"], clip.end)
        times = [s["time"] for s in a["samples"]]
        ours = global_transforms(sk, *local_poses(sk, clip, np.array(times)))[:, order]
        for k, s in enumerate(a["samples"]):
            w = np.array(s["world"], dtype=float).reshape(-1, 4, 3)      # x, y, z columns, origin
            basis = np.swapaxes(w[:, :3], 1, 2)
            d_basis = np.abs(basis - ours[k, :, :3, :3]).max()
            d_origin = np.abs(w[:, 3] - ours[k, :, :3, 3]).max() / diag
            worst = max(worst, float(d_basis), float(d_origin))
    return {"bones": len(order), "clips": len(m.clips), "worst": worst}
