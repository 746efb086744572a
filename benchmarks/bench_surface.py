"""Per-stage timings and peak memory of the skeleton and surface stages on real mixes (not a test).

Peak memory is the process's maximum resident set so far (it only grows across mixes).

    python benchmarks/bench_surface.py [--repeat N] [--out timings.json]

Needs ../shared/assets (or $SKINMIXER_ASSETS). Prints one JSON object per mix.
"""

import argparse
import json
import logging
import os
import resource
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "tests"))

from skinmixer.pipeline import plan_recipe  # noqa: E402
from skinmixer.recipe import parse_recipe  # noqa: E402
from skinmixer.fusion import fuse  # noqa: E402
from real_mixes import REAL_MIXES  # noqa: E402

ASSETS = Path(os.environ.get("SKINMIXER_ASSETS", ROOT.parent / "shared" / "assets"))
MIXES = REAL_MIXES


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--out")
    args = ap.parse_args()
    logging.disable(logging.WARNING)
    results = {}
    for name, (models, actions) in MIXES.items():
        best = None
        for _ in range(args.repeat):
            t = time.perf_counter()
            plan = plan_recipe(parse_recipe({"models": models, "actions": actions}, ASSETS, name))
            t_plan = time.perf_counter() - t
            surf = fuse(plan)
            total = time.perf_counter() - t
            row = {"plan_s": round(t_plan, 3), **{f"{k}_s": v for k, v in surf.facts["timings_s"].items()},
                   "wall_s": round(total, 3), "junction_faces": int(surf.junction_faces.sum()),
                   "grid": surf.facts["grid"],
                   "peak_rss_mb": round(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024, 1)}
            if best is None or row["wall_s"] < best["wall_s"]:
                best = row
        results[name] = best
        print(json.dumps({"mix": name, **best}), flush=True)
    if args.out:
        Path(args.out).write_text(json.dumps(results, indent=2))


if __name__ == "__main__":
    main()
