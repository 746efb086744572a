"""Quaternion / TRS math: round trips and known values."""

import numpy as np

from skinmixer.transforms import (decompose_matrix, invert_affine, matrix_to_quat, quat_mul, quat_normalize,
                                  quat_to_matrix, slerp, trs_to_matrix)

rng = np.random.default_rng(0)


def _quats(n):
    return quat_normalize(rng.normal(size=(n, 4)))


def test_matrix_quat_round_trip():
    q = _quats(500)
    back = matrix_to_quat(quat_to_matrix(q))
    assert np.allclose(np.abs(np.sum(back * q, axis=1)), 1.0)
    assert (back[:, 3] >= 0).all()


def test_quat_mul_matches_matrix_product():
    a, b = _quats(100), _quats(100)
    assert np.allclose(quat_to_matrix(quat_mul(a, b)), quat_to_matrix(a) @ quat_to_matrix(b))


def test_trs_decompose_round_trip():
    t, r, s = rng.normal(size=(50, 3)), _quats(50), rng.uniform(0.1, 3, size=(50, 3))
    s[:5, 0] *= -1     # mirrored
    m = trs_to_matrix(t, r, s)
    t2, r2, s2, ok = decompose_matrix(m)
    assert ok.all()
    assert np.allclose(trs_to_matrix(t2, r2, s2), m)


def test_decompose_rejects_shear():
    m = np.eye(4)
    m[0, 1] = 0.5
    assert not decompose_matrix(m)[3]


def test_slerp_endpoints_and_midpoint():
    a, b = _quats(20), _quats(20)
    assert np.allclose(np.abs(np.sum(slerp(a, b, np.zeros(20)) * a, 1)), 1)
    assert np.allclose(np.abs(np.sum(slerp(a, b, np.ones(20)) * b, 1)), 1)
    z = np.array([0.0, 0, 0, 1])
    q90 = np.array([0, 0, np.sin(np.pi / 4), np.cos(np.pi / 4)])
    mid = slerp(z, q90, np.array(0.5))
    assert np.allclose(mid, [0, 0, np.sin(np.pi / 8), np.cos(np.pi / 8)])
    # Shortest path: -q90 is the same rotation.
    assert np.allclose(np.abs(slerp(z, -q90, np.array(0.5)) @ mid), 1)


def test_invert_affine():
    m = trs_to_matrix(rng.normal(size=(10, 3)), _quats(10), rng.uniform(0.5, 2, (10, 3)))
    assert np.allclose(invert_affine(m) @ m, np.eye(4))
