"""Least-area strips between two loops, fan caps (skinmixer.geometry.loft)."""

import numpy as np
from shapes import circle

from skinmixer.geometry.edges import edge_counts
from skinmixer.geometry.loft import fan, loft


def test_loft_closes_two_loops_consistently():
    n, m = 12, 30
    L = np.arange(n)
    C = n + np.arange(m)
    P = np.vstack([circle(n, 0.0), circle(m, 1.0, r=0.8, reverse=True)])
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


def test_loft_never_uses_its_seam_edge_more_than_twice():
    # Two small loops whose least-area strip would walk all of C, then all of L, and use
    # the edge between their first vertices four times (found on a robot arm on cesium_man).
    PL = np.array([[0.0691, 0.6064, -0.0914], [0.0308, 0.6064, -0.0669], [0.0333, 0.5941, -0.0633],
                   [0.0714, 0.5614, -0.0742], [0.0705, 0.5942, -0.0872]])
    PC = np.array([[0.0678, 0.6399, -0.0593], [0.0686, 0.6388, -0.0629], [0.0706, 0.639, -0.0593],
                   [0.0701, 0.6391, -0.0577], [0.0686, 0.6393, -0.057], [0.068, 0.6397, -0.0587]])
    T = loft(np.arange(5), 5 + np.arange(6), PL, PC)
    _, counts = edge_counts(T)
    assert len(T) == 11 and counts.max() <= 2


def test_fan_caps_a_loop_around_one_vertex():
    tri = fan(np.arange(5), 5)
    assert len(tri) == 5 and (tri[:, 2] == 5).all()
    _, counts = edge_counts(tri)
    assert counts.max() == 2
