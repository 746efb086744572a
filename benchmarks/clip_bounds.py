"""How many completed clips meet the per-clip bounds of issues 15 and 16 (not a test).

Every recipe of examples/ (the real and the Quaternius assets) and sample_assets/ is mixed
with all its clips, and each clip's report figures are checked against the must-show bounds:

- issue 15: ``local_jitter_ratio`` and ``angular_jitter_ratio`` <= 2; ``frozen_fraction`` <=
  ``source_frozen_fraction`` + 0.1; ``activity_ratio`` >= 0.3 where ``driver_activity`` > 1;
  ``mesh_stretch`` <= max(1.1, ``source_mesh_stretch`` + 0.05); far field <= 1e-5;
- issue 16: ``|foot_slide|`` <= max(0.1, 20 % of ``driver_foot_speed``), ``foot_below_ground``
  <= 0.5 %, ``self_intersection`` <= 1 %.

    python benchmarks/clip_bounds.py [--options JSON] [--json OUT] [--jobs 2] [--list]

``--options`` merges recipe option objects into every recipe (e.g.
``'{"completion": {"burial": 0}}'``) to compare a setting; ``--list`` names the failing
clips. Needs ../shared/assets (or $SKINMIXER_ASSETS).
"""

import argparse
import json
import logging
import os
import sys
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
os.environ.setdefault("SKINMIXER_ASSETS", str(ROOT.parent / "shared" / "assets"))

KEYS = ("local_jitter_ratio", "angular_jitter_ratio", "frozen_fraction", "source_frozen_fraction", "activity_ratio",
        "driver_activity", "mesh_stretch", "source_mesh_stretch", "far_field_error", "foot_slide",
        "foot_below_ground", "self_intersection", "driver_foot_speed")
BOUNDS = {
    "15: local jitter <= 2": lambda a: a["local_jitter_ratio"] <= 2,
    "15: angular jitter <= 2": lambda a: a["angular_jitter_ratio"] <= 2,
    "15: frozen <= source + 0.1": lambda a: a["frozen_fraction"] <= a["source_frozen_fraction"] + 0.1,
    "15: activity >= 0.3 (active driver)": lambda a: a["driver_activity"] <= 1 or a["activity_ratio"] >= 0.3,
    "15: mesh stretch": lambda a: a["mesh_stretch"] <= max(1.1, a["source_mesh_stretch"] + 0.05),
    "15: far field <= 1e-5": lambda a: a["far_field_error"] <= 1e-5,
    "16: foot slide": lambda a: abs(a["foot_slide"]) <= max(0.1, 0.2 * (a["driver_foot_speed"] or 0.0)),
    "16: foot below ground <= 0.5 %": lambda a: a["foot_below_ground"] <= 0.005,
    "16: self-intersection <= 1 %": lambda a: a["self_intersection"] <= 0.01,
}


def recipes() -> list[Path]:
    return sorted((ROOT / "examples").glob("*.mix.json")) + sorted((ROOT / "sample_assets").glob("*.mix.json"))


def clips_of(job) -> list[dict]:
    """The per-clip figures of one recipe, with ``options`` merged in."""
    path, options = job
    logging.disable(logging.CRITICAL)
    from skinmixer.pipeline import mix
    raw = json.loads(path.read_text())
    for key, value in options.items():
        raw[key] = {**raw.get(key, {}), **value}
    for spec in raw["models"].values():
        p = Path(os.path.expandvars(spec["path"]))
        spec["path"] = str(p if p.is_absolute() else (path.parent / p).resolve())
    raw["animations"] = "all"
    mixed = f"{path.parent.name}/{path.name.split('.')[0]}"
    return [{"mix": mixed, "clip": a["name"], **{k: a[k] for k in KEYS}} for a in mix(raw).report["animations"]]


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--options", default="{}", help="recipe option objects merged into every recipe (JSON)")
    ap.add_argument("--json", help="write every clip's figures here")
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--list", action="store_true", help="name the failing clips")
    args = ap.parse_args()
    options = json.loads(args.options)
    paths = recipes()
    rows = []
    with ProcessPoolExecutor(args.jobs) as pool:
        for got in pool.map(clips_of, [(p, options) for p in paths]):
            rows += got
    if args.json:
        Path(args.json).write_text(json.dumps(rows, indent=0))
    print(f"{len(rows)} clips of {len(paths)} recipes, options {json.dumps(options)}\n")
    print("| bound | clips within | failing |")
    print("|---|---|---|")
    for name, ok in BOUNDS.items():
        bad = [r for r in rows if not ok(r)]
        print(f"| {name} | {len(rows) - len(bad)} / {len(rows)} | {len(bad)} |")
    both = sum(BOUNDS["15: local jitter <= 2"](r) and BOUNDS["15: angular jitter <= 2"](r) for r in rows)
    every = sum(all(ok(r) for ok in BOUNDS.values()) for r in rows)
    print(f"\nboth jitter bounds: {both} / {len(rows)}; every bound at once: {every} / {len(rows)}")
    if args.list:
        for name, ok in BOUNDS.items():
            bad = [f"{r['mix']}:{r['clip']}" for r in rows if not ok(r)]
            if bad:
                print(f"\n{name}: " + ", ".join(bad))


if __name__ == "__main__":
    main()
