"""`skinmixer build` of 20 recipes: `--jobs 2` (local processes) against `--executor dask://`
on a LocalCluster of 2 worker processes (1 thread each), on this machine (not a test).

The 20 recipes: the 4 sample recipes, 10 of the tested real-asset examples, and 6 of them
again under other names. Each build is a fresh `skinmixer build --force` process; the Dask
builds run twice (the first one imports skinmixer in the workers, as a cluster's first
build does) and once with `--send-inputs`. Every build's outputs are compared with the
local build's: glb bytes, and reports without their timings.

    python benchmarks/bench_executors.py [--out bench_executors.json]

Needs ../shared/assets (or $SKINMIXER_ASSETS) and dask[distributed].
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
ASSETS = Path(os.environ.get("SKINMIXER_ASSETS", ROOT.parent / "shared" / "assets")).resolve()
EXAMPLES = ["centaur", "tail", "arm_swap", "robot_arm", "leg_swap", "anthro_fox", "remove", "beetle_tail",
            "raptor_tail", "mermaid"]
REPEATS = ["sample:centaur", "sample:winged_humanoid", "example:tail", "example:arm_swap", "example:remove",
           "example:mermaid"]


def _recipes(folder: Path) -> int:
    def put(kind, name, new_name):
        src = (ROOT / "sample_assets" if kind == "sample" else ROOT / "examples") / f"{name}.mix.json"
        d = json.loads(src.read_text())
        for m in d["models"].values():
            p = m["path"].replace("$SKINMIXER_ASSETS", str(ASSETS))
            m["path"] = str((src.parent / p).resolve())
        d["name"] = new_name
        (folder / f"{new_name}.mix.json").write_text(json.dumps(d, indent=2))
    samples = sorted(p.name[:-9] for p in (ROOT / "sample_assets").glob("*.mix.json"))
    for n in samples:
        put("sample", n, f"sample_{n}")
    for n in EXAMPLES:
        put("example", n, n)
    for k, ref in enumerate(REPEATS):
        kind, n = ref.split(":")
        put(kind, n, f"again{k}_{n}")
    return len(list(folder.glob("*.mix.json")))


def _build(recipes: Path, out: Path, *args) -> float:
    t = time.perf_counter()
    r = subprocess.run([sys.executable, "-m", "skinmixer", "--quiet", "build", str(recipes), "--out-dir", str(out),
                        "--force", *args], capture_output=True, text=True)
    wall = time.perf_counter() - t
    summary = json.loads(r.stdout)
    if r.returncode or summary["failed"]:
        raise SystemExit(f"build {' '.join(args)} failed: {summary['failed'] or r.stderr[-2000:]}")
    return wall


def _outputs(folder: Path) -> dict:
    out = {p.name: p.read_bytes() for p in sorted(folder.glob("*.glb"))}
    for p in sorted(folder.glob("*.report.json")):
        rep = json.loads(p.read_text())
        out[p.name] = {k: v for k, v in rep.items() if k not in ("timings_s", "surface_timings_s")}
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--out", help="also write the figures here (JSON)")
    args = ap.parse_args()
    from distributed import LocalCluster
    tmp = Path(tempfile.mkdtemp(prefix="bench-executors-"))
    recipes = tmp / "recipes"
    recipes.mkdir()
    n = _recipes(recipes)
    res = {"recipes": n, "cores": os.cpu_count()}
    res["jobs2_s"] = round(_build(recipes, tmp / "local", "--jobs", "2"), 1)
    res["serial_s"] = round(_build(recipes, tmp / "serial"), 1)
    t = time.perf_counter()
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None,
                      silence_logs=40) as cluster:
        res["cluster_start_s"] = round(time.perf_counter() - t, 1)
        dask = ["--executor", "dask://" + cluster.scheduler_address.removeprefix("tcp://")]
        res["dask_first_s"] = round(_build(recipes, tmp / "dask1", *dask), 1)
        res["dask_warm_s"] = round(_build(recipes, tmp / "dask2", *dask), 1)
        res["dask_send_inputs_s"] = round(_build(recipes, tmp / "dask3", *dask, "--send-inputs"), 1)
    ref = _outputs(tmp / "local")
    res["identical"] = {d: _outputs(tmp / d) == ref for d in ("serial", "dask1", "dask2", "dask3")}
    print(json.dumps(res, indent=1))
    if args.out:
        Path(args.out).write_text(json.dumps(res, indent=1))


if __name__ == "__main__":
    main()
