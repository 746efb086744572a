"""How the centaur mix scales with mesh density (issue 17; not a test): fox + mannequiny
subdivided 0-3 times (1x, 4x, 16x, 64x the triangles, benchmarks/densify.py), each mix in a
fresh process with every clip completed; per-stage seconds, the surface stage's steps, peak
RSS, and what must not change with density (open seam edges, fan caps, far field, the
junction's area).

    python benchmarks/bench_scale.py [--levels 0 1 2 3] [--work DIR] [--markdown] [--root CHECKOUT]

``--root`` measures another checkout of skinmixer (e.g. a ``git worktree`` of an older
commit) on the same inputs, for before / after ratios on one machine.

Needs ../shared/assets (or $SKINMIXER_ASSETS).
"""

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
ASSETS = Path(os.environ.get("SKINMIXER_ASSETS", ROOT.parent / "shared" / "assets"))
sys.path.insert(0, str(Path(__file__).parent))
from bench_mix import run as run_mix  # noqa: E402

def densified(work: Path, name: str, level: int) -> Path:
    out = work / f"{name}_{4 ** level}x.glb"
    if not out.exists():
        subprocess.run([sys.executable, str(ROOT / "benchmarks" / "densify.py"), str(ASSETS / f"{name}.glb"), str(out),
                        "--levels", str(level)], check=True, capture_output=True)
    return out


def run(level: int, work: Path, root: Path = ROOT) -> dict:
    recipe = {"name": "centaur", "animations": "all",
              "models": {"fox": {"path": str(densified(work, "fox", level)), "scale": 0.01},
                         "human": {"path": str(densified(work, "mannequiny", level))}},
              "actions": [{"op": "replace", "target": "fox:b_Neck_04", "source": "human:spine_01"}]}
    r = run_mix(recipe, root)
    from_file = densified(work, "mannequiny", level)
    t = time.perf_counter()
    subprocess.run([sys.executable, "-m", "skinmixer", "info", str(from_file)], capture_output=True, check=True,
                   cwd=str(root))
    r["info_s"] = time.perf_counter() - t
    return r


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--levels", type=int, nargs="*", default=[0, 1, 2, 3])
    ap.add_argument("--work", type=Path, help="keep the densified inputs here (default: a temporary folder)")
    ap.add_argument("--markdown", action="store_true", help="print the table as markdown")
    ap.add_argument("--root", type=Path, default=ROOT, help="the skinmixer checkout to measure (default: this one)")
    a = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        work = a.work or Path(tmp)
        work.mkdir(parents=True, exist_ok=True)
        rows = []
        for level in a.levels:
            r = run(level, work, a.root.resolve())
            r["density"] = f"{4 ** level}x"
            rows.append(r)
            print(json.dumps(r), flush=True)
    if a.markdown:
        base = rows[0]["junction_area"] or 1.0
        print("| density | surface s | weights s | animations s | report s | total s | peak RSS MB | info s | "
              "open seam edges | fan caps | far field | junction area vs first | voxel / nominal |")
        print("|---|---|---|---|---|---|---|---|---|---|---|---|---|")
        for r in rows:
            t = r["timings_s"]
            print(f"| {r['density']} | {t.get('surface', 0):.2f} | {t.get('weights', 0):.2f} | "
                  f"{t.get('animations', 0):.2f} | {t.get('report', 0):.2f} | {r['wall_s']:.2f} | "
                  f"{r['peak_rss_mb']:.0f} | {r['info_s']:.2f} | {r['open_seam_edges']} | {r['fallback_caps']} | "
                  f"{r['far_field']:.1e} | {r['junction_area'] / base:.3f} | {r['voxel'] / r['voxel_nominal']:.2f} |")


if __name__ == "__main__":
    main()
