"""Border loops, simple loops and loop pairing (skinmixer.geometry.loops)."""

import numpy as np
from shapes import circle, quad_grid, sphere, two_quads_with_uv_seam

from skinmixer.geometry.edges import weld_by_position
from skinmixer.geometry.loops import border_loops, count_border_loops, pair_loops, simple_loops


def test_simple_loops_split_a_figure_of_eight():
    loops = simple_loops(np.array([1, 2, 3, 4, 2, 5, 6]))
    assert [x.tolist() for x in loops] == [[2, 3, 4], [1, 2, 5, 6]]
    assert [x.tolist() for x in simple_loops(np.array([7, 8, 9]))] == [[7, 8, 9]]
    assert simple_loops(np.array([1, 2, 1])) == []          # a back-and-forth spur is no loop


def test_border_loop_of_a_welded_patch_follows_the_winding():
    V, F = two_quads_with_uv_seam()
    loops = border_loops(weld_by_position(V)[F])
    assert len(loops) == 1 and len(loops[0]) == 6
    assert count_border_loops(weld_by_position(V)[F]) == 1
    assert count_border_loops(F) == 2                       # unwelded: two patches


def test_two_holes_touching_at_a_pinch_split_into_simple_loops():
    V, F = quad_grid(4)
    # Remove the two faces of quad (1, 1) and of quad (2, 2): two holes sharing vertex 12.
    drop = {2 * (1 * 4 + 1), 2 * (1 * 4 + 1) + 1, 2 * (2 * 4 + 2), 2 * (2 * 4 + 2) + 1}
    G = F[[i for i in range(len(F)) if i not in drop]]
    loops = [y for x in border_loops(G) for y in simple_loops(x)]
    assert sorted(len(x) for x in loops) == [4, 4, 16]
    assert all(len(np.unique(x)) == len(x) for x in loops)
    assert count_border_loops(G) == 2                       # counting by edge graph merges the pinch


def test_closed_surface_has_no_border():
    V, F = sphere()
    assert border_loops(F) == [] and count_border_loops(F) == 0


def test_pairing_matches_nearest_loops_one_to_one():
    L = [circle(10, 0.0), circle(10, 5.0)]
    C = [circle(20, 5.2), circle(20, 0.2)]
    pairs, lone_l, lone_c = pair_loops(L, C, 0.1, 1.0)
    assert sorted(pairs) == [(0, 1), (1, 0)] and not lone_l and not lone_c
    _, lone_l, lone_c = pair_loops(L, C[:1], 0.1, 1.0)
    assert lone_l == [0] and lone_c == []


def test_loop_area_vector_is_the_normal_times_twice_the_area():
    from skinmixer.geometry.loops import loop_area_vector
    square = np.array([[0, 0, 0], [2, 0, 0], [2, 2, 0], [0, 2, 0]], float)
    assert np.allclose(loop_area_vector(square), [0, 0, 8])
    assert np.allclose(loop_area_vector(square[::-1]), [0, 0, -8])


def test_loops_of_very_different_widths_do_not_pair():
    big = circle(24, 0.0, r=5.0)
    pin = circle(6, 0.2, r=0.3)
    pairs, lone_l, lone_c = pair_loops([big], [pin], 0.2, 10.0)
    assert pairs == [(0, 0)]                                   # without a ratio the pinhole is nearest
    pairs, lone_l, lone_c = pair_loops([big], [pin, circle(24, 0.5, r=4.5)], 0.2, 10.0, max_ratio=4.0)
    assert pairs == [(0, 1)] and lone_c == [0]


def test_border_loops_look_twins_up_in_blocks_with_the_same_loops(monkeypatch):
    """The twin lookup runs over blocks of half-edges (memory on dense meshes): the same
    loops, in the same order, as in one block."""
    from skinmixer.geometry import loops as L
    V, F = quad_grid(6)
    G = np.delete(F, [14, 15, 40, 41, 60], axis=0)
    whole = border_loops(G)
    monkeypatch.setattr(L, "_BLOCK", 7)
    assert [x.tolist() for x in border_loops(G)] == [x.tolist() for x in whole] and len(whole) >= 2
