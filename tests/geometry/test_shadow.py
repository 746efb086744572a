"""The disk a loop faces (skinmixer.geometry.shadow)."""

import numpy as np
from shapes import circle, sphere

from skinmixer.geometry.loops import border_loops
from skinmixer.geometry.shadow import shadow


def test_shadow_opens_a_disk_under_a_loop():
    V, F = sphere()
    loop = circle(16, 1.15, r=0.3)              # a tube end hovering over the north pole
    patch = shadow(V, F, loop, reach=0.3, margin=0.05)
    assert patch.any()
    assert (V[F[patch]].mean(axis=1)[:, 2] > 0.85).all()      # the near side only, never the south pole
    rest = F[~patch]
    assert len(border_loops(rest)) == 1            # exactly one new hole, as wide as the loop
    r = np.linalg.norm(V[border_loops(rest)[0]][:, :2], axis=1)
    assert 0.2 < r.mean() < 0.45


def test_shadow_refuses_what_it_cannot_open_cleanly():
    V, F = sphere()
    assert not shadow(V, F, circle(16, 2.0, r=0.3), reach=0.3, margin=0.05).any()    # out of reach
    # A hole already there under the loop: the new one would merge with it.
    holed = F[~(V[F][:, :, 2] > 0.95).all(axis=1)]
    assert not shadow(V, holed, circle(16, 1.15, r=0.3), reach=0.3, margin=0.05).any()
