"""Normalization: rotation-free binds and rest = bind, without changing any posed mesh."""

import numpy as np
import pytest

from conftest import ASSET_NAMES, asset
from skinmixer.gltf import read
from skinmixer.normalize import free_mask, normalize
from skinmixer.skinning import pose
from skinmixer.transforms import decompose_matrix


@pytest.mark.parametrize("name", ASSET_NAMES)
def test_normalization_keeps_every_posed_mesh(name):
    m = read(asset(name))
    n = normalize(m)
    diag = np.linalg.norm(np.ptp(pose(m), axis=0))
    for a, b in zip(m.clips, n.clips):
        for t in np.linspace(a.start, a.end, 5):
            assert np.abs(pose(m, a, t) - pose(n, b, t)).max() / diag < 1e-5, (a.name, t)
    free = free_mask(m)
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
