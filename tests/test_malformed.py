"""Malformed input: a corpus of broken files, each a clean one-line error, plus fuzzing.

The corpus is generated here from valid files (the pattern of glTF-Validator's test
assets: one small file per failure, with the JSON location the error must name).
"""

from __future__ import annotations

import copy
import json
import random
import struct

import pytest

from conftest import asset
from gltf_builder import simple_skin
from skinmixer.cli import main
from skinmixer.errors import GltfError
from skinmixer.gltf import read, to_glb_bytes


def _glb(j: dict, bin_: bytes) -> bytes:
    text = json.dumps(j).encode()
    text += b" " * ((-len(text)) % 4)
    return (struct.pack("<III", 0x46546C67, 2, 28 + len(text) + len(bin_)) + struct.pack("<II", len(text), 0x4E4F534A)
            + text + struct.pack("<II", len(bin_), 0x004E4942) + bin_)


def _base():
    g = simple_skin()
    bin_ = bytes(g.bin) + b"\0" * ((-len(g.bin)) % 4)
    j = copy.deepcopy(g.json)
    j["buffers"] = [{"byteLength": len(bin_)}]
    return j, bin_


def _json_case(edit):
    def make():
        j, b = _base()
        b = bytearray(b)
        out = edit(j, b)
        if out is not None:
            j, b = out
        return _glb(j, bytes(b))
    return make


def _bytes_case(edit):
    def make():
        j, b = _base()
        return edit(_glb(j, b))
    return make


def _accessor_of(j, name):
    return j["meshes"][0]["primitives"][0]["attributes"][name]


def _poke_float(j, b, acc_index, value, element=0):
    view = j["bufferViews"][j["accessors"][acc_index]["bufferView"]]
    struct.pack_into("<f", b, view["byteOffset"] + 4 * element, value)


def _set(path, value):
    def edit(j, b):
        o = j
        for k in path[:-1]:
            o = o[k]
        o[path[-1]] = value
    return edit


CORPUS = {
    # container
    "empty": (_bytes_case(lambda d: b""), "shorter than a glb header"),
    "truncated_header": (_bytes_case(lambda d: d[:8]), "shorter than a glb header"),
    "bad_magic": (_bytes_case(lambda d: b"glTx" + d[4:]), "bad magic"),
    "version_1": (_bytes_case(lambda d: d[:4] + struct.pack("<I", 1) + d[8:]), "version 1"),
    "length_mismatch": (_bytes_case(lambda d: d[:8] + struct.pack("<I", len(d) + 4) + d[12:]), "header says"),
    "truncated_file": (_bytes_case(lambda d: d[:8] + struct.pack("<I", len(d) - 40) + d[12:-40]), "runs past the end"),
    "chunk_past_eof": (_bytes_case(lambda d: d[:12] + struct.pack("<I", len(d)) + d[16:]), "runs past the end"),
    "unaligned_chunk": (_bytes_case(lambda d: d[:12] + struct.pack("<I", struct.unpack_from("<I", d, 12)[0] - 1) + d[16:]),
                        "multiple of 4"),
    "bin_first": (_bytes_case(lambda d: d[:16] + struct.pack("<I", 0x004E4942) + d[20:]), "first glb chunk must be JSON"),
    "bom": (_bytes_case(lambda d: d[:20] + b"\xef\xbb\xbf" + d[23:]), "byte-order mark"),
    "bad_utf8": (_bytes_case(lambda d: d[:20] + b"{\xff" + d[22:]), "not valid UTF-8"),
    "invalid_json": (_bytes_case(lambda d: d[:20] + b"{{" + d[22:]), "invalid JSON"),
    # JSON root
    "root_array": (_json_case(lambda j, b: ([1, 2], b)), "root must be an object"),
    "no_asset": (_json_case(lambda j, b: j.pop("asset") and None), "asset"),
    "asset_v1": (_json_case(_set(["asset", "version"], "1.0")), "asset.version"),
    "draco_required": (_json_case(_set(["extensionsRequired"], ["KHR_draco_mesh_compression"])), "extensionsRequired[0]"),
    # buffers, views, accessors
    "buffer_longer_than_bin": (_json_case(lambda j, b: j["buffers"][0].update(byteLength=len(b) + 400)), "buffers[0].byteLength"),
    "external_uri_in_glb": (_json_case(lambda j, b: j["buffers"].append({"byteLength": 4, "uri": "x.bin"})), "buffers[1].uri"),
    "view_past_buffer": (_json_case(lambda j, b: j["bufferViews"][0].update(byteLength=10 ** 6)), "bufferViews[0]"),
    "accessor_past_view": (_json_case(lambda j, b: j["accessors"][0].update(count=11)), "accessors[0]"),
    "accessor_count_4e9": (_json_case(lambda j, b: j["accessors"][0].update(count=4_000_000_000)), "accessors[0].count"),
    "accessor_count_0": (_json_case(lambda j, b: j["accessors"][0].update(count=0)), "accessors[0].count"),
    "accessor_count_float": (_json_case(lambda j, b: j["accessors"][0].update(count=10.0)), "accessors[0].count"),
    "accessor_bad_offset": (_json_case(lambda j, b: j["accessors"][0].update(byteOffset=-4)), "accessors[0].byteOffset"),
    "position_index_oob": (_json_case(lambda j, b: j["meshes"][0]["primitives"][0]["attributes"].update(POSITION=999)),
                           "attributes.POSITION"),
    "position_vec2": (_json_case(lambda j, b: j["accessors"][0].update(type="VEC2")), "accessors[0].type"),
    "ibm_not_float": (_json_case(lambda j, b: j["accessors"][j["skins"][0]["inverseBindMatrices"]].update(componentType=5121)),
                      "componentType"),
    "bad_stride": (_json_case(lambda j, b: j["bufferViews"][0].update(byteStride=3)), "byteStride"),
    "sparse_index_oob": (_json_case(lambda j, b: j["accessors"][0].update(sparse={
        "count": 1, "indices": {"bufferView": _add_view(j, b, struct.pack("<HH", 50, 0)), "componentType": 5123},
        "values": {"bufferView": 0}})), "sparse.indices"),
    # numbers
    "nan_position": (_json_case(lambda j, b: _poke_float(j, b, _accessor_of(j, "POSITION"), float("nan"))), "NaN or infinite"),
    "inf_ibm": (_json_case(lambda j, b: _poke_float(j, b, j["skins"][0]["inverseBindMatrices"], float("inf"), 5)),
                "NaN or infinite"),
    "singular_ibm": (_json_case(lambda j, b: [_poke_float(j, b, j["skins"][0]["inverseBindMatrices"], 0.0, k) for k in (0, 5, 10)]
                               and None), "inverseBindMatrices"),
    "non_increasing_times": (_json_case(lambda j, b: _poke_float(j, b, j["animations"][0]["samplers"][0]["input"], 0.75)),
                             "strictly increasing"),
    "negative_time": (_json_case(lambda j, b: _poke_float(j, b, j["animations"][0]["samplers"][0]["input"], -1.0)),
                      "negative"),
    "rotation_not_unit": (_json_case(lambda j, b: j["nodes"][2].update(rotation=[0, 0, 0, 2.0])), "nodes[2].rotation"),
    "matrix_sheared": (_json_case(lambda j, b: j["nodes"][2].pop("translation") and j["nodes"][2].update(matrix=[1, 0, 0, 0, 1, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1])),
                       "not decomposable"),
    "matrix_nan_string": (_json_case(lambda j, b: j["nodes"][2].pop("translation") and j["nodes"][2].update(matrix=["NaN"] + [0] * 15)), "nodes[2].matrix[0]"),
    # graph
    "node_cycle": (_json_case(lambda j, b: j["nodes"][2].update(children=[1]) or j["scenes"][0].update(nodes=[0])), "cycle"),
    "two_parents": (_json_case(lambda j, b: j["nodes"][0].update(children=[2])), "already has parent"),
    "self_child": (_json_case(lambda j, b: j["nodes"][1].update(children=[1])), "its own child"),
    "child_oob": (_json_case(lambda j, b: j["nodes"][1].update(children=[77])), "nodes[1].children[0]"),
    "scene_non_root": (_json_case(lambda j, b: j["scenes"][0].update(nodes=[0, 1, 2])), "not a root node"),
    "skin_no_joints": (_json_case(lambda j, b: j["skins"][0].update(joints=[])), "skins[0].joints"),
    "skin_oob": (_json_case(lambda j, b: j["nodes"][0].update(skin=5)), "nodes[0].skin"),
    # geometry and skin data
    "indices_oob": (_json_case(lambda j, b: _set_index(j, b, 99)), "indices"),
    "joint_index_oob": (_json_case(lambda j, b: _set_joint(j, b, 7)), "JOINTS_0"),
    "no_weights": (_json_case(lambda j, b: j["meshes"][0]["primitives"][0]["attributes"].pop("WEIGHTS_0") and None),
                   "JOINTS_0 and WEIGHTS_0"),
    "not_rigged": (_json_case(lambda j, b: [j.pop("skins"), j["nodes"][0].pop("skin"), j.pop("animations")] and None),
                   "not a rigged model"),
    "sampler_oob": (_json_case(lambda j, b: j["animations"][0]["channels"][0].update(sampler=3)), "channels[0].sampler"),
    "output_count": (_json_case(lambda j, b: j["accessors"][j["animations"][0]["samplers"][0]["output"]].update(count=2)),
                     "samplers[0].output"),
}


def _add_view(j, b, data: bytes) -> int:
    j["bufferViews"].append({"buffer": 0, "byteOffset": len(b), "byteLength": len(data)})
    b += data + b"\0" * ((-len(data)) % 4)
    j["buffers"][0]["byteLength"] = len(b)
    return len(j["bufferViews"]) - 1


def _set_index(j, b, value):
    acc = j["accessors"][j["meshes"][0]["primitives"][0]["indices"]]
    off = j["bufferViews"][acc["bufferView"]]["byteOffset"]
    struct.pack_into("<H", b, off + 2, value)


def _set_joint(j, b, value):
    acc = j["accessors"][_accessor_of(j, "JOINTS_0")]
    off = j["bufferViews"][acc["bufferView"]]["byteOffset"]
    b[off] = value   # vertex 0, slot 0, which has weight 1


def test_corpus_size():
    assert len(CORPUS) >= 25


def test_base_of_corpus_is_valid(tmp_path):
    j, b = _base()
    p = tmp_path / "ok.glb"
    p.write_bytes(_glb(j, b))
    read(p)


@pytest.mark.parametrize("name", sorted(CORPUS))
def test_malformed_file_gives_clean_error(tmp_path, name, capsys):
    make, expected = CORPUS[name]
    p = tmp_path / f"{name}.glb"
    p.write_bytes(make())
    with pytest.raises(GltfError) as e:
        read(p)
    msg = str(e.value)
    assert str(p) in msg and expected in msg, msg
    assert "\n" not in msg
    assert main(["info", str(p)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("skinmixer: error: ") and "Traceback" not in err


def test_deeply_nested_json(tmp_path):
    p = tmp_path / "deep.gltf"
    p.write_bytes(b'{"asset":{"version":"2.0"},"x":' + b"[" * 100000 + b"]" * 100000 + b"}")
    with pytest.raises(GltfError, match="nested too deeply"):
        read(p)


@pytest.mark.parametrize("uri,expected", [
    ("data:application/octet-stream;base64," + "@" * 800, "not valid base64"),
    ("data:application/octet-stream;base64,AAAA", "less than the declared"),
    ("/etc/passwd", "absolute or remote"),
    ("http://example.com/a.bin", "absolute or remote"),
    ("missing.bin", "cannot read external file"),
])
def test_bad_uris(tmp_path, uri, expected):
    j, b = _base()
    j["buffers"] = [{"byteLength": len(b), "uri": uri}]
    p = tmp_path / "u.gltf"
    p.write_text(json.dumps(j))
    with pytest.raises(GltfError, match=expected):
        read(p)


def test_missing_file_and_directory(tmp_path):
    with pytest.raises(GltfError, match="file not found"):
        read(tmp_path / "nope.glb")
    with pytest.raises(GltfError, match="cannot read"):
        read(tmp_path)


def _check_load(p):
    """Either a clean error or a model the writer can serialize."""
    try:
        m = read(p)
    except GltfError:
        return "error"
    to_glb_bytes(m)
    return "ok"


@pytest.mark.slow
def test_random_byte_mutations(tmp_path):
    """Seeded byte-level fuzzing of a real asset: flips, truncations, splices."""
    data = asset("fox").read_bytes()
    rng = random.Random(1234)
    outcomes = {"ok": 0, "error": 0}
    for i in range(300):
        d = bytearray(data)
        kind = rng.randrange(4)
        if kind == 0:
            for _ in range(rng.randint(1, 8)):
                d[rng.randrange(len(d))] = rng.randrange(256)
        elif kind == 1:
            d = d[: rng.randrange(len(d))]
        elif kind == 2:   # only inside the JSON chunk, where structure lives
            n = struct.unpack_from("<I", data, 12)[0]
            for _ in range(rng.randint(1, 4)):
                d[20 + rng.randrange(n)] = rng.choice(b'0123456789-.e[]{}",:')
        else:
            a = rng.randrange(len(d))
            d[a:a] = bytes(rng.randrange(256) for _ in range(rng.randint(1, 16)))
        p = tmp_path / f"m{i}.glb"
        p.write_bytes(bytes(d))
        outcomes[_check_load(p)] += 1
        p.unlink()
    assert outcomes["error"] > 50


LEAF_VALUES = [-1, 0, 1, 2, 3, 255, 65536, 2 ** 31, 2 ** 32 + 1, 4_000_000_000, 10 ** 30, -(10 ** 30), 0.5, 1e308,
               "x", "", None, True, [], {}, [0], {"a": 1}]


def _leaves(o, path=()):
    if isinstance(o, dict):
        for k, v in o.items():
            yield path + (k,)
            yield from _leaves(v, path + (k,))
    elif isinstance(o, list):
        for i, v in enumerate(o):
            yield path + (i,)
            yield from _leaves(v, path + (i,))


@pytest.mark.slow
def test_random_json_mutations(tmp_path):
    """Structure-aware fuzzing: replace a random JSON value of a valid file."""
    j0, b = _base()
    fox = asset("fox").read_bytes()
    n = struct.unpack_from("<I", fox, 12)[0]
    fox_json = json.loads(fox[20:20 + n])
    fox_bin = fox[20 + n + 8:]
    rng = random.Random(99)
    outcomes = {"ok": 0, "error": 0}
    for i in range(500):
        src_j, src_b = (j0, b) if i % 2 else (fox_json, fox_bin)
        j = copy.deepcopy(src_j)
        paths = list(_leaves(j))
        for _ in range(rng.randint(1, 3)):
            path = rng.choice(paths)
            o = j
            try:
                for k in path[:-1]:
                    o = o[k]
                o[path[-1]] = copy.deepcopy(rng.choice(LEAF_VALUES))
            except (KeyError, IndexError, TypeError):
                pass
        p = tmp_path / f"j{i}.glb"
        try:
            p.write_bytes(_glb(j, src_b))
        except (TypeError, ValueError):
            continue
        outcomes[_check_load(p)] += 1
        p.unlink()
    assert outcomes["error"] > 100 and outcomes["ok"] > 5
