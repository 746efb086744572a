"""Reader: every real asset, and one synthetic file per glTF feature the reader handles."""

from __future__ import annotations

import json
import logging

import numpy as np
import pytest

from conftest import asset
from gltf_builder import simple_skin
from skinmixer.gltf import read
from skinmixer.skinning import pose
from skinmixer.transforms import quat_to_matrix

# Rest-pose skinned bounding boxes measured independently by shared/assets/inspect_assets.py.
REST_BBOX = {
    "beetle_bot": ([-0.6702, -0.0167, -0.4156], [0.6702, 0.89, 0.8698]),
    "cesium_man": ([-0.5691, -0.0, -0.131], [0.5691, 1.5066, 0.181]),
    "mannequiny": ([-0.8204, -0.0045, -0.1205], [0.8204, 1.7934, 0.1958]),
    "quadruped_robot": ([-1.3682, -0.0626, -0.9468], [1.3682, 1.5479, 1.1729]),
    "rigged_figure": ([-0.5895, -0.0, -0.1309], [0.5895, 1.4499, 0.195]),
    "rigged_simple": ([-1.0, -4.5751, -1.0], [1.0, 4.5751, 1.0]),
    "robot_expressive": ([-1.5207, -0.0203, -1.2691], [1.5788, 4.4409, 1.416]),
}
COUNTS = {  # joints, clips
    "beetle_bot": (45, 5), "cesium_man": (19, 1), "fox": (24, 3), "mannequiny": (45, 10),
    "quadruped_robot": (11, 4), "rigged_figure": (19, 19), "rigged_simple": (2, 1),
    "robot_expressive": (43, 14), "simple_skin": (2, 1),
}


def _write(tmp_path, data: bytes, name="t.glb"):
    p = tmp_path / name
    p.write_bytes(data)
    return p


def test_every_asset_loads(any_asset):
    m = read(any_asset)
    joints, clips = COUNTS[any_asset.stem]
    assert m.skeleton.n_joints == joints
    assert len(m.clips) == clips
    assert (m.skeleton.parents < np.arange(m.skeleton.n_joints)).all()   # topological order
    assert np.allclose(m.skin.weights.sum(axis=1), 1.0, atol=1e-12)
    assert (m.skin.weights >= 0).all()
    assert m.mesh.triangles.max() < m.mesh.n_vertices
    assert len(set(m.skeleton.names)) == m.skeleton.n_joints
    for c in m.clips:
        for t in c.tracks:
            assert 0 <= t.joint < m.skeleton.n_joints
            assert np.all(np.diff(t.times) > 0)


@pytest.mark.parametrize("name", sorted(REST_BBOX))
def test_rest_pose_matches_independent_measure(name):
    """Folded Z-up roots, rigid bone-parented meshes and multi-skin files pose where they should."""
    m = read(asset(name))
    p = pose(m)
    lo, hi = REST_BBOX[name]
    assert np.allclose(p.min(axis=0), lo, atol=2e-4)
    assert np.allclose(p.max(axis=0), hi, atol=2e-4)


def test_fox_non_indexed_is_welded():
    m = read(asset("fox"))
    assert m.mesh.n_vertices < 1728           # 1728 unwelded corners
    assert m.mesh.n_faces == 576
    # Welded mesh is closed: every edge used by exactly two triangles.
    from skinmixer.geometry.edges import edge_counts, weld_by_position
    _, counts = edge_counts(weld_by_position(m.mesh.positions)[m.mesh.triangles])
    assert (counts == 2).all()


def test_robot_expressive_rigid_meshes_and_morphs():
    m = read(asset("robot_expressive"))
    one = m.skin.weights[:, 0] == 1.0
    assert one.sum() > 0.8 * m.mesh.n_vertices     # only the two hands are really skinned
    assert [t.name for t in m.mesh.morph_targets] == ["Angry", "Surprised", "Sad"]
    assert all(c.morph_tracks for c in m.clips)
    # The asset's weight tracks are all zero; a target at weight 1 moves some vertices only.
    rest = pose(m)
    m.mesh.morph_targets[0].weight = 1.0
    moved = np.linalg.norm(pose(m) - rest, axis=1) > 1e-6
    assert 0 < moved.sum() < 0.5 * m.mesh.n_vertices


def test_warnings_once_and_stable_names(caplog):
    with caplog.at_level(logging.WARNING, logger="skinmixer"):
        a = read(asset("rigged_figure"))
    unnorm = [r for r in caplog.records if "renormalized" in r.getMessage()]
    assert len(unnorm) == 1 and "rigged_figure.glb" in unnorm[0].getMessage()
    b = read(asset("rigged_figure"))
    assert a.skeleton.names == b.skeleton.names
    assert all(n.startswith("joint_") for n in a.skeleton.names)


def test_simple_synthetic(tmp_path):
    m = read(_write(tmp_path, simple_skin().glb()))
    assert m.skeleton.names == ["root", "tip"]
    assert m.mesh.n_vertices == 10 and m.mesh.n_faces == 8
    p = pose(m, "bend", 1.0)
    # Top vertices (weight 1 on tip) rotate 90 degrees about z around (0, 1, 0).
    top = m.skin.weights[:, 0] == 1.0
    top &= m.skin.joints[:, 0] == 1
    rest = m.mesh.positions[top]
    expect = (rest - [0, 1, 0]) @ quat_to_matrix([0, 0, 0.70710678, 0.70710678]).T + [0, 1, 0]
    assert np.allclose(p[top], expect, atol=1e-6)


def test_nan_weights_are_read_as_none_and_mended(tmp_path, caplog):
    """A vertex whose float weights are NaN (Quaternius' Wasp has three; Blender and three.js
    load it) is read, said once, and takes the skin of its nearest weighted vertex: it moves
    with the mesh around it instead of staying behind at rest."""
    plain = read(_write(tmp_path, simple_skin().glb(), "a.glb"))
    with caplog.at_level(logging.WARNING, logger="skinmixer"):
        m = read(_write(tmp_path, simple_skin(nan_rows=(9,)).glb(), "b.glb"))
    text = caplog.text
    assert "NaN or infinite skin weights" in text and "nearest weighted vertex" in text
    assert np.isfinite(m.skin.weights).all() and np.allclose(m.skin.weights.sum(axis=1), 1.0)
    near = int(np.argsort(np.linalg.norm(m.mesh.positions - m.mesh.positions[9], axis=1))[1])
    assert np.allclose(m.skin.dense(2)[9], plain.skin.dense(2)[near])


def test_a_real_asset_with_nan_weights_loads():
    m = read(asset("quaternius/Wasp"))
    assert np.isfinite(m.skin.weights).all() and len(m.clips) == 3


def test_skinned_node_transform_is_ignored(tmp_path):
    a = read(_write(tmp_path, simple_skin().glb(), "a.glb"))
    b = read(_write(tmp_path, simple_skin(mesh_node_transform=True).glb(), "b.glb"))
    assert np.allclose(pose(a, "bend", 0.7), pose(b, "bend", 0.7))


@pytest.mark.parametrize("ctype", [5121, 5123])
def test_normalized_integer_weights(tmp_path, ctype):
    f = read(_write(tmp_path, simple_skin().glb(), "f.glb"))
    q = read(_write(tmp_path, simple_skin(weights_ctype=ctype, joints_ctype=5123).glb(), "q.glb"))
    assert np.allclose(q.skin.weights.sum(axis=1), 1.0)
    assert np.abs(q.skin.dense(2) - f.skin.dense(2)).max() <= 1.0 / np.iinfo(np.uint8).max


@pytest.mark.parametrize("interp", ["STEP", "CUBICSPLINE", "LINEAR"])
def test_samplers(tmp_path, interp):
    from skinmixer.keyframes import sample_track
    m = read(_write(tmp_path, simple_skin(interpolation=interp).glb()))
    tr = m.clips[0].tracks[0]
    assert tr.interpolation == interp
    keys = np.array([[0, 0, 0, 1], [0, 0, 0.38268343, 0.92387953], [0, 0, 0.70710678, 0.70710678]])
    assert np.allclose(sample_track(tr, [0.0, 0.5, 1.0]), keys, atol=1e-6)
    mid = sample_track(tr, [0.25])[0]
    if interp == "STEP":
        assert np.allclose(mid, keys[0])
    else:
        assert 0.05 < mid[2] < 0.35 and abs(np.linalg.norm(mid) - 1) < 1e-9


def test_similarity_parent_is_folded(tmp_path):
    zup = np.array([[1, 0, 0, 0], [0, 0, -1, 0], [0, 1, 0, 0], [0, 0, 0, 1.0]]) * [[2], [2], [2], [1]]
    zup[3] = [0, 0, 0, 1]
    a = read(_write(tmp_path, simple_skin().glb(), "a.glb"))
    b = read(_write(tmp_path, simple_skin(parent_matrix=zup).glb(), "b.glb"))
    assert b.skeleton.n_joints == 2                       # folded, not a joint
    expect = pose(a, "bend", 0.6) @ zup[:3, :3].T
    assert np.allclose(pose(b, "bend", 0.6), expect, atol=1e-9)


def test_non_similarity_parent_becomes_joint(tmp_path):
    a = read(_write(tmp_path, simple_skin().glb(), "a.glb"))
    b = read(_write(tmp_path, simple_skin(parent_matrix=np.diag([1.0, 3.0, 0.5, 1.0])).glb(), "b.glb"))
    assert b.skeleton.n_joints == 3 and b.skeleton.names[0] == "Armature"
    expect = pose(a, "bend", 0.6) * [1.0, 3.0, 0.5]
    assert np.allclose(pose(b, "bend", 0.6), expect, atol=1e-9)


def test_sparse_accessor(tmp_path):
    g = simple_skin()
    acc = g.json["accessors"][g.json["meshes"][0]["primitives"][0]["attributes"]["POSITION"]]
    base = np.frombuffer(bytes(g.bin), np.float32, count=30,
                         offset=g.json["bufferViews"][acc["bufferView"]]["byteOffset"]).reshape(10, 3).copy()
    idx = g.view(np.array([3, 7], np.uint16).tobytes())
    val = g.view(np.array([[9, 9, 9], [8, 8, 8]], np.float32).tobytes())
    acc["sparse"] = {"count": 2, "indices": {"bufferView": idx, "componentType": 5123},
                     "values": {"bufferView": val}}
    m = read(_write(tmp_path, g.glb()))
    base[3], base[7] = 9, 8
    assert np.allclose(m.mesh.positions, base)


def test_interleaved_strided_view(tmp_path):
    g = simple_skin()
    prim = g.json["meshes"][0]["primitives"][0]
    pos_acc = g.json["accessors"][prim["attributes"]["POSITION"]]
    view = g.json["bufferViews"][pos_acc["bufferView"]]
    pos = np.frombuffer(bytes(g.bin), np.float32, count=30, offset=view["byteOffset"]).reshape(10, 3)
    nrm = np.tile(np.array([0, 0, 1], np.float32), (10, 1))
    inter = g.view(np.hstack([pos, nrm]).astype(np.float32).tobytes(), stride=24)
    g.json["accessors"] += [dict(pos_acc, bufferView=inter, byteOffset=0),
                            {"bufferView": inter, "byteOffset": 12, "componentType": 5126, "count": 10, "type": "VEC3"}]
    n = len(g.json["accessors"])
    prim["attributes"]["POSITION"], prim["attributes"]["NORMAL"] = n - 2, n - 1
    m = read(_write(tmp_path, g.glb()))
    assert np.allclose(m.mesh.positions, pos) and np.allclose(m.mesh.normals, nrm)


def test_eight_influences(tmp_path):
    g = simple_skin()
    prim = g.json["meshes"][0]["primitives"][0]
    # Spread each weight over two sets: JOINTS_1 repeats joints 1 and 0.
    w0 = np.tile([0.3, 0.2, 0.0, 0.0], (10, 1))
    w1 = np.tile([0.1, 0.1, 0.2, 0.1], (10, 1))
    prim["attributes"]["WEIGHTS_0"] = g.accessor(w0)
    prim["attributes"]["JOINTS_1"] = g.accessor(np.tile([1, 0, 1, 0], (10, 1)), 5121)
    prim["attributes"]["WEIGHTS_1"] = g.accessor(w1)
    m = read(_write(tmp_path, g.glb()))
    d = m.skin.dense(2)
    assert np.allclose(d[:, 0], 0.3 + 0.2)   # joint 0: WEIGHTS_0[0] + WEIGHTS_1[1] + WEIGHTS_1[3]
    assert np.allclose(d[:, 1], 0.2 + 0.1 + 0.2)


def test_gltf_embedded_and_sibling_files(tmp_path):
    g = simple_skin()
    a = read(_write(tmp_path, g.gltf_embedded(), "e.gltf"))
    j = dict(g.json)
    (tmp_path / "data.bin").write_bytes(bytes(g.bin))
    j["buffers"] = [{"byteLength": len(g.bin), "uri": "data.bin"}]
    b = read(_write(tmp_path, json.dumps(j).encode(), "s.gltf"))
    c = read(_write(tmp_path, g.glb(), "g.glb"))
    for m in (a, b):
        assert np.array_equal(m.mesh.positions, c.mesh.positions)
        assert np.allclose(pose(m, "bend", 0.3), pose(c, "bend", 0.3))


def test_two_skins_with_offset_bind(tmp_path):
    """A second skin over the same joints whose mesh space is shifted by a rigid offset."""
    g = simple_skin()
    prim = g.json["meshes"][0]["primitives"][0]
    pos = np.frombuffer(bytes(g.bin), np.float32, count=30,
                        offset=g.json["bufferViews"][g.json["accessors"][prim["attributes"]["POSITION"]]["bufferView"]]["byteOffset"]).reshape(10, 3)
    shifted = pos + [0, 0, 3]
    ibm = np.tile(np.eye(4), (2, 1, 1))
    ibm[:, 2, 3] = -3.0
    ibm[1, 1, 3] = -1.0
    prim2 = {"attributes": dict(prim["attributes"], POSITION=g.accessor(shifted, minmax=True)), "indices": prim["indices"]}
    g.json["meshes"].append({"primitives": [prim2]})
    g.json["skins"].append({"inverseBindMatrices": g.accessor(ibm.transpose(0, 2, 1).reshape(2, 16), atype="MAT4"),
                            "joints": [1, 2]})
    g.json["nodes"].append({"mesh": 1, "skin": 1})
    g.json["scenes"][0]["nodes"].append(3)
    m = read(_write(tmp_path, g.glb()))
    p = pose(m, "bend", 0.8)
    assert m.mesh.n_vertices == 20
    assert np.allclose(p[:10], p[10:], atol=1e-6)     # both copies land on the same place


def test_strip_and_fan_modes(tmp_path):
    g = simple_skin()
    prim = g.json["meshes"][0]["primitives"][0]
    prim["indices"] = g.accessor(np.array([0, 1, 2, 3, 4, 5]), 5123)
    prim["mode"] = 5
    m = read(_write(tmp_path, g.glb(), "s.glb"))
    assert m.mesh.n_faces == 4
    prim["mode"] = 6
    m = read(_write(tmp_path, g.glb(), "f.glb"))
    assert m.mesh.n_faces == 4 and (m.mesh.triangles[:, 0] == 0).all()


def test_skins_already_in_order_skip_the_sorts_with_the_same_result(monkeypatch):
    """_normalize_skin's shortcut for rows already sorted (issue 17): the same joints and
    weights as the sorts give, on random rows with ties, zeros, repeats and sorted rows."""
    from skinmixer.gltf import meshes
    rng = np.random.default_rng(5)
    V, K = 4000, 4
    J = rng.integers(0, 6, (V, K))
    W = rng.choice([0.0, 0.25, 0.5, 0.125, 0.3], size=(V, K))
    W[::5, 0] = 0.0                                         # leading zeros, and rows of zeros
    W[::11] = 0.0
    W[::3] = -np.sort(-W[::3], axis=1)                     # a third already in order
    J[::3] = np.where(W[::3] > 0, np.arange(K) * 7 + rng.integers(0, 7, (len(J[::3]), K)), J[::3])
    assert meshes._in_order(J[::3], W[::3]) and not meshes._in_order(J, W)
    for rows in (slice(None), slice(0, None, 3)):
        fast = meshes._normalize_skin(J[rows], W[rows], "root", lambda *a: None)
        with monkeypatch.context() as m:
            m.setattr(meshes, "_in_order", lambda J, W: False)
            slow = meshes._normalize_skin(J[rows], W[rows], "root", lambda *a: None)
        assert np.array_equal(fast.joints, slow.joints) and np.array_equal(fast.weights, slow.weights)
    assert meshes._in_order(*[np.ascontiguousarray(x) for x in (slow.joints, slow.weights)])
