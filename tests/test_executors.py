"""Where `skinmixer build` mixes: `--executor local:N` and a Dask cluster (`dask://HOST:PORT`),
tested on a LocalCluster of 2 worker processes: the same bytes as a local build, a failing
recipe isolated, a killed worker's recipe retried, inputs sent as bytes."""

import json
import os
import signal
import threading
import time

import pytest

from conftest import ROOT
from skinmixer.build import build
from skinmixer.cli import main
from skinmixer.errors import SkinmixerError
from skinmixer.executors import Executor, parse_executor

SAMPLES = ROOT / "sample_assets"


def test_parse_executor():
    assert parse_executor(None, 3) == Executor("local", 3)
    assert parse_executor("local:4") == Executor("local", 4)
    assert parse_executor("dask://10.0.0.5:8786") == Executor("dask", address="tcp://10.0.0.5:8786")
    assert parse_executor("dask://sched.example:8786", send_inputs=True).send_inputs
    for bad, why in [("local:0", "expected local:N"), ("dask://host", "expected"), ("dask://h:99999", "expected"),
                     ("ray://h:1", "expected"), ("dask://h:1/x", "expected")]:
        with pytest.raises(SkinmixerError, match=why):
            parse_executor(bad)
    with pytest.raises(SkinmixerError, match="--jobs: not with --executor"):
        parse_executor("dask://h:1", jobs=2)
    with pytest.raises(SkinmixerError, match="--send-inputs: only with"):
        parse_executor("local:2", send_inputs=True)


@pytest.mark.slow
def test_unreachable_scheduler_is_one_line(tmp_path, capsys):
    pytest.importorskip("distributed")
    src = _recipes(tmp_path, ["humanoid_tail"])
    assert main(["build", str(src), "--out-dir", str(tmp_path / "o"), "--executor", "dask://127.0.0.1:9"]) == 2
    err = capsys.readouterr().err
    assert "cannot reach the Dask scheduler" in err and "Traceback" not in err


def _recipes(tmp_path, names, broken=False):
    src = tmp_path / "recipes"
    src.mkdir(exist_ok=True)
    for name in names:
        d = json.loads((SAMPLES / f"{name}.mix.json").read_text())
        for m in d["models"].values():
            m["path"] = str(SAMPLES / m["path"])
        (src / f"{name}.mix.json").write_text(json.dumps(d))
    if broken:
        d = json.loads((src / f"{names[0]}.mix.json").read_text())
        # Refused inside the mix (on the worker): the joint is looked up in the model read.
        target = d["actions"][0]["target"]
        d["name"], d["actions"][0]["target"] = "broken", target.split(":")[0] + ":nowhere"
        (src / "broken.mix.json").write_text(json.dumps(d))
    return src


def _outputs(folder):
    """{file name: bytes} of a build's glb files, and of its reports without their timings (the
    only figures that differ between two runs of one recipe)."""
    out = {p.name: p.read_bytes() for p in sorted(folder.glob("*.glb"))}
    for p in sorted(folder.glob("*.report.json")):
        rep = json.loads(p.read_text())
        out[p.name] = {k: v for k, v in rep.items() if k not in ("timings_s", "surface_timings_s")}
    return out


@pytest.fixture(scope="module")
def cluster():
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None,
                                  silence_logs=40) as c:
        yield c


def _dask(cluster) -> str:
    return "dask://" + cluster.scheduler_address.removeprefix("tcp://")


@pytest.mark.slow
def test_dask_build_matches_the_local_build(tmp_path, cluster, capsys):
    src = _recipes(tmp_path, ["humanoid_tail", "mermaid", "centaur"], broken=True)
    assert main(["--quiet", "build", str(src), "--out-dir", str(tmp_path / "local")]) == 2
    local = json.loads(capsys.readouterr().out)
    assert main(["build", str(src), "--out-dir", str(tmp_path / "dask"), "--executor", _dask(cluster)]) == 2
    out = capsys.readouterr()
    remote = json.loads(out.out)
    # One progress line per recipe, as each finishes; the failure isolated, with its error.
    assert out.err.count("skinmixer: info: built") == 3 and out.err.count("skinmixer: error: failed") == 1
    assert [f["recipe"] for f in remote["failed"]] == [f["recipe"] for f in local["failed"]]
    assert "nowhere" in remote["failed"][0]["error"] and remote["failed"][0]["kind"] == "input"
    assert len(remote["built"]) == 3 and _outputs(tmp_path / "dask") == _outputs(tmp_path / "local")
    # The manifest is the client's: nothing changed, nothing is sent again.
    assert main(["--quiet", "build", str(src), "--out-dir", str(tmp_path / "dask"), "--executor", _dask(cluster)]) == 2
    again = json.loads(capsys.readouterr().out)
    assert again["built"] == [] and len(again["skipped"]) == 3
    # Inputs sent as bytes (no shared storage): the same bytes, the report naming the
    # client's paths (it has each input's path and sha256).
    assert main(["--quiet", "build", str(src), "--out-dir", str(tmp_path / "sent"), "--executor", _dask(cluster),
                 "--send-inputs"]) == 2
    capsys.readouterr()
    assert _outputs(tmp_path / "sent") == _outputs(tmp_path / "local")


@pytest.mark.slow
def test_a_killed_worker_is_replaced_and_its_recipe_retried(tmp_path, cluster):
    from distributed import Client
    src = _recipes(tmp_path, ["centaur"])
    done = {}

    def run():
        done["summary"] = build([str(src)], tmp_path / "out", force=True,
                                executor=parse_executor(_dask(cluster)))

    with Client(cluster.scheduler_address) as client:
        pids = client.run(os.getpid)
        t = threading.Thread(target=run)
        t.start()
        end = time.monotonic() + 60
        busy = []
        while time.monotonic() < end and not busy:
            busy = [w for w, keys in client.processing().items() if keys]
            time.sleep(0.05)
        assert busy, "the recipe never reached a worker"
        time.sleep(0.5)                                 # inside the mix
        assert client.processing()[busy[0]], "the recipe ended before the worker could be killed"
        os.kill(pids[busy[0]], signal.SIGKILL)
        t.join(180)
        assert not t.is_alive()
        # The nanny started a new worker in place of the killed one.
        assert pids[busy[0]] not in client.run(os.getpid).values()
    summary = done["summary"]
    assert [b["recipe"] for b in summary["built"]] == [str(src / "centaur.mix.json")] and summary["failed"] == []
    assert main(["--quiet", "build", str(src), "--out-dir", str(tmp_path / "local")]) == 0
    assert _outputs(tmp_path / "out") == _outputs(tmp_path / "local")


@pytest.mark.slow
def test_child_processes_log_as_the_parent_is_set(tmp_path, capfd):
    """A recipe's warnings in a `--jobs 2` build are the parent's log lines (prefixed with the
    recipe's file name), and --quiet silences them as it does in a one-process build."""
    src = _recipes(tmp_path, ["humanoid_tail", "mermaid"])
    d = json.loads((src / "humanoid_tail.mix.json").read_text())
    d["models"]["dog"]["scale"] = 6                     # far too big: a scale_mismatch warning
    (src / "humanoid_tail.mix.json").write_text(json.dumps(d))
    capfd.readouterr()
    assert main(["--quiet", "build", str(src), "--out-dir", str(tmp_path / "q"), "--jobs", "2"]) == 0
    assert capfd.readouterr().err == ""
    assert main(["build", str(src), "--out-dir", str(tmp_path / "v"), "--jobs", "2"]) == 0
    err = capfd.readouterr().err.splitlines()
    assert any(x.startswith("skinmixer: warning: humanoid_tail.mix.json: scale_mismatch: dog is") for x in err)
    assert all(x.startswith("skinmixer: ") for x in err), [x for x in err if not x.startswith("skinmixer: ")]


def test_a_lost_signal_ends_a_local_build_before_its_next_recipe(tmp_path, monkeypatch):
    """A SIGTERM whose exception was lost in the parent (its number is still noted): the
    local build starts no further recipe."""
    from skinmixer import outputs
    from skinmixer.executors import run_local
    monkeypatch.setattr(outputs, "signalled", [signal.SIGTERM])
    with pytest.raises(outputs.Signalled):
        run_local([(str(tmp_path / "r.mix.json"), str(tmp_path))], jobs=2)
    assert list(tmp_path.iterdir()) == []
