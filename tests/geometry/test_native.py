"""skinmixer.geometry.native: every libigl call checks its arrays first (a NaN or an index
out of range is a one-line error, never a crash inside the compiled code)."""

import igl
import numpy as np
import pytest

from skinmixer.errors import SkinmixerError
from skinmixer.geometry import native

V = np.array([[0.0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]])
F = np.array([[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]])


def test_the_checked_calls_return_what_libigl_returns():
    Q = np.array([[0.2, 0.2, 0.2], [2.0, 2, 2]])
    ours, theirs = native.point_mesh_squared_distance(Q, V, F), igl.point_mesh_squared_distance(Q, V, F)
    assert all(np.array_equal(a, b) for a, b in zip(ours, theirs))
    assert np.array_equal(native.fast_winding_number(V, F, Q), igl.fast_winding_number(V, F, Q))
    S = native.signed_distance(Q, V, F, native.SIGNED_DISTANCE_TYPE_FAST_WINDING_NUMBER)[0]
    assert S[0] < 0 < S[1]


@pytest.mark.parametrize("call, msg", [
    (lambda: native.point_mesh_squared_distance(np.array([[np.nan, 0, 0]]), V, F), "query points has NaN"),
    (lambda: native.fast_winding_number(V + np.inf, F, V), "the mesh has NaN or infinite"),
    (lambda: native.point_mesh_squared_distance(V, V, F + 1), "outside the 4 vertices"),
    (lambda: native.fast_winding_number(V, F - 1, V), "outside the 4 vertices"),
    (lambda: native.signed_distance(V, V, F, native.SIGNED_DISTANCE_TYPE_FAST_WINDING_NUMBER,
                                    lower_bound=-np.inf, upper_bound=1.0), "bound is NaN or infinite"),
    (lambda: native.marching_cubes(np.zeros(7), np.zeros((8, 3)), 2, 2, 2, 0.0), "needs as many values"),
], ids=["nan query", "inf mesh", "index past the end", "negative index", "infinite bound", "grid size"])
def test_bad_arrays_are_refused_before_libigl(call, msg):
    with pytest.raises(SkinmixerError, match=msg):
        call()


def test_nothing_else_calls_libigl():
    from conftest import ROOT
    users = sorted(p.relative_to(ROOT).as_posix() for p in (ROOT / "skinmixer").rglob("*.py")
                   if "import igl" in p.read_text())
    assert users == ["skinmixer/geometry/native.py"]


def test_a_winding_tree_gives_the_winding_numbers_of_one_call():
    """The hierarchy built once answers as fast_winding_number does, to the bit."""
    Q = np.random.default_rng(2).normal(size=(300, 3))
    query = native.winding_tree(V, F)
    assert np.array_equal(query(Q), native.fast_winding_number(V, F, Q))
    assert np.array_equal(query(Q[:7]), native.fast_winding_number(V, F, Q[:7]))
