"""Cutting along a level set, keeping components near anchors (skinmixer.geometry.trim)."""

import numpy as np
from shapes import sphere

from skinmixer.geometry.edges import edge_counts
from skinmixer.geometry.loops import border_loops
from skinmixer.geometry.trim import keep_near, trim


def test_trim_cuts_on_the_level_set():
    V, F = sphere()
    TV, TF = trim(V, F, V[:, 2] - 0.3)
    assert TV[:, 2].min() >= 0.3 - 1e-9
    loops = border_loops(TF)
    assert len(loops) == 1 and np.allclose(TV[loops[0], 2], 0.3)
    _, counts = edge_counts(TF)
    assert counts.max() == 2


def test_keep_near_keeps_the_pieces_whose_border_reaches_the_anchors():
    V, F = sphere()
    cap = trim(V, F, V[:, 2] - 0.5)
    V2 = np.vstack([cap[0], cap[0] + [5.0, 0, 0]])
    F2 = np.vstack([cap[1], cap[1] + len(cap[0])])
    KV, KF = keep_near(V2, F2, np.array([[0.0, 0, 0.5]]), 1.0)
    assert len(KF) == len(cap[1]) and KV[:, 0].max() < 2
    assert len(keep_near(V2, F2, np.zeros((0, 3)), 1.0)[1]) == 0
