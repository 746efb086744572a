"""`skinmixer mix` end to end: a valid, deterministic glb and a complete report."""

import json

import pytest

from conftest import ROOT, assert_valid, mixed_sample
from skinmixer.cli import main
from skinmixer.gltf import read, to_glb_bytes

SAMPLES = ROOT / "sample_assets"


@pytest.mark.slow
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
    # Deterministic: the same bytes as the session's own, independent mix of the recipe
    # (skinmixer.mix, computed once for the tests that read it).
    assert out.read_bytes() == to_glb_bytes(mixed_sample("centaur").model)


@pytest.mark.slow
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
    out = tmp_path / "c.glb"
    # SIGINT as a terminal delivers it, even where the suite runs as a background job (which
    # starts with SIGINT ignored, and a child inherits that).
    p = subprocess.Popen([sys.executable, "-m", "skinmixer", "mix", str(SAMPLES / "centaur.mix.json"), "-o", str(out)],
                         stderr=subprocess.PIPE, text=True,
                         preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    # One line per finished stage: after "plan" the child is inside the surface stage, with
    # the weights, the animations, the report and the write still to come.
    seen = []
    for line in p.stderr:
        seen.append(line)
        if line.startswith("skinmixer: info: plan"):
            break
    assert seen and seen[-1].startswith("skinmixer: info: plan"), seen
    p.send_signal(signal.SIGINT)
    _, err = p.communicate(timeout=300)              # only a guard against a hang
    assert p.returncode == 130, "".join(seen) + err
    assert not out.exists() and "interrupted" in err and "Traceback" not in err
    assert not [f for f in tmp_path.iterdir() if f.name.startswith(".")]


def test_preview_skips_the_fusion_and_is_valid(tmp_path, monkeypatch):
    """--preview runs no fusion (what makes it quick): the inputs' own faces, seams open."""
    import skinmixer.pipeline
    from skinmixer import mix, save
    from skinmixer.geometry.edges import edge_counts, weld_by_position
    from skinmixer.metrics.mesh import face_provenance

    fused = mixed_sample("centaur")                  # the session's full mix, before fusing is barred

    def no_fusion(*args, **kwargs):
        raise AssertionError("the preview ran the surface fusion")
    monkeypatch.setattr(skinmixer.pipeline, "fuse", no_fusion)
    r = mix(SAMPLES / "centaur.mix.json", preview=True)
    assert r.report["mesh"]["junction_faces"] == 0 and len(r.model.clips) == 6
    mesh = r.model.mesh
    fm, _ = face_provenance(mesh.positions, mesh.triangles, [r.plan.models[n].mesh for n in r.surface.models])
    assert (fm >= 0).all()                           # every face verbatim from an input
    # Seams open: more border edges than the fused mix, whose seams are closed.
    def borders(m):
        _, counts = edge_counts(weld_by_position(m.positions)[m.triangles])
        return int((counts == 1).sum())
    assert borders(mesh) > borders(fused.model.mesh)
    save(r.model, tmp_path / "p.glb")
    assert_valid(tmp_path / "p.glb")


def test_json_log_lines_for_engine_hooks(tmp_path, capsys):
    out = tmp_path / "t.glb"
    h, q = str(SAMPLES / "humanoid.glb"), str(SAMPLES / "quadruped.glb")
    # --preview: every stage logs as in a full mix (test_mix_sample_centaur), without the fusion's second.
    assert main(["--log-format", "json", "mix", h, q, "--attach", "humanoid:pelvis=quadruped:tail_01", "-o", str(out),
                 "--preview"]) == 0
    lines = [json.loads(x) for x in capsys.readouterr().err.splitlines()]
    messages = [x["message"] for x in lines]
    assert any(m.startswith("surface") for m in messages) and any(m.startswith("wrote") for m in messages)
    assert {x["level"] for x in lines} <= {"info", "warning"}
