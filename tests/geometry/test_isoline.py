"""Level sets of a vertex scalar and the distance to them along the mesh (skinmixer.geometry.isoline)."""

import numpy as np
from shapes import quad_grid

from skinmixer.geometry.isoline import isoline_distance, isoline_points, vertex_edge_length


def test_isoline_points_lie_on_the_level():
    V, F = quad_grid(6)
    f = V[:, 0] / 6.0                      # 0 at x = 0, 1 at x = 6: the 1/2 line is x = 3
    f[V[:, 0] == 3] = 0.4                  # off the grid lines, so every crossing is inside an edge
    pts = isoline_points(V, F, f, 0.5)
    assert len(pts) > 0 and np.all((pts[:, 0] > 3) & (pts[:, 0] < 4))
    # A vertex exactly at the level is a point of the line itself.
    g = V[:, 0] / 6.0
    assert np.isclose(isoline_points(V, F, g, 0.5)[:, 0], 3.0).all()


def test_distance_along_the_mesh_and_where_it_enters():
    V, F = quad_grid(8)
    f = (V[:, 0] - 0.5) / 8.0 + 0.5        # the 1/2 line crosses x = 0.5
    d, entry = isoline_distance(V, F, f, 0.5)
    # Along the grid's x edges the distance is exactly |x - 0.5|; diagonals never shorten it.
    assert np.allclose(d, np.abs(V[:, 0] - 0.5))
    assert set(V[entry, 0].tolist()) <= {0.0, 1.0}    # every path enters at an end of a crossing edge
    near = V[:, 0] <= 1
    assert np.array_equal(entry[near], np.arange(len(V))[near])
    d2, _ = isoline_distance(V, F, f, 0.5, limit=3.0)
    assert np.isinf(d2[V[:, 0] > 3.5]).all() and np.isfinite(d2[V[:, 0] < 3]).all()


def test_no_crossing_is_infinitely_far():
    V, F = quad_grid(3)
    d, entry = isoline_distance(V, F, np.ones(len(V)), 0.5)
    assert np.isinf(d).all() and np.array_equal(entry, np.arange(len(V)))


def test_vertex_edge_length_is_the_mean_of_its_edges():
    V, F = quad_grid(2)
    el = vertex_edge_length(V, F)
    # The corner (0, 0) has edges 1 (x), 1 (y) and sqrt(2) (the diagonal of its quad).
    assert np.isclose(el[0], (2 + np.sqrt(2)) / 3)
    assert vertex_edge_length(np.vstack([V, [[9, 9, 9]]]), F)[-1] == 0.0
