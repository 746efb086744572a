"""Run the command line in a child process and measure it: exit code, wall and CPU seconds,
peak resident memory (the child's own rusage, read in a wrapper process so that no other
child of the test session counts), stderr. The child's BLAS runs one thread, so that its CPU
time is the work done whatever else the machine is busy with (wall time is not, on a
loaded CI runner)."""

from __future__ import annotations

import json
import os
import subprocess
import sys

_WRAPPER = """
import json, resource, subprocess, sys, time
t = time.perf_counter()
p = subprocess.run([sys.executable, "-m", "skinmixer"] + json.loads(sys.argv[1]), capture_output=True, text=True)
u = resource.getrusage(resource.RUSAGE_CHILDREN)
print(json.dumps({"rc": p.returncode, "seconds": time.perf_counter() - t, "cpu_seconds": u.ru_utime + u.ru_stime,
                  "stderr": p.stderr, "rss_mb": u.ru_maxrss / 1024}))
"""


def run_measured(argv: list[str], timeout: float = 120) -> dict:
    """{"rc", "seconds", "cpu_seconds", "rss_mb", "stderr"} of ``skinmixer ARGV`` run in a
    fresh process."""
    env = dict(os.environ, OPENBLAS_NUM_THREADS="1", OMP_NUM_THREADS="1", MKL_NUM_THREADS="1")
    out = subprocess.run([sys.executable, "-c", _WRAPPER, json.dumps(argv)], capture_output=True, text=True,
                         timeout=timeout, check=True, env=env)
    return json.loads(out.stdout)
