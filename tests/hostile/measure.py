"""Run the command line in a child process and measure it: exit code, wall seconds, peak
resident memory (the child's own ru_maxrss, read in a wrapper process so that no other
child of the test session counts), stderr."""

from __future__ import annotations

import json
import subprocess
import sys

_WRAPPER = """
import json, resource, subprocess, sys, time
t = time.perf_counter()
p = subprocess.run([sys.executable, "-m", "skinmixer"] + json.loads(sys.argv[1]), capture_output=True, text=True)
print(json.dumps({"rc": p.returncode, "seconds": time.perf_counter() - t, "stderr": p.stderr,
                  "rss_mb": resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024}))
"""


def run_measured(argv: list[str], timeout: float = 120) -> dict:
    """{"rc", "seconds", "rss_mb", "stderr"} of ``skinmixer ARGV`` run in a fresh process."""
    out = subprocess.run([sys.executable, "-c", _WRAPPER, json.dumps(argv)], capture_output=True, text=True,
                         timeout=timeout, check=True)
    return json.loads(out.stdout)
