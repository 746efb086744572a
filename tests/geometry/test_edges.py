"""Edges, edge counts, welding, the faces across an edge (skinmixer.geometry.edges)."""

import numpy as np
from shapes import quad_grid, sphere, two_quads_with_uv_seam

from skinmixer.geometry.edges import edge_counts, edge_faces, edge_keys, face_edges, face_pairs, mean_edge_length, weld_by_position


def test_face_edges_in_face_order_and_sorted():
    F = np.array([[2, 0, 1]])
    assert face_edges(F).tolist() == [[2, 0], [0, 1], [1, 2]]
    assert face_edges(F, sort=True).tolist() == [[0, 2], [0, 1], [1, 2]]


def test_edge_counts_of_a_closed_surface_are_two():
    V, F = sphere()
    edges, counts = edge_counts(F)
    assert (counts == 2).all() and len(edges) == 3 * len(F) // 2


def test_weld_merges_uv_seam_copies_only():
    V, F = two_quads_with_uv_seam()
    canon = weld_by_position(V)
    assert canon[4] == canon[1] == 1 and canon[7] == canon[2] == 2
    assert len(np.unique(canon)) == 6


def test_face_pairs_see_across_a_uv_seam():
    V, F = two_quads_with_uv_seam()
    fa, fb = face_pairs(V, F)
    pairs = {tuple(sorted(p)) for p in zip(fa.tolist(), fb.tolist())}
    assert pairs == {(0, 1), (2, 3), (0, 3)}            # the seam edge 1-2 joins faces 0 and 3


def test_edge_faces_lists_both_faces_of_interior_edges():
    V, F = quad_grid(2)
    ef = edge_faces(F)
    assert all(a < b for a, b in ef)
    assert sorted(len(fs) for fs in ef.values()).count(2) == len(edge_counts(F)[0]) - 8


def test_mean_edge_length_of_unit_quads():
    V, F = quad_grid(3)
    assert mean_edge_length(V, F) == np.mean([1, 1, np.sqrt(2)])
    assert mean_edge_length(V, F[:0]) == 0.0


def test_weld_is_remembered_by_content_and_never_shared():
    """A second weld of the same positions comes from memory, as a copy the caller may
    change; other positions (even the same array changed in place) are welded anew."""
    V, F = two_quads_with_uv_seam()
    a = weld_by_position(V)
    a[:] = -7
    b = weld_by_position(V.copy())
    assert (b >= 0).all() and np.array_equal(b, weld_by_position(V))
    assert b[3] == 3
    V[3] = V[0]                                   # the same array, changed in place
    assert weld_by_position(V)[3] == 0


def test_edge_keys_sort_and_compare_as_the_sorted_pairs():
    """One int64 key per face edge, min * n + max, in face_edges' order."""
    F = np.random.default_rng(2).integers(0, 40, (200, 3))
    e = face_edges(F, sort=True)
    assert np.array_equal(edge_keys(F), e[:, 0] * (F.max() + 1) + e[:, 1])
    assert np.array_equal(edge_keys(F, 1000), e[:, 0] * 1000 + e[:, 1])
    keys, counts = np.unique(edge_keys(F, 1000), return_counts=True)
    pairs, c = edge_counts(F)
    assert np.array_equal(pairs, np.stack([keys // 1000, keys % 1000], axis=1)) and np.array_equal(c, counts)


def test_weld_by_hashed_rows_equals_the_sorted_rows_and_survives_collisions(monkeypatch):
    """Positions are grouped by a hash of their bits; each vertex gets the first index of
    its position, as sorting the rows themselves gives, even when every hash collides."""
    from skinmixer.geometry import edges as E

    def by_rows(V):
        rows = V.view(np.dtype((np.void, 24))).ravel()
        _, first, inverse = np.unique(rows, return_index=True, return_inverse=True)
        return first[inverse]
    rng = np.random.default_rng(4)
    base = rng.normal(size=(300, 3))
    V = base[rng.integers(0, 300, 1000)] + 0.0
    assert np.array_equal(E._first_of_equal_rows(V), by_rows(V))
    monkeypatch.setattr(E, "_row_hash", lambda bits: np.zeros(len(bits), dtype=np.uint64))
    assert np.array_equal(E._first_of_equal_rows(V), by_rows(V))
    assert E._first_of_equal_rows(np.zeros((0, 3))).shape == (0,)
