"""End-to-end timings per stage and peak memory of `skinmixer.mix` on six mixes (not a test).

Each mix runs in a fresh process (so its peak resident memory is its own), every clip
completed, best of ``--repeat`` by total time.

    python benchmarks/bench_mix.py [--repeat N] [--out bench_mix.json]

Needs ../shared/assets (or $SKINMIXER_ASSETS). Prints one JSON object per mix and a summary.
"""

import argparse
import json
import os
import statistics
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
ASSETS = Path(os.environ.get("SKINMIXER_ASSETS", ROOT.parent / "shared" / "assets"))
sys.path.insert(0, str(Path(__file__).parent))
from bench_surface import MIXES  # noqa: E402

RECIPES = {name: {"name": name, "models": {k: dict(v, path=str(ASSETS / v["path"])) for k, v in models.items()},
                  "actions": actions, "animations": "all"} for name, (models, actions) in MIXES.items()}
RECIPES["sample_centaur"] = str(ROOT / "sample_assets" / "centaur.mix.json")

CHILD = """
import json, logging, resource, sys, time
logging.disable(logging.WARNING)
sys.path.insert(0, {root!r})
import numpy as np
from skinmixer import mix
from skinmixer.geometry.normals import face_areas_normals
from skinmixer.metrics.mesh import junction_faces
recipe = json.loads(sys.argv[1])
t = time.perf_counter()
r = mix(recipe)
wall = time.perf_counter() - t
m, rep = r.model, r.report
area = float(0.5 * np.linalg.norm(face_areas_normals(m.mesh.positions, m.mesh.triangles)[junction_faces(m)], axis=1).sum())
print(json.dumps({{"timings_s": rep["timings_s"], "surface_s": rep.get("surface_timings_s", {{}}),
                  "clips": len(m.clips), "wall_s": round(wall, 3),
                  "peak_rss_mb": round(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024, 1),
                  "open_seam_edges": rep["mesh"]["open_seam_edges"], "fallback_caps": rep["mesh"].get("fallback_caps"),
                  "far_field": max((a["far_field_error"] for a in rep["animations"]), default=0.0),
                  "junction_area": area, "voxel": rep["mesh"]["voxel"], "voxel_nominal": rep["mesh"]["voxel_nominal"]}}))
"""


def run(recipe, root: Path = ROOT) -> dict:
    """Timings, peak memory and the density-invariant figures of one mix, in a fresh process
    importing skinmixer from ``root`` (another checkout gives same-machine before / after)."""
    out = subprocess.run([sys.executable, "-c", CHILD.format(root=str(root)), json.dumps(recipe)],
                         capture_output=True, text=True, check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=2)
    ap.add_argument("--out")
    args = ap.parse_args()
    results = {}
    for name, recipe in RECIPES.items():
        best = min((run(recipe) for _ in range(args.repeat)), key=lambda r: r["wall_s"])
        t = best["timings_s"]
        best["mesh_and_weights_s"] = round(t.get("surface", 0) + t.get("weights", 0), 3)
        results[name] = best
        print(json.dumps({"mix": name, **best}), flush=True)
    mw = [r["mesh_and_weights_s"] for r in results.values()]
    summary = {"median_mesh_and_weights_s": round(statistics.median(mw), 3),
               "centaur_animations_s": results["centaur"]["timings_s"].get("animations"),
               "max_peak_rss_mb": max(r["peak_rss_mb"] for r in results.values())}
    print(json.dumps({"summary": summary}))
    if args.out:
        Path(args.out).write_text(json.dumps({"mixes": results, "summary": summary}, indent=2))


if __name__ == "__main__":
    main()
