"""Viewer: GPU LBS / DQS against the CPU, DQS volume, golden images, `skinmixer render`.

Regenerate the goldens (after a deliberate visual change) with:
    .venv/bin/python tests/test_viewer.py --regenerate
"""

import sys
from pathlib import Path

import numpy as np
import pytest

from conftest import tool_missing, virtual_display

ROOT = Path(__file__).resolve().parents[1]
GOLDENS = ROOT / "tests" / "goldens"
SAMPLES = ROOT / "sample_assets"
SIZE = (192, 192)


def _ctx():
    pytest.importorskip("moderngl")
    from skinmixer_viewer.context import headless
    try:
        return headless()
    except RuntimeError as e:
        tool_missing(str(e))


@pytest.fixture(scope="module")
def ctx():
    return _ctx()


def _read(name):
    from skinmixer.gltf import read
    return read(SAMPLES / f"{name}.glb")


@pytest.mark.parametrize("skinning", ["lbs", "dqs"])
def test_gpu_matches_cpu(ctx, skinning):
    from skinmixer.skinning import pose
    from skinmixer_viewer import Renderer
    for name, clip, t in (("humanoid", "walk", 0.3), ("bird", "flap", 0.5)):
        m = _read(name)
        r = Renderer(m, (64, 64), ctx=ctx)
        gpu = r.skinned_positions(clip, t, skinning)
        cpu = pose(m, clip, t, skinning)[m.mesh.triangles.reshape(-1)]
        diag = np.linalg.norm(np.ptp(cpu, axis=0))
        assert np.abs(gpu - cpu).max() / diag < 1e-5


def _bent_cylinder():
    """A 2-bone cylinder along +X, bent 90 degrees at its middle (x = 1)."""
    from skinmixer.model import Clip, Materials, Mesh, Model, Skeleton, Skin, Track
    n, rings = 16, 21
    x = np.linspace(0, 2, rings)
    t = 2 * np.pi * np.arange(n) / n
    P = np.array([[xx, 0.2 * np.cos(a), 0.2 * np.sin(a)] for xx in x for a in t])
    F = []
    for i in range(rings - 1):
        for k in range(n):
            a, b, c, d = i * n + k, i * n + (k + 1) % n, (i + 1) * n + (k + 1) % n, (i + 1) * n + k
            F += [[a, b, c], [a, c, d]]
    w1 = np.clip((P[:, 0] - 0.8) / 0.4, 0, 1)
    skin = Skin(np.tile([0, 1], (len(P), 1)), np.stack([1 - w1, w1], 1))
    bind = np.tile(np.eye(4), (2, 1, 1))
    bind[1, 0, 3] = 1.0
    sk = Skeleton(["a", "b"], np.array([-1, 0]), np.array([[0, 0, 0], [1.0, 0, 0]]), np.tile([0, 0, 0, 1.0], (2, 1)),
                  np.ones((2, 3)), bind)
    q = [0, 0, np.sin(np.pi / 4), np.cos(np.pi / 4)]
    clip = Clip("bend", [Track(1, "rotation", np.array([0.0]), np.array([q]))])
    return Model("cyl", Mesh(P, np.array(F), np.zeros(len(F), dtype=np.int64)), sk, skin, [clip], Materials())


def test_dqs_elbow_keeps_volume(ctx):
    from skinmixer_viewer import Renderer
    m = _bent_cylinder()
    r = Renderer(m, (64, 64), ctx=ctx)
    elbow = np.abs(m.mesh.positions[m.mesh.triangles.reshape(-1), 0] - 1.0) < 1e-9
    radii = {}
    for kind in ("lbs", "dqs"):
        p = r.skinned_positions("bend", 0.0, kind)[elbow]
        radii[kind] = np.linalg.norm(p - p.mean(axis=0), axis=1).mean()
    assert radii["dqs"] > 0.198 and radii["lbs"] < 0.18, radii     # rest radius 0.2: LBS loses 14 %


GOLDEN_CASES = {
    "humanoid_rest_lbs": ("humanoid", None, 0.0, "lbs", "shaded"),
    "humanoid_walk_lbs": ("humanoid", "walk", 0.25, "lbs", "shaded"),
    "humanoid_wave_dqs": ("humanoid", "wave", 1.2, "dqs", "shaded"),
    "quadruped_gallop_dqs": ("quadruped", "gallop", 0.2, "dqs", "shaded"),
    "centaur_rest_junction": ("centaur", None, 0.0, "lbs", "junction"),
    "centaur_walk_lbs": ("centaur", "horse.walk", 0.4, "lbs", "shaded"),
    "centaur_wave_dqs": ("centaur", "human.wave", 1.0, "dqs", "shaded"),
    "fox_rest_lbs": ("fox", None, 0.0, "lbs", "shaded"),
    "fox_walk_dqs": ("fox", "Walk", 0.3, "dqs", "shaded"),
    "fox_run_lbs": ("fox", "Run", 0.5, "lbs", "shaded"),
}


def _model(name):
    if name == "centaur":                   # the session's mix of the sample recipe, only read here
        from conftest import mixed_sample
        return mixed_sample("centaur").model
    if name == "fox":                       # a real third-party asset (skipped where absent)
        from conftest import asset
        from skinmixer.gltf import read
        return read(asset("fox"))
    return _read(name)


def _render(ctx, case, defines=None, cache={}):
    from skinmixer_viewer import Renderer
    name, clip, t, kind, mode = GOLDEN_CASES[case]
    if name not in cache:
        cache[name] = _model(name)
    r = Renderer(cache[name], SIZE, ctx=ctx, defines=defines)
    r.set_mode(mode)
    return r.render(clip, t, kind)


def _differs(a, b):
    """Fraction of pixels off by more than 8 levels in any channel."""
    return float((np.abs(a.astype(int) - b.astype(int)).max(axis=2) > 8).mean())


@pytest.mark.parametrize("case", sorted(GOLDEN_CASES))
def test_golden_images(ctx, case, tmp_path):
    from PIL import Image
    img = _render(ctx, case)
    golden = np.asarray(Image.open(GOLDENS / f"{case}.png").convert("RGB"))
    frac = _differs(img, golden)
    if frac > 0.001:
        diff = (np.abs(img.astype(int) - golden.astype(int)).max(axis=2) > 8).astype(np.uint8) * 255
        Image.fromarray(np.hstack([img, golden, np.repeat(diff[..., None], 3, 2)])).save(tmp_path / f"{case}_diff.png")
    assert frac <= 0.001, f"{case}: {frac:.4%} of pixels differ; see {tmp_path / (case + '_diff.png')}"


def test_goldens_catch_a_one_bone_error(ctx):
    """Shifting every joint index by one in the shader must fail the golden comparison."""
    from PIL import Image
    golden = np.asarray(Image.open(GOLDENS / "humanoid_walk_lbs.png").convert("RGB"))
    broken = _render(ctx, "humanoid_walk_lbs", defines={"JOINT_OFFSET": 1})
    assert _differs(broken, golden) > 0.01


def test_render_command(tmp_path):
    _ctx()
    from PIL import Image

    from skinmixer.cli import main
    out = tmp_path / "r.png"
    assert main(["--quiet", "render", str(SAMPLES / "dolphin.glb"), "-o", str(out), "--clip", "swim", "--frames", "3",
                 "--size", "96x80", "--skinning", "dqs"]) == 0
    assert Image.open(out).size == (288, 80)
    assert main(["render", str(SAMPLES / "dolphin.glb"), "-o", str(out), "--size", "9x9"]) == 2


if __name__ == "__main__" and "--regenerate" in sys.argv:
    from PIL import Image
    GOLDENS.mkdir(exist_ok=True)
    c = _ctx()
    for case in GOLDEN_CASES:
        Image.fromarray(_render(c, case)).save(GOLDENS / f"{case}.png")
        print("wrote", GOLDENS / f"{case}.png")


@pytest.mark.slow
@pytest.mark.gpu
def test_view_window_under_xvfb(tmp_path):
    import os
    import subprocess
    with virtual_display("800x600x24") as display:
        shot = tmp_path / "view.png"
        env = dict(os.environ, DISPLAY=display)
        r = subprocess.run([sys.executable, "-m", "skinmixer", "view", str(SAMPLES / "bird.glb"), "--max-frames", "4",
                            "--screenshot", str(shot)], env=env, capture_output=True, text=True, timeout=120)
        assert r.returncode == 0, r.stderr
        from PIL import Image
        img = np.asarray(Image.open(shot).convert("RGB")).astype(int)
        assert (np.abs(img - img[0, 0]).sum(axis=2) > 30).mean() > 0.01      # the bird is drawn
    env = {k: v for k, v in os.environ.items() if k != "DISPLAY"}
    r = subprocess.run([sys.executable, "-m", "skinmixer", "view", str(SAMPLES / "bird.glb")], env=env,
                       capture_output=True, text=True, timeout=60)
    assert r.returncode == 2 and r.stderr.count("\n") == 1 and "headless" in r.stderr


def test_render_gif_and_sequence(tmp_path):
    _ctx()
    from PIL import Image

    from skinmixer.cli import main
    gif, seq = tmp_path / "f.gif", tmp_path / "seq"
    assert main(["--quiet", "render", str(SAMPLES / "bird.glb"), "-o", str(gif), "--clip", "flap", "--size", "64x64",
                 "--fps", "10", "--sequence", str(seq)]) == 0
    with Image.open(gif) as im:
        assert im.n_frames == 9                     # 0.8 s at 10 fps, both ends
    assert len(list(seq.glob("f_*.png"))) == 9
    assert main(["render", str(SAMPLES / "bird.glb"), "-o", str(gif)]) == 2   # a GIF needs a clip


def test_render_turntable_and_weights(tmp_path):
    _ctx()
    from PIL import Image

    from skinmixer.cli import main
    out = tmp_path / "t.png"
    assert main(["--quiet", "render", str(SAMPLES / "humanoid.glb"), "-o", str(out), "--turntable", "3",
                 "--size", "64x64", "--weights", "upperarm.l"]) == 0
    img = np.asarray(Image.open(out).convert("RGB")).astype(int)
    assert img.shape == (64, 192, 3)
    red = (img[..., 0] > 150) & (img[..., 2] < 120)
    blue = (img[..., 2] > 120) & (img[..., 0] < 80)
    assert red.sum() > 5 and blue.sum() > red.sum()          # the upper arm glows, the rest is cold


def test_osmesa_fallback_matches_egl(ctx):
    import ctypes.util
    if ctypes.util.find_library("OSMesa") is None:
        tool_missing("libOSMesa not installed (apt-get install libosmesa6); .ci/run installs it")
    from skinmixer_viewer import Renderer
    from skinmixer_viewer.context import _osmesa
    m = _read("humanoid")
    a = Renderer(m, (96, 96), ctx=ctx).render("walk", 0.2)
    b = Renderer(m, (96, 96), ctx=_osmesa()).render("walk", 0.2)
    assert _differs(a, b) <= 0.001


def test_installed_names(tmp_path):
    """viewer/ and shaders/ install as skinmixer_viewer and skinmixer_shaders, never as bare top-level
    names; setuptools' find cannot rename, so pyproject lists the packages and must name every
    skinmixer subpackage (an editable install would hide a missing one, a wheel would lack it)."""
    import subprocess
    tomllib = pytest.importorskip("tomllib")
    tool = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]
    assert tool["package-dir"] == {"skinmixer_viewer": "viewer", "skinmixer_shaders": "shaders"}
    folders = {".".join(p.parent.relative_to(ROOT).parts) for p in (ROOT / "skinmixer").rglob("*.py")
               if "__pycache__" not in p.parts}
    assert set(tool["packages"]) == folders | {"skinmixer_viewer", "skinmixer_shaders"}
    # Outside the repo, so the checkout's own folders are not on sys.path.
    code = ("import importlib.util as u, skinmixer_shaders, skinmixer_viewer; "
            "print(u.find_spec('viewer'), u.find_spec('shaders'), '#version' in skinmixer_shaders.source('shade.frag'))")
    r = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    assert r.stdout.split() == ["None", "None", "True"]


def _seam_ring(ctx, model, yaw):
    """Per junction pixel on the junction's border: the largest channel difference between its
    shaded colour and the mean of the preserved pixels next to it (colours in [0, 1])."""
    from scipy.ndimage import binary_dilation
    from skinmixer_viewer import Renderer
    r = Renderer(model, (384, 384), ctx=ctx)
    r.set_mode("junction")
    tag = r.render(None, 0.0, "lbs", yaw=yaw).astype(int)
    r.set_mode("shaded")
    img = r.render(None, 0.0, "lbs", yaw=yaw).astype(float) / 255
    red = (tag[..., 0] > 180) & (tag[..., 1] < 90)
    grey = (np.abs(tag[..., 0] - tag[..., 1]) < 12) & (tag[..., 0] < 215)    # preserved, not background
    diffs = []
    for y, x in zip(*np.nonzero(red & binary_dilation(grey))):
        win = (slice(max(y - 1, 0), y + 2), slice(max(x - 1, 0), x + 2))
        if grey[win].any():
            diffs.append(np.abs(img[y, x] - img[win][grey[win]].mean(axis=0)).max())
    return np.array(diffs)


@pytest.mark.parametrize("name", ["centaur", "winged_humanoid"])
def test_rendered_seam_has_no_outline(ctx, name):
    """Issue 14 on the image: the junction's pixels along its border have the colour of the
    preserved pixels just across it, within 0.1 per channel, from two sides; the same check
    sees a white outline painted on the seam vertices. A quarter of the ring may lie on a
    silhouette over a farther surface: the median and the 75th percentile are the seam's own."""
    import copy
    from conftest import mixed_sample
    from seams import seam_colours
    model = mixed_sample(name).model
    for yaw in (35.0, 215.0):
        d = _seam_ring(ctx, model, yaw)
        assert len(d) > 20 and np.median(d) < 0.1 and np.percentile(d, 75) < 0.1, (yaw, np.percentile(d, [50, 75]))
    white = copy.deepcopy(model)
    seam, _ = seam_colours(white)
    white.mesh.colors[0][seam, :3] = 1.0
    assert np.percentile(_seam_ring(ctx, white, 35.0), 75) >= 0.1
