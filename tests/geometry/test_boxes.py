"""Boxes of used vertices and faces reaching a box (skinmixer.geometry.boxes)."""

import numpy as np

from skinmixer.geometry.boxes import faces_reaching, used_box


def test_used_box_is_the_box_of_the_corners():
    rng = np.random.default_rng(3)
    V = rng.normal(size=(50, 3))
    T = rng.integers(0, 20, size=(12, 3))
    lo, hi = used_box(V, T)
    assert np.array_equal(lo, V[T].reshape(-1, 3).min(axis=0)) and np.array_equal(hi, V[T].reshape(-1, 3).max(axis=0))


def test_faces_reaching_is_the_box_overlap_of_each_face():
    rng = np.random.default_rng(4)
    V = rng.uniform(-2, 2, size=(400, 3))
    T = rng.integers(0, len(V), size=(3000, 3))
    lo, hi = np.array([-0.5, -1.0, 0.0]), np.array([0.5, 0.2, 1.5])
    c = V[T]
    want = ((c.max(axis=1) >= lo) & (c.min(axis=1) <= hi)).all(axis=1)
    got = faces_reaching(V, T, lo, hi)
    assert np.array_equal(got, want) and 0 < got.sum() < len(T)
    # A face on a side of the box (a corner exactly on it) reaches it.
    V2 = np.array([[0.5, 0, 0.5], [2, 0, 0.5], [2, 0.1, 0.5]])
    assert faces_reaching(V2, np.array([[0, 1, 2]]), lo, hi).all()
