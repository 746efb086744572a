"""Face and vertex normals (skinmixer.geometry.normals)."""

import numpy as np
from shapes import sphere

from skinmixer.geometry.normals import face_areas_normals, face_normals, vertex_normals


def test_normals_of_a_sphere_point_outwards_and_are_unit():
    V, F = sphere()
    fn = face_normals(V, F)
    assert np.allclose(np.linalg.norm(fn, axis=1), 1)
    assert ((fn * V[F].mean(axis=1)).sum(axis=1) > 0.9).all()
    vn = vertex_normals(V, F)
    assert np.allclose(np.linalg.norm(vn, axis=1), 1)
    assert (np.einsum("ij,ij->i", vn, V / np.linalg.norm(V, axis=1, keepdims=True)) > 0.99).all()


def test_area_normals_and_degenerate_faces():
    V = np.array([[0, 0, 0], [2, 0, 0], [0, 1, 0], [4, 0, 0]], float)
    F = np.array([[0, 1, 2], [0, 1, 3]])                     # the second face has no area
    assert np.allclose(face_areas_normals(V, F)[0], [0, 0, 2])
    fn = face_normals(V, F)
    assert np.allclose(fn[0], [0, 0, 1]) and np.allclose(fn[1], 0)
    assert np.allclose(vertex_normals(V, F)[3], 0)           # only on the degenerate face


def test_scatter_add_is_add_at_to_the_bit():
    """Sums by index as np.add.at into zeros gives them, in the same order."""
    from skinmixer.geometry.normals import scatter_add
    rng = np.random.default_rng(9)
    idx, v = rng.integers(0, 50, 4000), rng.normal(size=(4000, 3))
    ref = np.zeros((60, 3))
    np.add.at(ref, idx, v)
    assert np.array_equal(scatter_add(idx, v, 60), ref)
    assert scatter_add(np.zeros(0, dtype=np.int64), np.zeros((0, 3)), 4).shape == (4, 3)
