"""The seam band (skinmixer.metrics.band): the junction stays near the cut, everything of the
kept sides beyond it is verbatim, on every real mix; and the metric itself on a synthetic case."""

import numpy as np
import pytest

from conftest import mixed_still
from real_mixes import HARD_MIXES, REAL_MIXES, SURFACE_MIXES
from skinmixer.metrics.band import Cut

BAND_MIXES = sorted({**REAL_MIXES, **SURFACE_MIXES})


def test_edges_away_takes_the_cut_point_whose_band_holds_the_point():
    # A fine cut (edges 0.1) at x = 0 and a coarse one (edges 1) at x = 3: the point x = 1.5
    # is 15 fine edges from the first but 1.5 coarse edges from the second.
    cut = Cut(np.array([[0.0, 0, 0], [3.0, 0, 0]]), np.array([0.1, 1.0]), [])
    r, length = cut.edges_away(np.array([[1.5, 0, 0], [0.05, 0, 0]]))
    assert np.allclose(r, [1.5, 0.5]) and np.allclose(length, [1.0, 0.1])


def test_edges_away_in_blocks_is_edges_away_at_once(monkeypatch):
    from skinmixer.metrics import band
    rng = np.random.default_rng(5)
    cut = Cut(rng.normal(size=(200, 3)), rng.uniform(0.05, 0.2, 200), [])
    Q = rng.normal(size=(1000, 3))
    once = cut.edges_away(Q)
    monkeypatch.setattr(band, "BLOCK", 37)
    blocks = Cut(cut.points, cut.scale, []).edges_away(Q)
    assert all(np.array_equal(a, b) for a, b in zip(once, blocks))
    assert np.array_equal(cut.farther_than(Q, 3.0), once[0] > 3.0)


@pytest.mark.slow
@pytest.mark.parametrize("name", BAND_MIXES)
def test_junction_is_a_band_around_the_cut(name):
    """Junction vertices on an input's surface lie within junction_width + 1 local edge
    lengths of the cut (p95; the farthest within half an edge more, where the seam follows
    face borders); every kept face beyond is in the output verbatim."""
    m = mixed_still(name).report["mesh"]
    w = m["junction_width"]
    assert m["junction_band_edges"]["p95"] <= w + 1, m["junction_band_edges"]
    assert m["junction_band_edges"]["max"] <= w + 1.5, m["junction_band_edges"]
    assert m["kept_far_faces"] > 0 and m["kept_far_verbatim"] == m["kept_far_faces"]


@pytest.mark.slow
@pytest.mark.parametrize("name", sorted(HARD_MIXES))
def test_hard_mixes_keep_every_far_face(name):
    m = mixed_still(name).report["mesh"]
    assert m["kept_far_verbatim"] == m["kept_far_faces"]
