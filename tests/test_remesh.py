"""The sizing-field remesher and quad pairing."""

import numpy as np

from skinmixer.remesh import pair_quads, remesh
from skinmixer.topology import border_loops, edge_counts


def _disc(n=24, rings=8):
    """A planar disc: fine triangles, boundary ring of n vertices."""
    pts, tris = [[0.0, 0.0, 0.0]], []
    for r in range(1, rings + 1):
        t = 2 * np.pi * (np.arange(n) + 0.5 * (r % 2)) / n
        pts += np.stack([r * np.cos(t), r * np.sin(t), 0 * t], 1).tolist()
    P = np.array(pts) / rings
    for k in range(n):
        tris.append([0, 1 + k, 1 + (k + 1) % n])
    for r in range(1, rings):
        a0, b0 = 1 + (r - 1) * n, 1 + r * n
        for k in range(n):
            a, a1, b, b1 = a0 + k, a0 + (k + 1) % n, b0 + k, b0 + (k + 1) % n
            tris += [[a, b, b1], [a, b1, a1]]
    return P, np.array(tris)


def test_boundary_is_kept_and_sizes_follow_the_target():
    V, F = _disc()
    ring = border_loops(F)[0]
    fixed = np.zeros(len(V), dtype=bool)
    fixed[ring] = True
    target = np.full(len(V), 0.25)
    RV, RF, _, info = remesh(V, F, fixed, target, project=lambda q: q * [1, 1, 0])
    old_ring = V[ring]
    new_ring = RV[border_loops(RF)[0]]
    assert len(new_ring) == len(old_ring)
    assert set(map(tuple, np.round(new_ring, 12))) == set(map(tuple, np.round(old_ring, 12)))
    e, counts = edge_counts(RF)
    assert counts.max() == 2
    inner = ~np.isin(e, border_loops(RF)[0]).any(axis=1)
    lengths = np.linalg.norm(RV[e[inner, 0]] - RV[e[inner, 1]], axis=1)
    assert 0.15 < np.median(lengths) < 0.35
    assert len(RF) < len(F)


def test_pair_quads_pairs_a_triangulated_grid():
    xs = np.arange(5)
    V = np.array([[x, y, 0.0] for y in xs for x in xs])
    F = []
    for y in range(4):
        for x in range(4):
            a = y * 5 + x
            F += [[a, a + 1, a + 6], [a, a + 6, a + 5]]
    pairs = pair_quads(V, np.array(F))
    assert len(pairs) == 16


def test_unfold_smooths_a_fold_over_and_moves_only_free_vertices():
    from skinmixer.remesh import unfold
    # A flat 5x5 grid of quads; the centre vertex is pulled through, past its neighbours,
    # so that its faces fold back over the others.
    g = np.stack(np.meshgrid(np.arange(5.0), np.arange(5.0), indexing="ij"), axis=-1).reshape(-1, 2)
    V = np.column_stack([g, np.zeros(len(g))])
    F = []
    for i in range(4):
        for j in range(4):
            a, b, c, d = i * 5 + j, (i + 1) * 5 + j, (i + 1) * 5 + j + 1, i * 5 + j + 1
            F += [[a, b, c], [a, c, d]]
    F = np.array(F)
    V[12] = [3.6, 2.0, 0.3]                   # beyond its neighbour at (3, 2): folded faces
    free = np.zeros(len(V), dtype=bool)
    free[12] = True

    def worst(P):
        n = np.cross(P[F[:, 1]] - P[F[:, 0]], P[F[:, 2]] - P[F[:, 0]])
        n /= np.linalg.norm(n, axis=1, keepdims=True)
        return np.degrees(np.arccos(np.clip(n @ n.T, -1, 1))).max()

    assert worst(V) > 120
    out = unfold(V, F, free)
    assert worst(out) < 120
    assert np.array_equal(out[~free], V[~free])


def test_unfold_mirrors_a_seam_face_folded_back_over_the_preserved_one():
    from skinmixer.remesh import unfold
    V = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0.2, 0.2, 0.01]], dtype=float)
    F = np.array([[0, 1, 2], [2, 1, 3]])           # the junction face lies folded over the first
    free = np.array([False, False, False, True])

    def dihedral(P):
        n = np.cross(P[F[:, 1]] - P[F[:, 0]], P[F[:, 2]] - P[F[:, 0]])
        n /= np.linalg.norm(n, axis=1, keepdims=True)
        return np.degrees(np.arccos(np.clip(n[0] @ n[1], -1, 1)))

    assert dihedral(V) > 170
    out = unfold(V, F, free)
    assert dihedral(out) < 30 and np.array_equal(out[:3], V[:3])
