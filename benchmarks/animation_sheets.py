"""Contact sheets of completed clips before and after the activity term (issue 15; not a
test): each mix mixed with ``completion.activity`` 0 (the paper's score) and with the
default, then 8 frames of one clip of each rendered side by side, with the clip's figures.

    python benchmarks/animation_sheets.py [--out docs]

Writes OUT/anim_<mix>_<before|after>.png and prints a Markdown table for docs/animation.md.
Needs ../shared/assets (or $SKINMIXER_ASSETS).
"""

import argparse
import json
import logging
import os
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
ASSETS = Path(os.environ.get("SKINMIXER_ASSETS", ROOT.parent / "shared" / "assets"))
# (example recipe, clip, camera yaw): a completed part under a moving driver.
SHEETS = [("centaur", "fox.Walk", 60.0), ("trex_head", "hum.CharacterArmature|Walk", 35.0),
          ("game_arm_swap", "plat.CharacterArmature|Run", 35.0), ("deer_taur", "deer.Walk", 60.0)]
FIGURES = ("activity_ratio", "driver_activity", "frozen_fraction", "source_frozen_fraction", "local_jitter_ratio",
           "angular_jitter_ratio")


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--out", default=str(ROOT / "docs"))
    args = ap.parse_args()
    sys.path.insert(0, str(ROOT))
    logging.disable(logging.WARNING)
    from skinmixer import mix, save
    from skinmixer.cli import main as cli
    os.environ.setdefault("SKINMIXER_ASSETS", str(ASSETS))
    tmp = Path(tempfile.mkdtemp(prefix="anim-sheets-"))
    rows = ["| mix, clip | | " + " | ".join(FIGURES) + " |", "|---|---|" + "---|" * len(FIGURES)]
    for name, clip, yaw in SHEETS:
        rec = json.loads((ROOT / "examples" / f"{name}.mix.json").read_text())
        for m in rec["models"].values():
            m["path"] = os.path.expandvars(m["path"])
        for label, activity in (("before", 0.0), ("after", None)):
            r = dict(rec, animations="all")
            if activity is not None:
                r["completion"] = dict(rec.get("completion", {}), activity=activity)
            res = mix(r)
            names = [c.name for c in res.model.clips]
            c = clip if clip in names else next(n for n in names if n.endswith(clip.split(".", 1)[1].split("|")[-1]))
            glb = tmp / f"{name}_{label}.glb"
            save(res.model, glb)
            png = Path(args.out) / f"anim_{name}_{label}.png"
            assert cli(["--quiet", "render", str(glb), "--clip", c, "--frames", "8", "--size", "160x200",
                        "--yaw", str(yaw), "-o", str(png)]) == 0
            a = next(x for x in res.report["animations"] if x["name"] == c)
            rows.append(f"| {name} `{c}` | {label} | " + " | ".join(f"{a[k]:.2f}" for k in FIGURES) + " |")
            print(f"wrote {png}", file=sys.stderr)
    print("\n".join(rows))


if __name__ == "__main__":
    main()
