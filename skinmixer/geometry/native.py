"""The libigl calls of the package, each behind a check of its inputs.

libigl's compiled routines trust their arrays: a NaN or infinite coordinate, an index past
the vertex count or a negative one reads out of bounds or loops (a recipe scale of 1e300 once
gave SIGSEGV inside ``fast_winding_number``). Every call in skinmixer goes through here, so a
bad array is a one-line error naming the routine, never a crash. The functions keep
libigl's signatures and return values.
"""

from __future__ import annotations

import igl
import numpy as np

from ..errors import SkinmixerError


def _points(name: str, what: str, a) -> np.ndarray:
    a = np.ascontiguousarray(a, dtype=np.float64)
    if a.size and not np.isfinite(a).all():
        raise SkinmixerError(f"{name}: {what} has NaN or infinite values (an overflowing transform or scale?)")
    return a


def _faces(name: str, F, n_vertices: int) -> np.ndarray:
    F = np.ascontiguousarray(F, dtype=np.int64)
    if F.size and (F.min() < 0 or F.max() >= n_vertices):
        raise SkinmixerError(f"{name}: a face index is outside the {n_vertices} vertices")
    return F


def point_mesh_squared_distance(P, V, F):
    """igl.point_mesh_squared_distance(P (n, 3), V (m, 3), F (k, 3)) -> d2, face, closest."""
    n = "point_mesh_squared_distance"
    V = _points(n, "the mesh", V)
    return igl.point_mesh_squared_distance(_points(n, "the query points", P), V, _faces(n, F, len(V)))


def distance_tree(V, F):
    """An igl.AABB over V (m, 3), F (k, 3), built once: the returned f(P (n, 3)) -> d2, face,
    closest is :func:`point_mesh_squared_distance` against that mesh (the same results)
    without rebuilding the tree at every query (the remesher projects onto one shape 15
    times)."""
    V, F, tree = _built("AABB", igl.AABB, V, F)

    def query(P):
        return tree.squared_distance(V, F, _points("AABB", "the query points", P))
    return query


def winding_tree(V, F):
    """libigl's fast winding number hierarchy over V (m, 3), F (k, 3), built once: the
    returned f(Q (n, 3)) -> (n,) is :func:`fast_winding_number` against that mesh (the same
    numbers) without building the hierarchy again at every query."""
    _, _, tree = _built("FastWindingNumberBVH", igl.FastWindingNumberBVH, V, F)

    def query(Q):
        return tree.winding_number(_points("FastWindingNumberBVH", "the query points", Q))
    return query


def _built(name: str, cls, V, F):
    """The checked mesh arrays and a libigl hierarchy ``cls`` built over them once."""
    V = _points(name, "the mesh", V)
    F = _faces(name, F, len(V))
    tree = cls()
    tree.init(V, F)
    return V, F, tree


def fast_winding_number(V, F, Q):
    """igl.fast_winding_number(V (m, 3), F (k, 3), Q (n, 3)) -> (n,) winding numbers."""
    n = "fast_winding_number"
    V = _points(n, "the mesh", V)
    return igl.fast_winding_number(V, _faces(n, F, len(V)), _points(n, "the query points", Q))


def inside(V, F, Q) -> np.ndarray:
    """(n,) bool: points Q (n, 3) inside the mesh V (m, 3), F (k, 3), winding number > 1/2
    (:func:`fast_winding_number`). Points outside the box of the faces' corners are outside
    without asking: a closed surface's winding number is 0 there (and an open one's below
    1/2 where it does not overlap itself), and the box of a posed part is often a small
    share of the points tested against it (one fortieth in the burial cost)."""
    n = "fast_winding_number"
    V = _points(n, "the mesh", V)
    F = _faces(n, F, len(V))
    Q = _points(n, "the query points", Q)
    out = np.zeros(len(Q), dtype=bool)
    if not len(F) or not len(Q):
        return out
    corners = V[F.ravel()]
    near = np.nonzero(((Q >= corners.min(axis=0)) & (Q <= corners.max(axis=0))).all(axis=1))[0]
    if len(near):
        out[near] = igl.fast_winding_number(V, F, np.ascontiguousarray(Q[near])) > 0.5
    return out


def signed_distance(Q, V, F, *args, **kwargs):
    """igl.signed_distance(Q (n, 3), V (m, 3), F (k, 3), sign type, lower_bound=, upper_bound=)
    -> S, I, C, N (bounds finite where given)."""
    n = "signed_distance"
    V = _points(n, "the mesh", V)
    if not all(np.isfinite(v) for v in kwargs.values() if isinstance(v, float)):
        raise SkinmixerError(f"{n}: a distance bound is NaN or infinite")
    return igl.signed_distance(_points(n, "the query points", Q), V, _faces(n, F, len(V)), *args, **kwargs)


def marching_cubes(values, points, nx: int, ny: int, nz: int, isovalue: float):
    """igl.marching_cubes(values (nx ny nz,), points (nx ny nz, 3), nx, ny, nz, iso) -> V, F, map."""
    n = "marching_cubes"
    values, points = _points(n, "the field", values), _points(n, "the grid", points)
    if len(values) != nx * ny * nz or len(points) != len(values):
        raise SkinmixerError(f"{n}: a grid of {nx} x {ny} x {nz} needs as many values and points")
    return igl.marching_cubes(values, points, nx, ny, nz, isovalue)


def cotmatrix(V, F):
    """igl.cotmatrix(V (m, 3), F (k, 3)) -> (m, m) sparse cotangent Laplacian."""
    V = _points("cotmatrix", "the mesh", V)
    return igl.cotmatrix(V, _faces("cotmatrix", F, len(V)))


def massmatrix(V, F, kind=igl.MASSMATRIX_TYPE_VORONOI):
    """igl.massmatrix(V (m, 3), F (k, 3), kind) -> (m, m) sparse mass matrix."""
    V = _points("massmatrix", "the mesh", V)
    return igl.massmatrix(V, _faces("massmatrix", F, len(V)), kind)


SIGNED_DISTANCE_TYPE_FAST_WINDING_NUMBER = igl.SIGNED_DISTANCE_TYPE_FAST_WINDING_NUMBER
SIGNED_DISTANCE_TYPE_UNSIGNED = igl.SIGNED_DISTANCE_TYPE_UNSIGNED
MASSMATRIX_TYPE_VORONOI = igl.MASSMATRIX_TYPE_VORONOI
