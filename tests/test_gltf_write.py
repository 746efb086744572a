"""Writer: read -> write -> read keeps everything, validates, and is byte-deterministic."""

from __future__ import annotations

import numpy as np
import pytest

from conftest import asset, assert_valid
from gltf_builder import simple_skin
from skinmixer.gltf import read, to_glb_bytes, write
from skinmixer.skinning import pose


def _times(clip, n=5):
    return np.linspace(clip.start, clip.end, n)


def test_round_trip_every_asset(tmp_path, any_asset):
    a = read(any_asset)
    out = tmp_path / f"{any_asset.stem}.glb"
    write(a, out)
    b = read(out)
    assert b.skeleton.names == a.skeleton.names
    assert np.array_equal(b.skeleton.parents, a.skeleton.parents)
    assert [c.name for c in b.clips] == [c.name for c in a.clips]
    assert b.mesh.n_vertices == a.mesh.n_vertices and b.mesh.n_faces == a.mesh.n_faces
    assert len(b.mesh.uvs) == len(a.mesh.uvs) and len(b.mesh.colors) == len(a.mesh.colors)
    assert [t.name for t in b.mesh.morph_targets] == [t.name for t in a.mesh.morph_targets]
    assert len(b.materials.materials) == len(a.materials.materials)
    assert [i.data for i in b.materials.images] == [i.data for i in a.materials.images]
    rest = pose(a)
    diag = np.linalg.norm(np.ptp(rest, axis=0))
    capped = a.skin.max_influences <= 4
    for ca, cb in zip(a.clips, b.clips):
        assert len(ca.tracks) == len(cb.tracks)
        for t in _times(ca):
            err = np.abs(pose(a, ca, t) - pose(b, cb, t)).max() / diag
            assert err < 1e-5 or not capped, f"{ca.name} t={t}: {err}"
    assert_valid(out)


def test_write_is_deterministic(tmp_path):
    m = read(asset("mannequiny"))
    assert to_glb_bytes(m) == to_glb_bytes(read(asset("mannequiny")))
    write(m, tmp_path / "a.glb")
    write(m, tmp_path / "b.glb")
    assert (tmp_path / "a.glb").read_bytes() == (tmp_path / "b.glb").read_bytes()


def test_weights_capped_sorted_and_normalized(tmp_path):
    from skinmixer.model import Skin
    src = tmp_path / "s.glb"
    src.write_bytes(simple_skin().glb())
    m = read(src)
    rng = np.random.default_rng(1)
    # Six influences over a 2-joint skeleton is impossible; widen the skeleton by reusing
    # joint indices with distinct weights is not allowed either, so test the cap directly.
    w = rng.random((m.mesh.n_vertices, 6))
    j = np.tile(np.arange(6), (m.mesh.n_vertices, 1)) % 2
    from skinmixer.gltf.writer import _cap_weights
    jj, ww = _cap_weights(j, w)
    assert jj.shape == (m.mesh.n_vertices, 4) and ww.dtype == np.float32
    assert np.all(np.diff(ww, axis=1) <= 0)
    assert np.abs(ww.astype(np.float64).sum(axis=1) - 1).max() <= 4 * 2e-7
    m.skin = Skin(np.tile([0, 1], (m.mesh.n_vertices, 1)), np.tile([0.7, 0.3], (m.mesh.n_vertices, 1)))
    write(m, tmp_path / "o.glb")
    assert_valid(tmp_path / "o.glb")


def test_write_never_leaves_partial_file(tmp_path, monkeypatch):
    m = read(asset("fox"))
    out = tmp_path / "o.glb"
    out.write_bytes(b"old")
    import skinmixer.outputs as w          # the writer's all-or-nothing write

    def boom(*a, **k):
        raise RuntimeError("disk full")
    monkeypatch.setattr(w.os, "replace", boom)
    with pytest.raises(RuntimeError):
        write(m, out)
    assert out.read_bytes() == b"old"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["o.glb"]


def test_multiple_roots_get_a_common_parent(tmp_path):
    from skinmixer.model import Skeleton
    m = read(asset("simple_skin"))
    sk = m.skeleton
    m.skeleton = Skeleton(sk.names, np.array([-1, -1]), sk.translations, sk.rotations, sk.scales, sk.bind_matrices)
    write(m, tmp_path / "r.glb")
    assert_valid(tmp_path / "r.glb")
    back = read(tmp_path / "r.glb")
    assert back.skeleton.n_joints == 2 and list(back.skeleton.parents) == [-1, -1]


def test_independent_parser_reads_our_output(tmp_path):
    """pygltflib (an unrelated parser) sees the structure we meant to write."""
    pygltflib = pytest.importorskip("pygltflib")
    m = read(asset("robot_expressive"))
    write(m, tmp_path / "r.glb")
    g = pygltflib.GLTF2().load_binary(str(tmp_path / "r.glb"))
    assert len(g.skins) == 1 and len(g.skins[0].joints) == m.skeleton.n_joints
    assert [n.name for n in g.nodes[: m.skeleton.n_joints]] == m.skeleton.names
    assert len(g.animations) == len(m.clips)
    assert len(g.meshes[0].primitives) == len(set(m.mesh.face_material.tolist()))
    assert g.meshes[0].extras["targetNames"] == ["Angry", "Surprised", "Sad"]
