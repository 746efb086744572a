"""Record the docs' screen capture of `skinmixer view` on a recipe (not a test): joints picked
on the inputs side by side, then the donor scaled from the keyboard and the result re-mixed.

    python benchmarks/record_view.py [--out docs/view_authoring.gif]

Runs the real window under Xvfb with a scripted cursor and keys (skinmixer_viewer.script),
saves every frame, and writes every 3rd as a GIF at half size.
"""

import argparse
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
SIZE = (1024, 768)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--out", default=str(ROOT / "docs" / "view_authoring.gif"))
    args = ap.parse_args()
    sys.path.insert(0, str(ROOT))
    from PIL import Image

    from skinmixer.gltf import read
    from skinmixer.skinning import global_transforms, lbs, local_poses, skinning_matrices
    from skinmixer_viewer.renderer import project

    tmp = Path(tempfile.mkdtemp(prefix="record-view-"))
    d = json.loads((ROOT / "sample_assets" / "centaur.mix.json").read_text())
    for m in d["models"].values():
        m["path"] = str(ROOT / "sample_assets" / m["path"])
    recipe = tmp / "centaur.mix.json"
    recipe.write_text(json.dumps(d, indent=2))

    def joint_px(glb, joint, half):
        m = read(glb)
        sk = m.skeleton
        G = global_transforms(sk, *local_poses(sk, None, [0.0]))[0]
        rest = lbs(m.mesh.positions, m.skin, skinning_matrices(sk, G))
        x, y = project((SIZE[0] // 2, SIZE[1]), G[[sk.index(joint)], :3, 3], (rest.min(0), rest.max(0)))[0]
        return [float(x + half * SIZE[0] // 2), float(y)]

    horse = ROOT / "sample_assets" / "quadruped.glb"
    human = ROOT / "sample_assets" / "humanoid.glb"
    steps = [{"wait": "full"}, {"frames": 20}, {"rest": True}, {"key": "k"}, {"inputs": True}, {"cursor": [300, 650]},
             {"glide": joint_px(horse, "spine_02", 0), "frames": 15}, {"glide": joint_px(horse, "neck_01", 0), "frames": 15},
             {"frames": 8}, {"click": True}, {"frames": 12},
             {"glide": joint_px(human, "spine_02", 1), "frames": 18}, {"glide": joint_px(human, "spine_01", 1), "frames": 10},
             {"frames": 8}, {"click": True}, {"frames": 15}, {"key": "tab"}, {"key": "k"}, {"key": "space"},
             {"cursor": [40, 740]}, {"frames": 20},
             {"key": "comma"}, {"key": "comma"}, {"key": "comma"}, {"wait": "full", "count": 2}, {"frames": 30},
             {"exit": True}]
    (tmp / "script.json").write_text(json.dumps(steps))
    ready, w = os.pipe()
    xvfb = subprocess.Popen(["Xvfb", "-displayfd", str(w), "-screen", "0", "1280x900x24", "-nolisten", "tcp"],
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, pass_fds=(w,))
    os.close(w)
    try:
        with os.fdopen(ready) as f:
            display = ":" + f.readline().strip()
        frames = tmp / "frames"
        frames.mkdir()
        r = subprocess.run([sys.executable, "-m", "skinmixer", "view", str(recipe), "--watch", "--script",
                            str(tmp / "script.json"), "--record", str(frames)],
                           env=dict(os.environ, DISPLAY=display), capture_output=True, text=True, timeout=600)
        if r.returncode:
            raise SystemExit(r.stderr[-2000:])
        print(r.stdout, end="")
    finally:
        xvfb.terminate()
        xvfb.wait()
    pngs = sorted(frames.glob("frame-*.png"))[::3]
    imgs = [Image.open(p).convert("RGB").resize((SIZE[0] // 2, SIZE[1] // 2), Image.LANCZOS) for p in pngs]
    # One shared palette keeps the file small and the colours steady.
    palette = imgs[len(imgs) // 2].quantize(colors=128, method=Image.Quantize.MEDIANCUT)
    gif = [im.quantize(palette=palette, dither=Image.Dither.NONE) for im in imgs]
    gif[0].save(args.out, save_all=True, append_images=gif[1:], duration=100, loop=0, optimize=True)
    print(f"wrote {args.out}: {len(gif)} frames, {Path(args.out).stat().st_size // 1024} KB "
          f"(of {len(list(frames.glob('*.png')))} recorded, mean {np.mean([p.stat().st_size for p in pngs]) / 1024:.0f} KB)")


if __name__ == "__main__":
    main()
