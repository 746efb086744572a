"""`skinmixer mix` end to end: a valid, deterministic glb and a complete report."""

import json

from conftest import ROOT, assert_valid
from skinmixer.cli import main
from skinmixer.gltf import read

SAMPLES = ROOT / "sample_assets"


def test_mix_sample_centaur(tmp_path, capsys):
    out, rep = tmp_path / "c.glb", tmp_path / "c.json"
    assert main(["mix", str(SAMPLES / "centaur.mix.json"), "-o", str(out), "--report", str(rep)]) == 0
    err = capsys.readouterr().err
    assert "surface" in err and "wrote" in err
    assert_valid(out)
    m = read(out)
    assert m.skeleton.n_joints == 42 and len(m.clips) == 6
    r = json.loads(rep.read_text())
    for key in ("skinmixer_version", "inputs", "timings_s", "skeleton", "mesh", "weights", "animations"):
        assert key in r
    assert r["mesh"]["open_seam_edges"] == 0 and r["skeleton"]["joints"] == 42
    assert set(r["inputs"]) == {"horse", "human"} and len(r["inputs"]["human"]["sha256"]) == 64
    again = tmp_path / "d.glb"
    assert main(["--quiet", "mix", str(SAMPLES / "centaur.mix.json"), "-o", str(again)]) == 0
    assert out.read_bytes() == again.read_bytes()          # deterministic


def test_mix_inline_and_refusals(tmp_path, capsys):
    h, q = str(SAMPLES / "humanoid.glb"), str(SAMPLES / "quadruped.glb")
    out = tmp_path / "t.glb"
    assert main(["--quiet", "mix", h, q, "--attach", "humanoid:pelvis=quadruped:tail_01", "-o", str(out)]) == 0
    assert_valid(out)
    assert main(["mix", h, q, "--attach", "humanoid:pelvis=quadruped:tail_01", "-o", h]) == 2
    assert "refusing to overwrite" in capsys.readouterr().err
    assert main(["mix", h, q, "--attach", "humanoid:pelvsi=quadruped:tail_01", "-o", str(out)]) == 2
    assert "did you mean 'pelvis'" in capsys.readouterr().err


def test_interrupted_mix_leaves_nothing(tmp_path):
    import signal
    import subprocess
    import sys
    import time
    out = tmp_path / "c.glb"
    p = subprocess.Popen([sys.executable, "-m", "skinmixer", "mix", str(SAMPLES / "centaur.mix.json"), "-o", str(out)],
                         stderr=subprocess.PIPE, text=True)
    time.sleep(1.0)                                  # inside the surface stage
    p.send_signal(signal.SIGINT)
    _, err = p.communicate(timeout=60)
    assert p.returncode in (130, 0)
    if p.returncode == 130:
        assert not out.exists() and "interrupted" in err and "Traceback" not in err
    assert not [f for f in tmp_path.iterdir() if f.name.startswith(".")]


def test_preview_is_fast_and_valid(tmp_path):
    import time

    from skinmixer import mix, save
    t = time.perf_counter()
    r = mix(SAMPLES / "centaur.mix.json", preview=True)
    assert time.perf_counter() - t < 1.0
    assert r.report["mesh"]["junction_faces"] == 0 and len(r.model.clips) == 6
    save(r.model, tmp_path / "p.glb")
    assert_valid(tmp_path / "p.glb")


def test_json_log_lines_for_engine_hooks(tmp_path, capsys):
    out = tmp_path / "t.glb"
    h, q = str(SAMPLES / "humanoid.glb"), str(SAMPLES / "quadruped.glb")
    assert main(["--log-format", "json", "mix", h, q, "--attach", "humanoid:pelvis=quadruped:tail_01", "-o", str(out)]) == 0
    lines = [json.loads(x) for x in capsys.readouterr().err.splitlines()]
    messages = [x["message"] for x in lines]
    assert any(m.startswith("surface") for m in messages) and any(m.startswith("wrote") for m in messages)
    assert {x["level"] for x in lines} <= {"info", "warning"}
