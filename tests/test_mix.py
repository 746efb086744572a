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
