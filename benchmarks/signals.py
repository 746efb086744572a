"""Signals at seeded random points of many mixes and builds (issue 19), not a test: each run
is checked by tests/hostile/test_signals.check_left (no temporary, no glb without its report,
every output readable, the conventional exit code).

    python benchmarks/signals.py [--runs 50]
"""

import argparse
import collections
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path[:0] = [str(ROOT), str(ROOT / "tests"), str(ROOT / "tests" / "hostile")]

from test_signals import check_left, signalled_run  # noqa: E402


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=50)
    a = ap.parse_args()
    counts, failures = collections.Counter(), []
    for seed in range(a.runs):
        kind = ("mix", "build")[seed % 2]
        with tempfile.TemporaryDirectory() as tmp:
            r = signalled_run(Path(tmp), kind, 1000 + seed)
            left = sorted(f.name for f in r["out"].iterdir() if f.suffix == ".glb")
            try:
                check_left(r)
                ok = "ok"
            except AssertionError as e:
                ok = "FAIL"
                failures.append((kind, seed, str(e)[:300]))
        counts[(kind, r["rc"], ok)] += 1
        print(f"{kind:5} seed {seed:3} {r['signal'].name} at {r['delay']:.2f} s: exit {r['rc']}, "
              f"{len(left)} complete outputs, {ok}", flush=True)
    print(dict(counts))
    for f in failures:
        print("FAIL", *f)
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
