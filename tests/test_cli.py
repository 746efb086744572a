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


def test_info_tree_follows_the_parents(capsys):
    """cesium_man stores leg_joint_L_2 after leg_joint_R_1: the text tree still puts every
    joint under its parent, as --json's parents say."""
    assert main(["--quiet", "info", "--json", str(asset("cesium_man"))]) == 0
    parents = {j["name"]: j["parent"] for j in json.loads(capsys.readouterr().out)["joints"]}
    assert main(["--quiet", "info", str(asset("cesium_man"))]) == 0
    text = capsys.readouterr().out
    lines = text.split("joints (name, vertices weighted):\n")[1].split("clips:")[0].splitlines()
    stack = []                                    # (indent, name) of the open ancestors
    for line in lines:
        indent = len(line) - len(line.lstrip())
        name = line.split()[0]
        while stack and stack[-1][0] >= indent:
            stack.pop()
        assert (stack[-1][1] if stack else None) == parents[name], line
        stack.append((indent, name))
    assert len(lines) == len(parents)
    assert "height" in text and "m (glTF lengths are metres)" in text


def test_a_closed_pipe_ends_quietly():
    """`skinmixer info X | head -1`: no BrokenPipeError, the conventional SIGPIPE status."""
    p = subprocess.Popen([sys.executable, "-m", "skinmixer", "info", str(asset("fox"))], stdout=subprocess.PIPE,
                         stderr=subprocess.PIPE)
    p.stdout.readline()
    p.stdout.close()
    err = p.stderr.read().decode()
    p.wait(timeout=60)
    assert "Error" not in err and "Traceback" not in err, err
    assert p.returncode in (0, 141), (p.returncode, err)


def test_the_command_line_starts_without_the_heavy_modules():
    """A Ctrl-C while numpy / scipy / libigl load lands in the command's handler (exit 130,
    one line), not in a bare import traceback: the package imports them on first use."""
    code = "import sys, skinmixer.cli; print(sorted(m for m in ('numpy', 'scipy', 'igl') if m in sys.modules))"
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert r.stdout.strip() == "[]", r.stdout
    import skinmixer
    assert skinmixer.mix.__name__ == "mix" and skinmixer.Model.__name__ == "Model"


def test_json_logs_carry_level_stage_seconds_message_for_every_line(tmp_path, capsys):
    from conftest import ROOT
    out = tmp_path / "t.glb"
    rc = main(["--log-format", "json", "mix", str(ROOT / "sample_assets" / "centaur.mix.json"), "-o", str(out),
               "--preview"])
    assert rc == 0
    lines = [json.loads(x) for x in capsys.readouterr().err.splitlines()]
    assert lines and all(set(x) == {"level", "stage", "seconds", "message"} for x in lines)
    stages = [x for x in lines if x["stage"]]
    assert {"load", "plan", "surface"} <= {x["stage"] for x in stages}
    assert all(isinstance(x["seconds"], float) and x["message"].startswith(x["stage"]) for x in stages)
    assert main(["--log-format", "json", "info", str(tmp_path / "missing.glb")]) == 2
    err = [json.loads(x) for x in capsys.readouterr().err.splitlines()]
    assert len(err) == 1 and err[0]["level"] == "error" and "missing.glb" in err[0]["message"]


def test_mix_refuses_a_gltf_output(tmp_path, capsys):
    from conftest import ROOT
    out = tmp_path / "t.gltf"
    assert main(["mix", str(ROOT / "sample_assets" / "centaur.mix.json"), "-o", str(out)]) == 2
    assert "name the output .glb" in capsys.readouterr().err and not out.exists()


def test_render_time_needs_a_clip_and_clip_names_take_both_spellings(tmp_path, capsys):
    from skinmixer.cli import find_clip
    from skinmixer.errors import SkinmixerError
    names = ["fox.Run", "fox.Walk", "human.run_root.001"]
    assert find_clip("fox.Run", names, "m") == find_clip("fox:Run", names, "m") == find_clip("Run", names, "m")
    try:
        find_clip("Rnu", names, "m")
    except SkinmixerError as e:
        assert "did you mean 'fox.Run'" in str(e)
    else:
        raise AssertionError("no error")
    assert main(["render", str(asset("fox")), "-o", str(tmp_path / "x.png"), "--time", "0.5"]) == 2
    assert "--time needs --clip" in capsys.readouterr().err


def test_plan_refuses_the_clips_mix_refuses(tmp_path, capsys):
    from conftest import ROOT
    rec = json.loads((ROOT / "sample_assets" / "centaur.mix.json").read_text())
    for m in rec["models"].values():
        m["path"] = str(ROOT / "sample_assets" / m["path"])
    first = next(iter(rec["models"]))
    for bad, msg in (([f"{first}:no_such_clip"], "has no clip 'no_such_clip'"), ([first], 'must look like "model:clip"')):
        p = tmp_path / "r.mix.json"
        p.write_text(json.dumps(dict(rec, animations=bad)))
        assert main(["plan", str(p)]) == 2
        assert msg in capsys.readouterr().err
