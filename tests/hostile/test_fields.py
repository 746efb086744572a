"""Hostile input (issue 19): fields that are valid but odd are handled, invalid ones are one
line and exit 2 naming the field - never an internal error. Each file is the sample humanoid
with one field changed, built in the test."""

import json
import struct

import pytest

from conftest import ROOT, assert_valid
from skinmixer.cli import main

SAMPLES = ROOT / "sample_assets"


def _humanoid_with(tmp_path, change, name="h"):
    raw = (SAMPLES / "humanoid.glb").read_bytes()
    jlen = struct.unpack_from("<I", raw, 12)[0]
    g = json.loads(raw[20:20 + jlen])
    change(g)
    j = json.dumps(g).encode()
    j += b" " * (-len(j) % 4)
    body = struct.pack("<II", len(j), 0x4E4F534A) + j + raw[20 + jlen:]
    p = tmp_path / f"{name}.glb"
    p.write_bytes(struct.pack("<III", 0x46546C67, 2, 12 + len(body)) + body)
    return p


def _pbr(g):
    return g["materials"][0].setdefault("pbrMetallicRoughness", {})


BAD = {
    "baseColorFactor short": (lambda g: _pbr(g).__setitem__("baseColorFactor", [1, 1]), "baseColorFactor: must be 4"),
    "baseColorFactor text": (lambda g: _pbr(g).__setitem__("baseColorFactor", "red"), "baseColorFactor: must be 4"),
    "metallicFactor range": (lambda g: _pbr(g).__setitem__("metallicFactor", 7), "metallicFactor: must be a number"),
    "pbr not an object": (lambda g: g["materials"][0].__setitem__("pbrMetallicRoughness", [1]), "must be an object"),
    "texture without index": (lambda g: _pbr(g).__setitem__("baseColorTexture", {}), "index: must be a non-negative"),
    "texCoord text": (lambda g: _pbr(g).__setitem__("baseColorTexture", {"index": 0, "texCoord": "a"}), "texCoord"),
    "alphaMode": (lambda g: g["materials"][0].__setitem__("alphaMode", "GLOW"), "alphaMode: must be"),
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_invalid_material_fields_are_one_line_errors(tmp_path, capsys, case):
    change, msg = BAD[case]
    p = _humanoid_with(tmp_path, change)
    for argv in (["info", str(p)], ["mix", str(p), str(SAMPLES / "quadruped.glb"), "--attach",
                                     "h:pelvis=quadruped:tail_01", "-o", str(tmp_path / "o.glb")]):
        assert main(argv) == 2, (case, argv[0])
        err = capsys.readouterr().err
        assert msg in err and "internal error" not in err and len(err.splitlines()) == 1, err


def _zero_scale(g):
    for n in g["nodes"]:
        if n.get("name") == "calf.l":
            n["scale"] = [0, 0, 0]


@pytest.mark.parametrize("change", [lambda g: g["materials"][0].__setitem__("extras", [1, 2]), _zero_scale],
                         ids=["extras array", "zero-scale joint"])
def test_valid_odd_fields_mix(tmp_path, change):
    """Material extras of any JSON type are carried; a joint scaled to zero collapses its
    subtree instead of crashing the posing."""
    p = _humanoid_with(tmp_path, change)
    out = tmp_path / "o.glb"
    assert main(["--quiet", "mix", str(p), str(SAMPLES / "quadruped.glb"), "--attach", "h:pelvis=quadruped:tail_01",
                 "-o", str(out)]) == 0
    assert_valid(out)


def _big_accessor(g):
    g["accessors"].append({"componentType": 5126, "count": 10_000_000, "type": "MAT4"})
    g.setdefault("skins", [{}])[0]["inverseBindMatrices"] = len(g["accessors"]) - 1


def _late_key(g):
    """The first clip's first sampler read from a new buffer: keys at 0 s and 1e5 s."""
    import base64
    import numpy as np
    data = np.array([0.0, 1e5], dtype="<f4").tobytes() + np.tile([0.0, 0, 0, 1], 2).astype("<f4").tobytes()
    g["buffers"].append({"byteLength": len(data),
                         "uri": "data:application/octet-stream;base64," + base64.b64encode(data).decode()})
    b = len(g["buffers"]) - 1
    g["bufferViews"] += [{"buffer": b, "byteOffset": 0, "byteLength": 8}, {"buffer": b, "byteOffset": 8, "byteLength": 32}]
    v = len(g["bufferViews"])
    g["accessors"] += [{"bufferView": v - 2, "componentType": 5126, "count": 2, "type": "SCALAR", "min": [0], "max": [1e5]},
                       {"bufferView": v - 1, "componentType": 5126, "count": 2, "type": "VEC4"}]
    smp = g["animations"][0]["samplers"][0]
    smp.update(input=len(g["accessors"]) - 2, output=len(g["accessors"]) - 1)
    for ch in g["animations"][0]["channels"]:
        if ch["sampler"] == 0:
            ch["target"]["path"] = "rotation"


@pytest.mark.parametrize("change, msg", [
    (_big_accessor, "components exceed the limit"),
    (lambda g: g.__setitem__("animations", g["animations"] * (513 // len(g["animations"]) + 1)), "clips exceed the limit"),
    (_late_key, "past the limit of 3600 s"),
    (lambda g: g["nodes"].extend({} for _ in range(200_001)), "nodes exceed the limit"),
    (lambda g: [p.__setitem__("targets", [{"POSITION": p["attributes"]["POSITION"]}] * 1025)
                for m in g["meshes"] for p in m["primitives"]], "morph targets exceed the limit"),
], ids=["10M matrices without a bufferView", "600 clips", "a key at 1e5 s", "200 001 nodes", "1025 morph targets"])
def test_budgets_refuse_before_allocating(tmp_path, capsys, change, msg):
    """A small file that would cost gigabytes: refused with the figure and the limit."""
    import time
    p = _humanoid_with(tmp_path, change)
    t = time.perf_counter()
    assert main(["info", str(p)]) == 2
    assert time.perf_counter() - t < 10
    err = capsys.readouterr().err
    assert msg in err and len(err.splitlines()) == 1


def test_a_deep_joint_chain_reads_in_linear_time(tmp_path):
    """20 000 joints in one chain (the reader used to walk every ancestor of every joint:
    quadratic, 51 s)."""
    import time
    import numpy as np
    from skinmixer.gltf import read, write
    from skinmixer.model import Model, Skeleton, Skin
    m = read(SAMPLES / "humanoid.glb")
    n = 20_000
    bind = np.tile(np.eye(4), (n, 1, 1))
    bind[:, 1, 3] = 1e-3 * np.arange(n)
    sk = Skeleton([f"j{i}" for i in range(n)], np.arange(-1, n - 1), np.tile([0, 1e-3, 0], (n, 1)).astype(float),
                  np.tile([0, 0, 0, 1.0], (n, 1)), np.ones((n, 3)), bind)
    k = m.skin.joints.shape[1]
    skin = Skin(np.zeros_like(m.skin.joints), np.tile(np.eye(k)[0], (m.mesh.n_vertices, 1)))
    write(Model("deep", m.mesh, sk, skin, [], m.materials), tmp_path / "deep.glb")
    t = time.perf_counter()
    assert read(tmp_path / "deep.glb").skeleton.n_joints == n
    assert time.perf_counter() - t < 15


def test_a_deeply_nested_recipe_is_a_one_line_error(tmp_path, capsys):
    p = tmp_path / "deep.mix.json"
    p.write_text("[" * 100_000 + "]" * 100_000)
    assert main(["plan", str(p)]) == 2
    err = capsys.readouterr().err
    assert "nested too deeply" in err and len(err.splitlines()) == 1


def _flip_exponent(raw: bytes, vertex: int = 1200) -> bytes:
    """The sample humanoid with bit 30 of one vertex's x flipped: 0.77 becomes 2.6e38 (finite,
    valid glTF; the mix used to exit 0 with a spike to the edge of float range)."""
    jlen = struct.unpack_from("<I", raw, 12)[0]
    g = json.loads(raw[20:20 + jlen])
    acc = g["accessors"][g["meshes"][0]["primitives"][0]["attributes"]["POSITION"]]
    bv = g["bufferViews"][acc["bufferView"]]
    at = 28 + jlen + bv.get("byteOffset", 0) + acc.get("byteOffset", 0) + 12 * vertex
    out = bytearray(raw)
    struct.pack_into("<I", out, at, struct.unpack_from("<I", out, at)[0] ^ (1 << 30))
    return bytes(out)


def _far_joint(g):
    """What the fuzz found: a joint's rest translation set to 2^31 (nodes[7] of the humanoid),
    which sent a seam loop of 4e10 samples into an allocation of 308 GB (exit 1)."""
    g["nodes"][7]["translation"] = [0, 0, 2 ** 31]


def _huge_scale(g):
    for n in g["nodes"]:
        if n.get("name") == "calf.l":
            n["scale"] = [1e5, 1e5, 1e5]


@pytest.mark.parametrize("make, msg", [
    (lambda tmp: (tmp / "h.glb").write_bytes(_flip_exponent((SAMPLES / "humanoid.glb").read_bytes())) and tmp / "h.glb",
     "mesh vertex 1200 lies 2.6"),
    (lambda tmp: _humanoid_with(tmp, _far_joint), "(its rest translation) moves 2.15e+09"),
    (lambda tmp: _humanoid_with(tmp, _huge_scale), "has scale 1e+05"),
], ids=["flipped exponent", "joint at 2^31", "joint scale 1e5"])
def test_values_absurd_for_the_model_are_refused(tmp_path, capsys, make, msg):
    """Finite, valid, and ten thousand times the model's own extent: a one-line exit 2."""
    p = make(tmp_path)
    for argv in (["info", str(p)], ["mix", str(p), str(SAMPLES / "quadruped.glb"), "--attach",
                                     f"{p.stem}:pelvis=quadruped:tail_01", "-o", str(tmp_path / "o.glb")]):
        assert main(argv) == 2, argv[0]
        err = capsys.readouterr().err
        assert msg in err and "a corrupted value?" in err and len(err.splitlines()) == 1, err


def _hour_key(seconds):
    def change(g):
        import base64
        import numpy as np
        data = np.array([0.0, seconds], dtype="<f4").tobytes() + np.tile([0.0, 0, 0, 1], 2).astype("<f4").tobytes()
        g["buffers"].append({"byteLength": len(data),
                             "uri": "data:application/octet-stream;base64," + base64.b64encode(data).decode()})
        b = len(g["buffers"]) - 1
        g["bufferViews"] += [{"buffer": b, "byteOffset": 0, "byteLength": 8},
                             {"buffer": b, "byteOffset": 8, "byteLength": 32}]
        v = len(g["bufferViews"])
        g["accessors"] += [{"bufferView": v - 2, "componentType": 5126, "count": 2, "type": "SCALAR", "min": [0],
                            "max": [seconds]}, {"bufferView": v - 1, "componentType": 5126, "count": 2, "type": "VEC4"}]
        smp = g["animations"][0]["samplers"][0]
        smp.update(input=len(g["accessors"]) - 2, output=len(g["accessors"]) - 1)
        for ch in g["animations"][0]["channels"]:
            if ch["sampler"] == 0:
                ch["target"]["path"] = "rotation"
    return change


def test_a_clip_too_long_to_resample_is_refused_before_the_fusion(tmp_path, capsys):
    """One key at 3,500 s (legal, 200 KB): 105,000 frames at 30 fps for every joint took 58 s
    and 3 GB; now refused at once, naming the clip and the budget, and a recipe that leaves
    the clips out still mixes."""
    import time
    p = _humanoid_with(tmp_path, _hour_key(3500.0))
    argv = ["mix", str(p), str(SAMPLES / "quadruped.glb"), "--attach", "h:pelvis=quadruped:tail_01", "-o",
            str(tmp_path / "o.glb")]
    t = time.perf_counter()
    assert main(argv) == 2 and time.perf_counter() - t < 5
    err = capsys.readouterr().err.strip().splitlines()
    assert "clip 'idle' (3500 s) is 105001 frames" in err[-1] and "SKINMIXER_LIMITS=frame_joints" in err[-1]
    rec = tmp_path / "r.mix.json"
    rec.write_text(json.dumps({"models": {"h": {"path": str(p)}, "q": {"path": str(SAMPLES / "quadruped.glb")}},
                               "actions": [{"op": "attach", "target": "h:pelvis", "source": "q:tail_01"}],
                               "animations": "none"}))
    assert main(["--quiet", "mix", str(rec), "-o", str(tmp_path / "o.glb")]) == 0


def test_budgets_can_be_raised_and_bad_settings_are_one_line(tmp_path, capsys, monkeypatch):
    p = _humanoid_with(tmp_path, lambda g: g.__setitem__("animations", g["animations"] * 200))
    assert main(["info", str(p)]) == 2 and "600 clips exceed the limit of 512" in capsys.readouterr().err
    monkeypatch.setenv("SKINMIXER_LIMITS", "clips=1000")
    assert main(["info", str(p)]) == 0
    capsys.readouterr()
    for bad, msg in [("clips=-3", "must be a positive number"), ("speed=2", "unknown budget 'speed'"),
                     ("clips=x", "must be a positive number")]:
        monkeypatch.setenv("SKINMIXER_LIMITS", bad)
        assert main(["info", str(p)]) == 2
        err = capsys.readouterr().err
        assert msg in err and len(err.splitlines()) == 1, err


def test_every_budget_is_named_in_the_help_and_the_readme():
    from skinmixer.cli import ENVIRONMENT
    from skinmixer.limits import DEFAULTS
    readme = (ROOT / "README.md").read_text()
    assert all(k in ENVIRONMENT and f"`{k}`" in readme for k in DEFAULTS)
