"""CPU skinning: LBS / DQS agreement, rest pose, clip sampling."""

import numpy as np
import pytest

from conftest import asset
from skinmixer.gltf import read
from skinmixer.keyframes import sample_track
from skinmixer.model import Skin, Track
from skinmixer.skinning import dqs, global_transforms, lbs, lbs_many, local_poses, pose, poses, skinning_matrices
from skinmixer.transforms import trs_to_matrix


@pytest.mark.parametrize("name", ["beetle_bot", "cesium_man", "fox", "mannequiny", "robot_expressive"])
def test_lbs_equals_dqs_for_single_influence(name):
    m = read(asset(name))
    single = m.skin.weights[:, 0] > 1 - 1e-12
    assert single.any()
    diag = np.linalg.norm(np.ptp(pose(m), axis=0))
    for clip in m.clips[:3]:
        for t in np.linspace(clip.start, clip.end, 4):
            a, b = pose(m, clip, t, "lbs"), pose(m, clip, t, "dqs")
            assert np.abs(a[single] - b[single]).max() / diag < 1e-9
            assert np.isfinite(a).all() and np.isfinite(b).all()


def test_rest_pose_equals_bind_when_rest_is_bind():
    m = read(asset("fox"))        # its rest pose is its bind pose
    diag = np.linalg.norm(np.ptp(m.mesh.positions, axis=0))
    assert np.abs(pose(m) - m.mesh.positions).max() / diag < 1e-6


def test_dqs_keeps_volume_where_lbs_collapses():
    """Two bones, the second twisted 180 degrees: LBS collapses the midpoint, DQS does not."""
    p = np.array([[1.0, 0.5, 0.0]])
    skin = Skin(np.array([[0, 1]]), np.array([[0.5, 0.5]]))
    M = np.stack([np.eye(4), trs_to_matrix([0, 0, 0], [0, np.sin(np.pi / 2 * 0.999), 0, np.cos(np.pi / 2 * 0.999)], [1, 1, 1])])
    assert np.linalg.norm(lbs(p, skin, M)[0, [0, 2]]) < 0.01
    assert np.linalg.norm(dqs(p, skin, M)[0, [0, 2]]) > 0.99


def test_dqs_antipodality_fix():
    """Rotations of 170 and 190 degrees about z come out of their matrices in opposite
    quaternion hemispheres; blended 50/50 they must give 180 degrees, not identity."""
    def rz(deg):
        h = np.radians(deg) / 2
        return trs_to_matrix([0, 0, 0], [0, 0, np.sin(h), np.cos(h)], [1, 1, 1])
    p = np.array([[1.0, 0.0, 0.0]])
    skin = Skin(np.array([[0, 1]]), np.array([[0.5, 0.5]]))
    assert np.allclose(dqs(p, skin, np.stack([rz(170), rz(190)])), [[-1, 0, 0]], atol=1e-9)


def test_sample_track_clamps_and_interpolates():
    tr = Track(0, "translation", np.array([1.0, 2.0]), np.array([[0.0, 0, 0], [2.0, 4, 6]]))
    out = sample_track(tr, [0.0, 1.0, 1.5, 2.0, 9.0])
    assert np.allclose(out, [[0, 0, 0], [0, 0, 0], [1, 2, 3], [2, 4, 6], [2, 4, 6]])
    step = Track(0, "translation", tr.times, tr.values, "STEP")
    assert np.allclose(sample_track(step, [1.99, 2.0]), [[0, 0, 0], [2, 4, 6]])
    # Cubic Hermite with zero tangents: smoothstep between the keys.
    cub = Track(0, "scale", tr.times, np.stack([np.zeros((2, 3)), tr.values, np.zeros((2, 3))], axis=1), "CUBICSPLINE")
    assert np.allclose(sample_track(cub, [1.25]), tr.values[1] * (3 * 0.25 ** 2 - 2 * 0.25 ** 3))


def test_forward_kinematics_matches_naive():
    m = read(asset("mannequiny"))
    T, R, S = local_poses(m.skeleton, m.clips[0], [0.5])
    G = global_transforms(m.skeleton, T, R, S)[0]
    L = trs_to_matrix(T[0], R[0], S[0])
    for j in range(m.skeleton.n_joints):
        naive, k = np.eye(4), j
        while k >= 0:
            naive = L[k] @ naive
            k = m.skeleton.parents[k]
        assert np.allclose(G[j], naive)
    assert skinning_matrices(m.skeleton, G).shape == (m.skeleton.n_joints, 4, 4)


@pytest.mark.parametrize("method", ["lbs", "dqs"])
def test_poses_at_many_times_equal_one_pose_at_a_time(method):
    m = read(asset("cesium_man"))
    clip = m.clips[0]
    times = np.linspace(0, clip.duration, 5)
    verts = np.arange(0, m.mesh.n_vertices, 7)
    many = poses(m, clip, times, method, vertices=verts)
    assert many.shape == (5, len(verts), 3)
    for k, t in enumerate(times):
        assert np.allclose(many[k], pose(m, clip, float(t), method)[verts], atol=1e-12)
    with pytest.raises(ValueError):
        poses(m, clip, times, "bogus")


def test_batched_poses_match_one_pose_at_a_time():
    """lbs_many (one sparse product for every time) agrees with lbs to rounding, a vertex's
    repeated joint included."""
    m = read(asset("fox"))
    clip = m.clips[0]
    times = np.linspace(clip.start, clip.end, 6)
    verts = np.arange(0, m.mesh.n_vertices, 3)
    batched = poses(m, clip, times, vertices=verts, batched=True)
    scale = np.abs(m.mesh.positions).max()
    assert np.abs(batched - poses(m, clip, times, vertices=verts)).max() < 1e-12 * scale
    skin = Skin(np.array([[1, 1, 0, 0]]), np.array([[0.25, 0.25, 0.5, 0.0]]))
    M = np.stack([trs_to_matrix([j, 0, 0], [0, 0, 0, 1], [1, 1, 1]) for j in range(2)])
    p = np.array([[1.0, 2.0, 3.0]])
    assert np.allclose(lbs_many(p, skin, M[None])[0], lbs(p, skin, M), atol=1e-15)


def test_lbs_many_gives_the_same_bits_in_any_batch(monkeypatch):
    """Poses are blended a few at a time (memory on dense meshes): the same numbers as all at once."""
    from skinmixer import skinning
    rng = np.random.default_rng(3)
    V, J, N = 50, 6, 7
    skin = Skin(rng.integers(0, J, (V, 4)), rng.dirichlet(np.ones(4), V))
    M = np.tile(np.eye(4), (N, J, 1, 1))
    M[:, :, :3, :] += rng.normal(scale=0.3, size=(N, J, 3, 4))
    p = rng.normal(size=(V, 3))
    whole = lbs_many(p, skin, M)
    monkeypatch.setattr(skinning, "LBS_BATCH", 2 * V)          # two poses per product
    assert np.array_equal(lbs_many(p, skin, M), whole)


@pytest.mark.parametrize("n", [65, 200, 3000])
def test_long_chains_are_scanned_in_blocks_with_the_same_products(n):
    """A run of single-joint levels longer than CHAIN (a 3,000-joint rig) is multiplied in
    blocks: the same global matrices and quaternions as one product per joint, to rounding,
    with a branch below the chain and one beside it."""
    from skinmixer.skinning import CHAIN, _levels, tree_products
    from skinmixer.transforms import quat_mul, quat_normalize
    rng = np.random.default_rng(n)
    parents = np.concatenate([[-1, 0], np.arange(1, n), [n, 0]]).astype(np.int64)
    J = len(parents)
    assert n <= CHAIN or any(isinstance(i, tuple) for i, _ in _levels(parents.tobytes()))
    q = quat_normalize(rng.normal(size=(3, J, 4)))
    M = trs_to_matrix(rng.normal(size=(3, J, 3)) * 0.01, q, np.ones((3, J, 3)))
    for local, mul, dims in ((q, quat_mul, 1), (M, np.matmul, 2)):
        naive = local.copy()
        for j in range(J):
            if parents[j] >= 0:
                naive[:, j] = mul(naive[:, parents[j]], local[:, j])
        assert np.abs(tree_products(parents, local, mul, dims) - naive).max() < 1e-12


def test_lbs_and_dqs_in_vertex_blocks_give_the_same_bits(monkeypatch):
    """lbs, dqs and deform_mesh run over blocks of vertices (the gather of a dense mesh at
    once was a mix's largest allocation): the same numbers as in one block."""
    from skinmixer import skinning
    from skinmixer.model import Mesh
    rng = np.random.default_rng(5)
    V, J = 70, 5
    skin = Skin(rng.integers(0, J, (V, 4)), rng.dirichlet(np.ones(4), V))
    M = np.tile(np.eye(4), (J, 1, 1))
    M[:, :3, :] += rng.normal(scale=0.3, size=(J, 3, 4))
    p = rng.normal(size=(V, 3))
    mesh = Mesh(p, np.zeros((0, 3), dtype=np.int64), np.zeros(0, dtype=np.int64), rng.normal(size=(V, 3)))
    whole = lbs(p, skin, M), dqs(p, skin, M), skinning.deform_mesh(mesh, skin, M)
    monkeypatch.setattr(skinning, "VERTEX_BLOCK", 16)
    blocks = lbs(p, skin, M), dqs(p, skin, M), skinning.deform_mesh(mesh, skin, M)
    assert np.array_equal(whole[0], blocks[0]) and np.array_equal(whole[1], blocks[1])
    assert np.array_equal(whole[2].positions, blocks[2].positions)
    assert np.array_equal(whole[2].normals, blocks[2].normals)
