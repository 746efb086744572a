"""The long hostile-input campaign (issue 19), not a test: seeded mutations of every glb in
sample_assets/ and $SKINMIXER_ASSETS (default ../shared/assets) through ``info``, and of two
tail grafts (the sample humanoid and quadruped; Quaternius' platformer character and
velociraptor) through ``mix``, the receiver or the donor mutated.

    python benchmarks/fuzz.py [--info 5000] [--mix 500] [--jobs 2] [--keep DIR] [--json OUT]

Each worker process runs its cases in-process (tests/hostile/test_fuzz.run_case: a case over
its time limit raises) and reports each case's start and end on a pipe; a worker that dies
(a signal, an exit) or goes silent is recorded against its case and restarted on the next.
A case fails on exit 1 (internal error), a signal, a hang, over 10 s, or the worker's peak
memory passing 1 GB. Prints the exit-code counts per command and every failure (the mutated
files of failures are kept in --keep).
"""

import argparse
import json
import os
import resource
import select
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
ASSETS = Path(os.environ.get("SKINMIXER_ASSETS", ROOT.parent / "shared" / "assets"))
SECONDS, MEGABYTES = 10.0, 1024.0
SAMPLES = ROOT / "sample_assets"


# Mixes fuzzed: (receiver, donor, attach, extra options); each case mutates one of the two.
PAIRS = [(SAMPLES / "humanoid.glb", SAMPLES / "quadruped.glb", "humanoid:pelvis=quadruped:tail_01", []),
         (ASSETS / "quaternius" / "platformer_Character.glb", ASSETS / "quaternius" / "Velociraptor.glb",
          "platformer_Character:Hips=Velociraptor:Tail1", ["--scale", "Velociraptor=auto"])]


def cases(n_info: int, n_mix: int) -> list[dict]:
    inputs = sorted(SAMPLES.glob("*.glb")) + sorted(ASSETS.rglob("*.glb") if ASSETS.is_dir() else [])
    out = [{"cmd": "info", "input": str(inputs[i % len(inputs)]), "seed": i} for i in range(n_info)]
    pairs = [k for k, p in enumerate(PAIRS) if p[0].exists() and p[1].exists()]
    for i in range(n_mix):          # a tail graft, with the receiver or the donor mutated
        pair = pairs[(i // 2) % len(pairs)]
        out.append({"cmd": "mix", "pair": pair, "input": str(PAIRS[pair][i % 2]), "seed": 1_000_000 + i})
    return out


def _argv(case: dict, path: Path, out: Path) -> list[str]:
    """``path`` is the mutated file, named as the file it came from, beside its partner."""
    if case["cmd"] == "info":
        return ["--quiet", "info", str(path)]
    receiver, donor, attach, extra = PAIRS[case["pair"]]
    return ["--quiet", "mix", str(path.parent / receiver.name), str(path.parent / donor.name), "--attach", attach,
            "-o", str(out)] + extra


def worker(todo: list[dict], tmp: Path):
    """Run ``todo`` in this process, one START / END line per case on stdout."""
    import contextlib
    import io
    sys.path[:0] = [str(ROOT / "tests" / "hostile"), str(ROOT / "tests")]
    from mutate import mutate
    from test_fuzz import run_case
    for case in todo:
        print("START", case["seed"], flush=True)
        path = tmp / (Path(case["input"]).name if case["cmd"] == "mix" else "m.glb")
        if case["cmd"] == "mix":                    # the unmutated pair in place first
            for f in PAIRS[case["pair"]][:2]:
                (tmp / f.name).write_bytes(f.read_bytes())
        path.write_bytes(mutate(Path(case["input"]).read_bytes(), case["seed"]))
        t = time.perf_counter()
        try:
            with contextlib.redirect_stdout(io.StringIO()):
                rc, err = run_case(_argv(case, path, tmp / "o.glb"), seconds=int(SECONDS * 3))
        except Exception as e:          # run_case's hang, or anything main() let through
            rc, err = -1, f"{e.__class__.__name__}: {e}"
        rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
        print("END", json.dumps({"seed": case["seed"], "rc": rc, "seconds": time.perf_counter() - t,
                                 "rss_mb": rss, "err": err.strip()[-300:]}), flush=True)


def _spawn(todo: list[dict], tmp: Path):
    tmp.mkdir(parents=True, exist_ok=True)
    f = tmp / "todo.json"
    f.write_text(json.dumps(todo))
    return subprocess.Popen([sys.executable, __file__, "--worker", str(f)], stdout=subprocess.PIPE, text=True,
                            cwd=str(tmp))


def campaign(all_cases: list[dict], jobs: int, tmp: Path) -> list[dict]:
    """Results of every case, in case order."""
    by_seed = {c["seed"]: c for c in all_cases}
    queues = [all_cases[k::jobs] for k in range(jobs)]
    results: dict[int, dict] = {}
    procs = {k: _spawn(q, tmp / f"w{k}") for k, q in enumerate(queues) if q}
    current: dict[int, tuple[int, float]] = {}
    while procs:
        ready, _, _ = select.select([p.stdout for p in procs.values()], [], [], 5.0)
        now = time.perf_counter()
        for k, p in list(procs.items()):
            if p.stdout in ready:
                line = p.stdout.readline()
                if line.startswith("START"):
                    current[k] = (int(line.split()[1]), now)
                    continue
                if line.startswith("END"):
                    r = json.loads(line[4:])
                    results[r["seed"]] = r
                    current.pop(k, None)
                    continue
                if line:
                    continue
            # Dead (EOF) or silent for too long: record the case it was on, restart after it.
            silent = k in current and now - current[k][1] > SECONDS * 6
            if (p.stdout in ready and not line) or silent:
                if silent:
                    p.kill()
                rc = p.wait()
                if k in current:
                    seed, started = current.pop(k)
                    results[seed] = {"seed": seed, "rc": "hang" if silent else f"died {rc}", "seconds": now - started,
                                     "rss_mb": None, "err": ""}
                left = [c for c in queues[k] if c["seed"] not in results]
                del procs[k]
                if left:
                    queues[k] = left
                    procs[k] = _spawn(left, tmp / f"w{k}")
    return [dict(results[c["seed"]], cmd=c["cmd"], input=c["input"]) for c in all_cases if c["seed"] in results] \
        + [{"seed": s, "rc": "lost", "cmd": by_seed[s]["cmd"], "input": by_seed[s]["input"]}
           for s in by_seed if s not in results]


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--info", type=int, default=5000)
    ap.add_argument("--mix", type=int, default=500)
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--keep", type=Path, help="folder for the mutated files of failures")
    ap.add_argument("--json", type=Path, help="write every result here")
    ap.add_argument("--worker", type=Path, help=argparse.SUPPRESS)
    a = ap.parse_args()
    if a.worker:
        return worker(json.loads(a.worker.read_text()), a.worker.parent)
    import tempfile
    t0 = time.perf_counter()
    with tempfile.TemporaryDirectory() as tmp:
        res = campaign(cases(a.info, a.mix), a.jobs, Path(tmp))
    counts: dict[str, dict] = {}
    fails = []
    for r in res:
        counts.setdefault(r["cmd"], {}).setdefault(str(r["rc"]), 0)
        counts[r["cmd"]][str(r["rc"])] += 1
        bad = r["rc"] not in (0, 2) or (r.get("seconds") or 0) > SECONDS or (r.get("rss_mb") or 0) > MEGABYTES
        if bad:
            fails.append(r)
    slowest = max((r for r in res if isinstance(r.get("seconds"), float)), key=lambda r: r["seconds"], default=None)
    peak = max((r.get("rss_mb") or 0 for r in res), default=0)
    print(json.dumps({"cases": len(res), "exit_codes": counts, "failures": len(fails),
                      "slowest_s": slowest and round(slowest["seconds"], 2), "slowest": slowest and
                      f"{slowest['cmd']} {Path(slowest['input']).name} seed {slowest['seed']}",
                      "peak_worker_rss_mb": round(peak), "wall_s": round(time.perf_counter() - t0)}, indent=1))
    for r in fails:
        print("FAIL", r["cmd"], Path(r["input"]).name, "seed", r["seed"], "rc", r["rc"],
              f"{r.get('seconds') or 0:.1f} s", r.get("err", ""))
        if a.keep:
            sys.path.insert(0, str(ROOT / "tests" / "hostile"))
            from mutate import mutate
            a.keep.mkdir(parents=True, exist_ok=True)
            (a.keep / f"{r['cmd']}_{Path(r['input']).stem}_{r['seed']}.glb").write_bytes(
                mutate(Path(r["input"]).read_bytes(), r["seed"]))
    if a.json:
        a.json.write_text(json.dumps(res, indent=0))
    return 1 if fails else 0


if __name__ == "__main__":
    sys.exit(main())
