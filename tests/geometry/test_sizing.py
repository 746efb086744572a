"""The border sizing field (skinmixer.geometry.sizing)."""

import numpy as np
from shapes import circle

from skinmixer.geometry.loft import loft
from skinmixer.geometry.sizing import border_edge_lengths, border_sizing


def test_sizing_grades_from_a_fine_loop_to_a_coarse_one():
    fine, coarse = circle(64, 0.0), circle(8, 1.0, reverse=True)
    V = np.vstack([fine, coarse])
    F = loft(np.arange(64), 64 + np.arange(8), fine, coarse)
    _, verts, lengths = border_edge_lengths(V, F)
    assert len(verts) == 72 and np.allclose(lengths[:64], 2 * np.sin(np.pi / 64))
    f = border_sizing(V, F, default=1.0, floor=0.01, softening=0.01)
    near_fine, middle, near_coarse = f(np.array([[1.0, 0, 0.02], [1.0, 0, 0.5], [1.0, 0, 0.98]]))
    assert abs(near_fine - lengths[0]) < 0.01 and abs(near_coarse - lengths[-1]) < 0.05
    assert near_fine < middle < near_coarse
    assert (border_sizing(V, F[:0], default=0.3, floor=0.01, softening=0.01)(V) == 0.3).all()
