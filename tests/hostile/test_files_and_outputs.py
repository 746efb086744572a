"""Hostile input (issue 19, first part): file access confined to the model's folder, outputs
that never overwrite an input, the recipe or each other, output-side mistakes as exit 2,
contradictory recipes refused. Every case is built in the test from the sample assets."""

import json
import os
import shutil

import pytest

from conftest import ROOT
from skinmixer.cli import main
from skinmixer.errors import GltfError
from skinmixer.gltf import read

SAMPLES = ROOT / "sample_assets"


def _gltf_with_image(folder, uri: str):
    """A .gltf (the sample humanoid, JSON + base64 buffer) whose first image points at ``uri``."""
    import base64
    import struct
    from skinmixer.gltf.document import load_document
    raw = (SAMPLES / "humanoid.glb").read_bytes()
    jlen = struct.unpack_from("<I", raw, 12)[0]
    gltf = json.loads(raw[20:20 + jlen])
    blen = struct.unpack_from("<I", raw, 20 + jlen)[0]
    blob = raw[28 + jlen:28 + jlen + blen]
    gltf["buffers"][0]["uri"] = "data:application/octet-stream;base64," + base64.b64encode(blob).decode()
    gltf["images"] = [{"uri": uri}]
    gltf["textures"] = [{"source": 0}]
    gltf["materials"][0].setdefault("pbrMetallicRoughness", {})["baseColorTexture"] = {"index": 0}
    p = folder / "model" / "m.gltf"
    p.parent.mkdir(parents=True, exist_ok=True)
    p.write_text(json.dumps(gltf))
    load_document(p)                          # the container itself is fine
    return p


@pytest.mark.parametrize("uri", ["../secret.png", "%2E%2E%2Fsecret.png", "%2Fetc%2Fpasswd", "/etc/passwd",
                                 "..%2F..%2F..%2F..%2Fetc%2Fpasswd", "sub/../../secret.png"])
def test_uris_stay_inside_the_models_folder(tmp_path, uri):
    (tmp_path / "secret.png").write_bytes(b"\x89PNG not really")
    p = _gltf_with_image(tmp_path, uri)
    with pytest.raises(GltfError, match="absolute or remote|leaves the model's folder"):
        read(p)


def test_a_wider_root_can_be_allowed(tmp_path, monkeypatch):
    shutil.copy(SAMPLES / "humanoid.glb", tmp_path / "x.glb")
    p = _gltf_with_image(tmp_path, "../secret.png")
    (tmp_path / "secret.png").write_bytes((ROOT / "tests" / "goldens" / "centaur_walk_lbs.png").read_bytes())
    monkeypatch.setenv("SKINMIXER_FILE_ROOT", str(tmp_path))
    assert read(p).materials.images


def test_only_regular_files_are_read(tmp_path):
    if not hasattr(os, "mkfifo"):
        pytest.skip("no FIFOs on this system")
    p = _gltf_with_image(tmp_path, "fifo.png")
    os.mkfifo(p.parent / "fifo.png")
    with pytest.raises(GltfError, match="not a regular file"):
        read(p)                                # returns at once: a FIFO is never opened


def _centaur(tmp_path):
    rec = json.loads((SAMPLES / "centaur.mix.json").read_text())
    for spec in rec["models"].values():
        spec["path"] = str(SAMPLES / spec["path"])
    p = tmp_path / "c.mix.json"
    p.write_text(json.dumps(rec))
    return p


def test_outputs_never_overwrite_inputs_the_recipe_or_each_other(tmp_path, capsys):
    r = _centaur(tmp_path)
    before = r.read_bytes()
    cases = [(["-o", str(r)], "is the recipe"),
             (["-o", str(SAMPLES / "humanoid.glb")], "one of the inputs"),
             (["-o", str(tmp_path / "a.glb"), "--report", str(SAMPLES / "humanoid.glb")], "one of the inputs"),
             (["-o", str(tmp_path / "a.glb"), "--report", str(tmp_path / "a.glb")], "the -o output"),
             (["-o", ""], "an output file name is required"),
             (["-o", str(tmp_path)], "is a folder"),
             (["-o", str(tmp_path / "nodir" / "a.glb")], "does not exist"),
             (["-o", str(tmp_path / "a.glb"), "--report", str(tmp_path / "nodir" / "r.json")], "does not exist")]
    for extra, msg in cases:
        assert main(["mix", str(r), *extra]) == 2, extra
        err = capsys.readouterr().err
        assert msg in err and len(err.splitlines()) == 1 and "Traceback" not in err, (extra, err)
    assert r.read_bytes() == before and not (tmp_path / "a.glb").exists()


def test_render_output_mistakes_exit_2(tmp_path, capsys):
    m = SAMPLES / "humanoid.glb"
    (tmp_path / "f").write_text("x")
    for extra, msg in ((["-o", str(m)], "the model rendered"), (["-o", str(tmp_path / "no" / "x.png")], "does not exist"),
                       (["-o", str(tmp_path)], "is a folder"), (["-o", str(tmp_path / "x.png"), "--fps", "0"], "--fps"),
                       (["-o", str(tmp_path / "x.png"), "--turntable", "-2"], "--turntable"),
                       (["-o", str(tmp_path / "x.png"), "--frames", "100000"], "--frames"),
                       (["-o", str(tmp_path / "x.png"), "--sequence", str(tmp_path / "f")], "is a file")):
        assert main(["render", str(m), *extra]) == 2, extra
        assert msg in capsys.readouterr().err, extra
    assert not (tmp_path / "x.png").exists()


def test_build_names_stay_inside_the_out_dir(tmp_path, capsys):
    src = tmp_path / "recipes"
    src.mkdir()
    rec = json.loads(_centaur(tmp_path).read_text())
    for name in ("../escaped", "/abs", ".hidden"):
        (src / "r.mix.json").write_text(json.dumps(dict(rec, name=name)))
        assert main(["--quiet", "build", str(src), "--out-dir", str(tmp_path / "out")]) == 2
        summary = json.loads(capsys.readouterr().out)
        assert "must be a plain file name" in summary["failed"][0]["error"]
    assert not (tmp_path / "escaped.glb").exists()
    (tmp_path / "file").write_text("x")
    assert main(["build", str(src), "--out-dir", str(tmp_path / "file")]) == 2
    assert "is a file" in capsys.readouterr().err
    # An out-dir among the models, with the name of one of them: refused, the input intact.
    shutil.copy(SAMPLES / "humanoid.glb", tmp_path / "humanoid.glb")
    shutil.copy(SAMPLES / "quadruped.glb", tmp_path / "quadruped.glb")
    local = dict(rec, name="humanoid", models={"horse": {"path": "quadruped.glb", "scale": 1.6},
                                               "human": {"path": "humanoid.glb"}})
    (tmp_path / "h.mix.json").write_text(json.dumps(local))
    before = (tmp_path / "humanoid.glb").read_bytes()
    assert main(["--quiet", "build", str(tmp_path / "h.mix.json"), "--out-dir", str(tmp_path)]) == 2
    assert "would overwrite one of its inputs" in json.loads(capsys.readouterr().out)["failed"][0]["error"]
    assert (tmp_path / "humanoid.glb").read_bytes() == before


@pytest.mark.parametrize("actions, msg", [
    ([{"op": "attach", "target": "human:pelvis", "source": "dog:tail_01"},
      {"op": "remove", "target": "dog:tail_01"}], "is the joint actions[0] grafts"),
    ([{"op": "remove", "target": "dog:tail_01"},
      {"op": "attach", "target": "human:pelvis", "source": "dog:tail_01"}], "is the joint actions[0] removes"),
    ([{"op": "attach", "target": "human:pelvis", "source": "dog:tail_01"}] * 2, "repeats actions[0]"),
])
def test_contradictory_recipes_are_refused(tmp_path, capsys, actions, msg):
    rec = json.loads((SAMPLES / "humanoid_tail.mix.json").read_text())
    for spec in rec["models"].values():
        spec["path"] = str(SAMPLES / spec["path"])
    p = tmp_path / "r.mix.json"
    p.write_text(json.dumps(dict(rec, actions=actions)))
    assert main(["plan", str(p)]) == 2
    assert msg in capsys.readouterr().err


@pytest.mark.parametrize("scale", [1e300, 1e-300, 1e7])
def test_absurd_scales_are_refused(tmp_path, capsys, scale):
    rec = json.loads(_centaur(tmp_path).read_text())
    rec["models"]["human"]["scale"] = scale
    p = tmp_path / "s.mix.json"
    p.write_text(json.dumps(rec))
    assert main(["plan", str(p)]) == 2
    assert "must be a number in [1e-6, 1e6]" in capsys.readouterr().err


def test_sigterm_leaves_nothing(tmp_path):
    """SIGTERM (a CI timeout, a killed import hook) mid-mix: exit 143, one line, no output,
    no temporary; the glb and the report are renamed together, so never one without the other."""
    import signal
    import subprocess
    import sys
    out, rep = tmp_path / "c.glb", tmp_path / "c.json"
    p = subprocess.Popen([sys.executable, "-m", "skinmixer", "mix", str(SAMPLES / "centaur.mix.json"), "-o", str(out),
                          "--report", str(rep)], stderr=subprocess.PIPE, text=True)
    for line in p.stderr:
        if line.startswith("skinmixer: info: plan"):
            break
    p.send_signal(signal.SIGTERM)
    _, err = p.communicate(timeout=300)
    assert p.returncode == 143 and "terminated" in err and "Traceback" not in err, err
    assert not out.exists() and not rep.exists() and list(tmp_path.iterdir()) == []


def test_a_swallowed_signal_still_stops_the_mix(tmp_path, capsys, monkeypatch):
    """A SIGTERM whose exception a library swallowed (the mix then runs on to the end, seen once
    in CI): the writer refuses, nothing is written, and the exit is still 143."""
    import signal
    from skinmixer import outputs, pipeline
    real = pipeline.fuse

    def fuse_signalled(*a, **k):       # the signal comes, its exception is lost where it landed
        try:
            signal.raise_signal(signal.SIGTERM)
        except outputs.Signalled:
            pass
        return real(*a, **k)
    monkeypatch.setattr(pipeline, "fuse", fuse_signalled)
    out, rep = tmp_path / "c.glb", tmp_path / "c.json"
    assert main(["mix", str(SAMPLES / "centaur.mix.json"), "-o", str(out), "--report", str(rep)]) == 143
    assert "terminated" in capsys.readouterr().err and list(tmp_path.iterdir()) == []
    assert outputs.signalled == []       # the next run in this process starts clean
    assert main(["--quiet", "mix", str(SAMPLES / "centaur.mix.json"), "-o", str(out), "--preview"]) == 0


def test_mix_writes_the_glb_and_the_report_together(tmp_path):
    out, rep = tmp_path / "c.glb", tmp_path / "c.json"
    assert main(["--quiet", "mix", str(SAMPLES / "centaur.mix.json"), "-o", str(out), "--report", str(rep),
                 "--preview"]) == 0
    assert out.stat().st_size > 0 and json.loads(rep.read_text())["name"] == "centaur"
    assert sorted(f.name for f in tmp_path.iterdir()) == ["c.glb", "c.json"]


@pytest.mark.slow
def test_build_workers_end_with_their_parent(tmp_path):
    """SIGTERM to `build --jobs 2` after its first recipe: the workers stop too (no output
    appears after the parent is gone) and leave no temporary."""
    import signal
    import subprocess
    import sys
    import time
    src = tmp_path / "recipes"
    src.mkdir()
    rec = json.loads(_centaur(tmp_path).read_text())
    # Twelve recipes: after the first is built, at least five rounds of two are left, so
    # the signal lands mid-build however fast one mix is (with six, a fast runner finished
    # the build before the signal once: exit 0).
    for k in range(12):
        (src / f"r{k}.mix.json").write_text(json.dumps(dict(rec, name=f"c{k}")))

    def attempt(out):
        p = subprocess.Popen([sys.executable, "-m", "skinmixer", "build", str(src), "--out-dir", str(out), "--jobs",
                              "2"], stderr=subprocess.PIPE, stdout=subprocess.PIPE, text=True)
        seen = []
        for line in p.stderr:
            seen.append(line)
            if line.startswith("skinmixer: info: built"):
                break
        p.send_signal(signal.SIGTERM)
        _, rest = p.communicate(timeout=300)
        return p.returncode, seen, rest

    out = tmp_path / "out"
    rc, seen, rest = attempt(out)
    if rc == 0:
        # Twice in about fifteen CI runs (2026-12-20) the whole build ended with exit 0, the
        # signal unseen, never locally; once more in a fresh folder, with what was read.
        out = tmp_path / "again"
        rc, seen, rest = attempt(out)
    assert rc == 143, (rc, seen[-3:], rest[-400:])
    made = sorted(f.name for f in out.iterdir())
    time.sleep(3)
    assert sorted(f.name for f in out.iterdir()) == made             # nobody writes after the parent
    assert not [n for n in made if n.endswith(".tmp")] and len([n for n in made if n.endswith(".glb")]) < 12
