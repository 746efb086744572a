"""Hostile input (issue 19): SIGINT or SIGTERM at a random point of a mix or a build leaves
only complete outputs: no temporary, no glb without its report, nothing unreadable; the exit
code is the conventional one (130, 143, or death by the signal as the interpreter shuts down)
or 0 where the run had finished. Four seeded points
here; benchmarks/signals.py runs fifty."""

import json
import random
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from conftest import ROOT

SAMPLES = ROOT / "sample_assets"


def _recipe(folder: Path, name: str) -> Path:
    rec = json.loads((SAMPLES / "centaur.mix.json").read_text())
    for spec in rec["models"].values():
        spec["path"] = str(SAMPLES / spec["path"])
    rec["name"] = name
    p = folder / f"{name}.mix.json"
    p.write_text(json.dumps(rec))
    return p


def signalled_run(tmp: Path, kind: str, seed: int) -> dict:
    """Run a mix (``kind`` "mix") or a 3-recipe ``build --jobs 2``, send it SIGINT or SIGTERM
    at a seeded time in [0.1, 4] s, and return what it left: {"rc", "stderr", "out", "delay",
    "signal"}."""
    rng = random.Random(seed)
    delay, sig = rng.uniform(0.1, 4.0), rng.choice([signal.SIGINT, signal.SIGTERM])
    src, out = tmp / "recipes", tmp / "out"
    src.mkdir()
    out.mkdir()
    if kind == "mix":
        argv = ["mix", str(_recipe(src, "c")), "-o", str(out / "c.glb"), "--report", str(out / "c.report.json")]
    else:
        for k in range(3):
            _recipe(src, f"c{k}")
        argv = ["build", str(src), "--out-dir", str(out), "--jobs", "2"]
    p = subprocess.Popen([sys.executable, "-m", "skinmixer", "--quiet"] + argv, stdout=subprocess.DEVNULL,
                         stderr=subprocess.PIPE, text=True)
    time.sleep(delay)
    p.send_signal(sig)
    _, err = p.communicate(timeout=300)
    return {"rc": p.returncode, "stderr": err, "out": out, "delay": delay, "signal": sig}


def check_left(r: dict) -> None:
    """What a signalled run may leave: complete glbs, each with its report."""
    from skinmixer.gltf import read
    # 130 / 143 from the tool; -N where the signal came as the interpreter shut down after a
    # finished run (Python restores the default action then: killed by the signal, as a
    # shell's Ctrl-C expects).
    expected = {signal.SIGINT: 130, signal.SIGTERM: 143}[r["signal"]]
    assert r["rc"] in (0, expected, -int(r["signal"])), r
    assert "Traceback" not in r["stderr"] and "internal error" not in r["stderr"], r["stderr"]
    files = sorted(f.name for f in r["out"].iterdir())
    assert not [f for f in files if f.endswith(".tmp")], files
    for f in files:
        if f.endswith(".glb"):
            assert f"{f[:-4]}.report.json" in files, files
            assert read(r["out"] / f).skeleton.n_joints > 0
            json.loads((r["out"] / f"{f[:-4]}.report.json").read_text())
    if ".skinmixer-build.json" in files:
        for entry in json.loads((r["out"] / ".skinmixer-build.json").read_text()).values():
            assert (r["out"] / entry["output"]).exists()


@pytest.mark.slow
@pytest.mark.parametrize("kind, seed", [("mix", 1), ("mix", 2), ("build", 3), ("build", 4)])
def test_a_signal_at_a_random_point_leaves_only_complete_outputs(tmp_path, kind, seed):
    check_left(signalled_run(tmp_path, kind, seed))


@pytest.mark.parametrize("sig, rc", [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_a_signal_rewrapped_by_a_library_is_still_the_signal(monkeypatch, capsys, sig, rc):
    """numpy turns an exception raised inside its structured-array comparison (where a
    signal's KeyboardInterrupt can land) into a TypeError; the run still ends as signalled,
    not as an internal error (found by benchmarks/signals.py: exit 1 on a SIGINT)."""
    import os
    import skinmixer.cli as cli

    def swallowed(args):
        try:
            os.kill(os.getpid(), sig)
            time.sleep(1)
        except BaseException as e:
            raise TypeError("Cannot compare structured arrays") from e
    monkeypatch.setattr(cli, "_cmd_info", swallowed)
    assert cli.main(["info", str(SAMPLES / "humanoid.glb")]) == rc
    err = capsys.readouterr().err
    assert ("terminated" if sig == signal.SIGTERM else "interrupted") in err and "internal error" not in err
