"""Mesh connectivity helpers: welding, components, border loops."""

import numpy as np

from skinmixer.topology import border_loops, contact_bodies, face_components, simple_loops, weld_by_position


def test_simple_loops_split_a_figure_of_eight():
    loops = simple_loops(np.array([1, 2, 3, 4, 2, 5, 6]))
    assert [x.tolist() for x in loops] == [[2, 3, 4], [1, 2, 5, 6]]
    assert [x.tolist() for x in simple_loops(np.array([7, 8, 9]))] == [[7, 8, 9]]
    assert simple_loops(np.array([1, 2, 1])) == []          # a back-and-forth spur is no loop


def test_welding_components_and_loops_of_two_quads_with_a_uv_seam():
    # Two quads side by side; the shared edge's vertices are duplicated (a UV seam).
    V = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [1, 0, 0], [2, 0, 0], [2, 1, 0], [1, 1, 0]], float)
    F = np.array([[0, 1, 2], [0, 2, 3], [4, 5, 6], [4, 6, 7]])
    canon = weld_by_position(V)
    assert canon[4] == canon[1] and canon[7] == canon[2]
    assert face_components(F, len(V)).max() == 1                  # unwelded: two pieces
    assert face_components(canon[F], len(V)).max() == 0            # welded: one
    loops = border_loops(canon[F])
    assert len(loops) == 1 and len(loops[0]) == 6


def test_contact_bodies_merge_pieces_that_touch_only():
    from skinmixer.field import grid
    from skinmixer.junction import isosurface
    pts, dims, _ = grid(-np.ones(3) * 1.2, np.ones(3) * 1.2, 0.1)
    V, F = isosurface(np.linalg.norm(pts, axis=1) - 1.0, pts, dims)
    for gap, expected in ((0.01, 1), (0.5, 2)):                # two unit spheres, 2 + gap apart
        V2 = np.vstack([V, V + [2.0 + gap, 0, 0]])
        F2 = np.vstack([F, F + len(V)])
        body = contact_bodies(V2, F2, tol=0.1)
        assert len(np.unique(body)) == expected and len(np.unique(face_components(F2, len(V2)))) == 2
