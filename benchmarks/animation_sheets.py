"""Contact sheets of completed clips before and after a completion term (not a test): each
mix mixed with the term off and with the defaults, then 8 frames of one clip of each
rendered side by side, with the clip's figures.

    python benchmarks/animation_sheets.py [--issue 15|16|lift|limbs|burial] [--out docs] [--gif]

``--issue 15``: the activity term (``completion.activity`` 0 before), OUT/anim_<mix>_*.png;
``--issue 16``: the gait and the planted feet (``completion.gait`` and ``plant`` 0 before),
OUT/anim16_<mix>_*.png, and with ``--gif`` an animated GIF of each clip too; ``--issue lift``:
the lift over the floor (``completion.lift`` 0 before), OUT/lift_<mix>_*.png; ``--issue limbs``:
the limb clearance (``completion.limb_clearance`` 0 before), OUT/limbs_<mix>_*.png; ``--issue
burial``: the burial cost (``completion.burial`` 0 before), OUT/burial_<mix>_*.png. Prints a
Markdown table for docs/animation.md. Needs ../shared/assets (or $SKINMIXER_ASSETS).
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
# Per issue: (example recipe, clip, camera yaw) of a completed part under a moving driver,
# the completion options of "before", the figures shown and the file prefix.
ISSUES = {
    "15": ([("centaur", "fox.Walk", 60.0), ("trex_head", "hum.CharacterArmature|Walk", 35.0),
            ("game_arm_swap", "plat.CharacterArmature|Run", 35.0), ("deer_taur", "deer.Walk", 60.0)],
           {"activity": 0.0},
           ("activity_ratio", "driver_activity", "frozen_fraction", "source_frozen_fraction", "local_jitter_ratio",
            "angular_jitter_ratio"), "anim"),
    "16": ([("centaur", "human.fight_idle_root.001", 80.0), ("centaur", "human.run_root.001", 80.0),
            ("deer_taur", "hum.CharacterArmature|Run", 80.0), ("wolf_taur", "mech.Walk", 80.0)],
           {"gait": 0.0, "plant": 0.0},
           ("foot_slide", "foot_below_ground", "local_jitter_ratio", "angular_jitter_ratio", "mesh_stretch"), "anim16"),
    "lift": ([("deer_taur", "hum.CharacterArmature|Run_Back", 80.0), ("wolf_taur", "mech.Death", 80.0)],
             {"lift": 0.0},
             ("foot_below_ground", "foot_slide", "local_jitter_ratio", "angular_jitter_ratio", "mesh_stretch"), "lift"),
    "limbs": ([("wolf_taur", "wolf.AnimalArmature|Gallop", 80.0), ("arm_swap", "human.air_land_root.001", 30.0)],
              {"limb_clearance": 0.0},
              ("self_intersection", "limb_clearance_deg", "angular_jitter_ratio", "far_field_error"), "limbs"),
    "burial": ([("tail", "fox.Survey", 60.0)], {"burial": 0.0},
               ("self_intersection", "local_jitter_ratio", "angular_jitter_ratio", "activity_ratio"), "burial"),
}


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--out", default=str(ROOT / "docs"))
    ap.add_argument("--issue", choices=sorted(ISSUES), default="15")
    ap.add_argument("--gif", action="store_true", help="an animated GIF of each clip too")
    args = ap.parse_args()
    sheets, off, figures, prefix = ISSUES[args.issue]
    sys.path.insert(0, str(ROOT))
    logging.disable(logging.WARNING)
    from skinmixer import mix, save
    from skinmixer.cli import main as cli
    os.environ.setdefault("SKINMIXER_ASSETS", str(ASSETS))
    tmp = Path(tempfile.mkdtemp(prefix="anim-sheets-"))
    rows = ["| mix, clip | | " + " | ".join(figures) + " |", "|---|---|" + "---|" * len(figures)]
    for name, clip, yaw in sheets:
        rec = json.loads((ROOT / "examples" / f"{name}.mix.json").read_text())
        for m in rec["models"].values():
            m["path"] = os.path.expandvars(m["path"])
        for label, options in (("before", off), ("after", None)):
            r = dict(rec, animations="all")
            if options is not None:
                r["completion"] = dict(rec.get("completion", {}), **options)
            res = mix(r)
            names = [c.name for c in res.model.clips]
            c = clip if clip in names else next(n for n in names if n.endswith(clip.split(".", 1)[1].split("|")[-1]))
            glb = tmp / f"{name}_{label}.glb"
            save(res.model, glb)
            stem = f"{prefix}_{name}_{label}" if args.issue == "15" else f"{prefix}_{name}_{c.split('.', 1)[1][:12]}_{label}"
            stem = stem.replace("|", "_")
            png = Path(args.out) / f"{stem}.png"
            assert cli(["--quiet", "render", str(glb), "--clip", c, "--frames", "8", "--size", "160x200",
                        "--yaw", str(yaw), "-o", str(png)]) == 0
            if args.gif:
                assert cli(["--quiet", "render", str(glb), "--clip", c, "--size", "200x200", "--yaw", str(yaw),
                            "--fps", "15", "-o", str(png.with_suffix(".gif"))]) == 0
            a = next(x for x in res.report["animations"] if x["name"] == c)
            rows.append(f"| {name} `{c}` | {label} | " + " | ".join(f"{a[k]:.3f}" for k in figures) + " |")
            print(f"wrote {png}", file=sys.stderr)
    print("\n".join(rows))


if __name__ == "__main__":
    main()
