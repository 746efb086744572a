"""Command line: info output, JSON, exit codes, one-line errors."""

import json
import subprocess
import sys

from conftest import asset
from skinmixer.cli import main


def test_info_text(capsys):
    assert main(["info", str(asset("fox"))]) == 0
    out = capsys.readouterr().out
    assert "24 joints, 3 clips" in out
    assert "      b_Hip_01  (" in out          # indented tree with vertex counts
    assert "Survey: 3.417 s" in out
    assert "up axis (guess): +Y" in out


def test_info_json(capsys):
    assert main(["--quiet", "info", "--json", str(asset("mannequiny"))]) == 0
    d = json.loads(capsys.readouterr().out)
    assert len(d["joints"]) == 45 and d["roots"] == ["pelvis"]
    assert d["mesh"]["components"] == 60 and d["mesh"]["uv_sets"] == 2 and d["mesh"]["color_sets"] == 2
    assert sum(j["vertices"] > 0 for j in d["joints"]) == 45
    assert {c["name"] for c in d["clips"]} >= {"idle_root.001", "run_root.001"}


def test_warnings_go_to_stderr_and_quiet_silences(capsys):
    assert main(["info", str(asset("rigged_figure"))]) == 0
    assert "skinmixer: warning:" in capsys.readouterr().err
    assert main(["--quiet", "info", str(asset("rigged_figure"))]) == 0
    assert capsys.readouterr().err == ""
    assert main(["--log-format", "json", "info", str(asset("rigged_figure"))]) == 0
    lines = capsys.readouterr().err.splitlines()
    assert lines and all(json.loads(l)["level"] == "warning" for l in lines)


def test_usage_errors_exit_2(capsys, tmp_path):
    assert main([]) == 2
    assert main(["bogus"]) == 2
    assert main(["info", str(tmp_path / "missing.glb")]) == 2
    err = capsys.readouterr().err
    assert "missing.glb: file not found" in err and "Traceback" not in err


def test_console_script_exit_codes(tmp_path):
    bad = tmp_path / "bad.glb"
    bad.write_bytes(b"glTF" + b"\0" * 20)
    r = subprocess.run([sys.executable, "-m", "skinmixer", "info", str(bad)], capture_output=True, text=True)
    assert r.returncode == 2 and r.stdout == "" and len(r.stderr.splitlines()) == 1
    r = subprocess.run([sys.executable, "-m", "skinmixer", "info", str(asset("simple_skin"))], capture_output=True, text=True)
    assert r.returncode == 0 and "2 joints" in r.stdout


def test_info_on_every_asset(any_asset, capsys):
    assert main(["--quiet", "info", "--json", str(any_asset)]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["mesh"]["triangles"] > 0 and d["bbox"]["diagonal"] > 0
    assert d["up_axis_guess"] == "+Y"      # every asset here is Y-up
