"""Junction pieces: isosurface, level-set trim, loop pairing, lofting, caps."""

import numpy as np

from skinmixer.field import grid
from skinmixer.junction import fan, isosurface, loft, pair_loops, trim
from skinmixer.topology import border_loops, edge_counts


def _circle(n, z, r=1.0, reverse=False):
    t = 2 * np.pi * np.arange(n) / n
    if reverse:
        t = -t
    return np.stack([r * np.cos(t), r * np.sin(t), np.full(n, z)], axis=1)


def test_isosurface_of_a_sphere_is_closed_and_outward():
    pts, dims, h = grid(-np.ones(3) * 1.5, np.ones(3) * 1.5, 0.1)
    V, F = isosurface(np.linalg.norm(pts, axis=1) - 1.0, pts, dims)
    _, counts = edge_counts(F)
    assert (counts == 2).all()
    vol = np.einsum("ij,ij->i", V[F[:, 0]], np.cross(V[F[:, 1]], V[F[:, 2]])).sum() / 6
    assert abs(vol - 4 / 3 * np.pi) < 0.1


def test_trim_cuts_on_the_level_set():
    pts, dims, h = grid(-np.ones(3) * 1.5, np.ones(3) * 1.5, 0.1)
    V, F = isosurface(np.linalg.norm(pts, axis=1) - 1.0, pts, dims)
    TV, TF = trim(V, F, V[:, 2] - 0.3)
    assert TV[:, 2].min() >= 0.3 - 1e-9
    loops = border_loops(TF)
    assert len(loops) == 1 and np.allclose(TV[loops[0], 2], 0.3)
    _, counts = edge_counts(TF)
    assert counts.max() == 2


def test_loft_closes_two_loops_consistently():
    n, m = 12, 30
    L = np.arange(n)
    C = n + np.arange(m)
    P = np.vstack([_circle(n, 0.0), _circle(m, 1.0, r=0.8, reverse=True)])
    T = loft(L, C, P[L], P[C])
    assert len(T) == n + m
    # Each loop edge is used once, reversed relative to its own loop direction.
    he = {tuple(e) for t in T.tolist() for e in ((t[0], t[1]), (t[1], t[2]), (t[2], t[0]))}
    for loop in (L, C):
        for i in range(len(loop)):
            a, b = int(loop[i]), int(loop[(i + 1) % len(loop)])
            assert (b, a) in he and (a, b) not in he
    _, counts = edge_counts(T)
    assert counts.max() <= 2


def test_pairing_and_fan():
    L = [_circle(10, 0.0), _circle(10, 5.0)]
    C = [_circle(20, 5.2), _circle(20, 0.2)]
    pairs, lone_l, lone_c = pair_loops(L, C, 0.1, 1.0)
    assert sorted(pairs) == [(0, 1), (1, 0)] and not lone_l and not lone_c
    _, lone_l, lone_c = pair_loops(L, C[:1], 0.1, 1.0)
    assert lone_l == [0]
    tri = fan(np.arange(5), 5)
    assert len(tri) == 5 and (tri[:, 2] == 5).all()
