"""Hostile input (issue 19): seeded mutations of real glbs (tests/hostile/mutate.py) through
``info`` and ``mix``. Every case ends in exit 0 or a one-line exit 2, never an internal error
(exit 1), a signal or a hang. A few hundred cases here; benchmarks/fuzz.py runs thousands."""

import contextlib
import io
import signal

import pytest

from conftest import ROOT
from mutate import mutate
from skinmixer.cli import main

SAMPLES = ROOT / "sample_assets"
INPUTS = ["humanoid.glb", "quadruped.glb", "bird.glb", "dolphin.glb"]


class _Hang(Exception):
    pass


def run_case(argv: list[str], seconds: int = 20) -> tuple[int, str]:
    """Exit code and stderr of ``skinmixer ARGV`` in this process, a hang raising _Hang."""
    def alarm(signum, frame):
        raise _Hang(f"over {seconds} s: {argv}")
    previous = signal.signal(signal.SIGALRM, alarm)
    signal.alarm(seconds)
    err = io.StringIO()
    try:
        with contextlib.redirect_stderr(err):
            rc = main(argv)
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, previous)
    return rc, err.getvalue()


def _check(rc: int, err: str, what: str):
    assert rc in (0, 2), f"{what}: exit {rc}: {err}"
    if rc == 2:
        lines = [ln for ln in err.splitlines() if "error" in ln]
        assert len(lines) == 1 and "internal error" not in err and "Traceback" not in err, f"{what}: {err}"


@pytest.mark.slow
@pytest.mark.parametrize("block", range(6))
def test_mutated_glbs_through_info(tmp_path, block):
    """50 seeded mutations per block, over the sample characters."""
    for seed in range(block * 50, block * 50 + 50):
        name = INPUTS[seed % len(INPUTS)]
        p = tmp_path / f"m{seed}.glb"
        p.write_bytes(mutate((SAMPLES / name).read_bytes(), seed))
        rc, err = run_case(["--quiet", "info", str(p)])
        _check(rc, err, f"info {name} seed {seed}")


@pytest.mark.slow
@pytest.mark.parametrize("seed", range(12))
def test_mutated_glbs_through_mix(tmp_path, seed):
    p = tmp_path / "h.glb"
    p.write_bytes(mutate((SAMPLES / "humanoid.glb").read_bytes(), 10_000 + seed))
    rc, err = run_case(["--quiet", "mix", str(p), str(SAMPLES / "quadruped.glb"), "--attach",
                        "h:pelvis=quadruped:tail_01", "-o", str(tmp_path / "o.glb")], seconds=60)
    _check(rc, err, f"mix seed {seed}")
