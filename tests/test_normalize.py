"""Normalization: rotation-free binds and rest = bind, without changing any posed mesh."""

import numpy as np
import pytest

from conftest import ASSET_NAMES, asset
from skinmixer.gltf import read
from skinmixer.normalize import bake_rest_offset, free_mask, normalize
from skinmixer.skinning import pose
from skinmixer.transforms import decompose_matrix


def _rest_agrees(m) -> np.ndarray:
    """(V,) vertices whose influencing joints all map bind to rest by the same matrix."""
    from skinmixer.skinning import global_transforms, local_poses
    from skinmixer.transforms import invert_affine
    T, R, S = local_poses(m.skeleton, None, [0.0])
    X = global_transforms(m.skeleton, T, R, S)[0] @ invert_affine(m.skeleton.bind_matrices)
    Xv = X[m.skin.joints]                                   # (V, K, 4, 4)
    used = m.skin.weights > 0
    dev = np.abs(Xv - Xv[:, :1]).max(axis=(2, 3)) / np.abs(X).max()
    return ~((dev > 1e-6) & used).any(axis=1)


@pytest.mark.parametrize("name", ASSET_NAMES)
def test_normalization_keeps_every_posed_mesh(name):
    m = read(asset(name))
    n = normalize(m)
    diag = np.linalg.norm(np.ptp(pose(m), axis=0))
    # robot_expressive is re-bound at its rest pose (its bind space is 1/70 of its size):
    # exact where a vertex's joints agree on rest vs bind (every rigid piece), within 1 % of
    # the height elsewhere (its finger blends).
    exact = _rest_agrees(m) if name == "robot_expressive" else np.ones(m.mesh.n_vertices, dtype=bool)
    for a, b in zip(m.clips, n.clips):
        for t in np.linspace(a.start, a.end, 5):
            err = np.abs(pose(m, a, t) - pose(n, b, t)).max(axis=1) / diag
            assert err[exact].max() < 1e-5, (a.name, t)
            assert err.max() < 1e-2, (a.name, t)
    assert exact.mean() > 0.8
    free = free_mask(bake_rest_offset(m))                        # the binds rotation_free starts from
    _, r, s, _ = decompose_matrix(n.skeleton.bind_matrices)
    assert np.allclose(np.abs(r[free, 3]), 1.0, atol=1e-9)       # pure translations where exact
    assert np.allclose(s[free], 1.0, atol=1e-9)
    assert free.mean() >= 0.5


@pytest.mark.parametrize("name", ["cesium_man", "fox", "rigged_figure", "beetle_bot"])
def test_rest_becomes_bind(name):
    """COLLADA's Z-up mesh space is baked: bind space is the displayed, Y-up space."""
    n = normalize(read(asset(name)))
    diag = np.linalg.norm(np.ptp(n.mesh.positions, axis=0))
    assert np.abs(pose(n) - n.mesh.positions).max() / diag < 1e-6
    assert np.allclose(np.abs(n.skeleton.rotations[:, 3]), 1.0, atol=1e-6)   # identity rest rotations


def test_scale_and_squash_and_stretch():
    m = read(asset("mannequiny"))                 # its legs have real squash-and-stretch keys
    free = free_mask(m)
    assert not free[m.skeleton.index("thigh.l")] and free[m.skeleton.index("spine_01")]
    n = normalize(m, 0.5)
    assert np.allclose(pose(n), pose(normalize(m)) * 0.5, atol=1e-9)
    c = m.clips[0]
    assert np.allclose(pose(n, n.clips[0], 0.5), pose(m, c, 0.5) * 0.5, atol=1e-5)


def test_a_bind_space_of_the_wrong_size_is_rebound_at_rest():
    m = read(asset("robot_expressive"))
    rest = np.linalg.norm(np.ptp(pose(m), axis=0))
    assert np.linalg.norm(np.ptp(m.mesh.positions, axis=0)) < 0.05 * rest    # its bind space: 1/70
    n = normalize(m)
    assert abs(np.linalg.norm(np.ptp(n.mesh.positions, axis=0)) / rest - 1) < 1e-6
    assert np.abs(pose(n) - n.mesh.positions).max() / rest < 1e-6          # rest = bind now
