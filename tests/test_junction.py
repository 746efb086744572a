"""Junction pieces: isosurface, level-set trim, loop pairing, lofting, caps."""

import numpy as np

from skinmixer.field import grid
from skinmixer.junction import fan, isosurface, loft, pair_loops, shadow, trim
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


def _sphere(h=0.1):
    pts, dims, _ = grid(-np.ones(3) * 1.5, np.ones(3) * 1.5, h)
    return isosurface(np.linalg.norm(pts, axis=1) - 1.0, pts, dims)


def test_shadow_opens_a_disk_under_a_loop():
    V, F = _sphere()
    loop = _circle(16, 1.15, r=0.3)              # a tube end hovering over the north pole
    patch = shadow(V, F, loop, reach=0.3, margin=0.05)
    assert patch.any()
    centroids = V[F[patch]].mean(axis=1)
    assert (centroids[:, 2] > 0.85).all()          # the near side only, never the south pole
    rest = F[~patch]
    assert len(border_loops(rest)) == 1            # exactly one new hole, as wide as the loop
    r = np.linalg.norm(V[border_loops(rest)[0]][:, :2], axis=1)
    assert 0.2 < r.mean() < 0.45


def test_shadow_refuses_what_it_cannot_open_cleanly():
    V, F = _sphere()
    assert not shadow(V, F, _circle(16, 2.0, r=0.3), reach=0.3, margin=0.05).any()    # out of reach
    # A hole already there under the loop: the new one would merge with it.
    holed = F[~(V[F][:, :, 2] > 0.95).all(axis=1)]
    assert not shadow(V, holed, _circle(16, 1.15, r=0.3), reach=0.3, margin=0.05).any()


def test_loft_never_uses_its_seam_edge_more_than_twice():
    # Two small loops whose least-area strip would walk all of C, then all of L, and use
    # the edge between their first vertices four times (found on a robot arm on cesium_man).
    PL = np.array([[0.0691, 0.6064, -0.0914], [0.0308, 0.6064, -0.0669], [0.0333, 0.5941, -0.0633],
                   [0.0714, 0.5614, -0.0742], [0.0705, 0.5942, -0.0872]])
    PC = np.array([[0.0678, 0.6399, -0.0593], [0.0686, 0.6388, -0.0629], [0.0706, 0.639, -0.0593],
                   [0.0701, 0.6391, -0.0577], [0.0686, 0.6393, -0.057], [0.068, 0.6397, -0.0587]])
    L, C = np.arange(5), 5 + np.arange(6)
    T = loft(L, C, PL, PC)
    _, counts = edge_counts(T)
    assert len(T) == 11 and counts.max() <= 2
