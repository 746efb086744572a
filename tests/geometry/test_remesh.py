"""The sizing-field remesher (skinmixer.geometry.remesh)."""

import numpy as np
from shapes import disc

from skinmixer.geometry.edges import edge_counts
from skinmixer.geometry.loops import border_loops
from skinmixer.geometry.remesh import remesh


def test_boundary_is_kept_and_sizes_follow_the_target():
    V, F = disc()
    ring = border_loops(F)[0]
    fixed = np.zeros(len(V), dtype=bool)
    fixed[ring] = True
    RV, RF, _, info = remesh(V, F, fixed, np.full(len(V), 0.25), project=lambda q: q * [1, 1, 0])
    new_ring = RV[border_loops(RF)[0]]
    assert len(new_ring) == len(ring)
    assert set(map(tuple, np.round(new_ring, 12))) == set(map(tuple, np.round(V[ring], 12)))
    e, counts = edge_counts(RF)
    assert counts.max() == 2
    inner = ~np.isin(e, border_loops(RF)[0]).any(axis=1)
    lengths = np.linalg.norm(RV[e[inner, 0]] - RV[e[inner, 1]], axis=1)
    assert 0.15 < np.median(lengths) < 0.35
    assert len(RF) < len(F) and info["collapse"] > 0


def test_a_sizing_function_grades_the_edges():
    V, F = disc(32, 12)
    fixed = np.zeros(len(V), dtype=bool)
    fixed[border_loops(F)[0]] = True
    RV, RF, _, _ = remesh(V, F, fixed, lambda q: 0.08 + 0.3 * np.clip(q[:, 0] + 0.5, 0, 1))
    e, _ = edge_counts(RF)
    mid, length = 0.5 * (RV[e[:, 0]] + RV[e[:, 1]]), np.linalg.norm(RV[e[:, 0]] - RV[e[:, 1]], axis=1)
    assert np.median(length[mid[:, 0] > 0.3]) > 1.5 * np.median(length[mid[:, 0] < -0.3])


def test_forbidden_edges_are_never_created():
    V, F = disc(12, 3)
    fixed = np.zeros(len(V), dtype=bool)
    ring = border_loops(F)[0]
    fixed[ring] = True
    forbidden = {tuple(sorted((int(ring[0]), int(ring[k])))) for k in range(2, len(ring) - 1)}
    _, RF, _, info = remesh(V, F, fixed, np.full(len(V), 2.0), forbidden=forbidden)
    used = info["used"]
    made = {tuple(sorted((int(used[a]), int(used[b])))) for a, b in edge_counts(RF)[0]}
    assert not made & forbidden


def test_the_edge_table_lists_what_a_dict_of_edges_would():
    """The passes' vectorized edge table: each edge once (a < b), its faces in increasing
    order, edges in the order a walk over the faces meets them, the border edges."""
    from skinmixer.geometry.edges import edge_faces
    from skinmixer.geometry.remesh import _Edges
    V, F = disc(rings=4)
    F = F[np.random.default_rng(1).permutation(len(F))]
    ef = edge_faces(F)
    E = _Edges(F, len(V))
    order = np.argsort(E.first, kind="stable")
    assert [(int(E.a[e]), int(E.b[e])) for e in order] == list(ef)
    assert all(E.faces(e) == ef[(int(E.a[e]), int(E.b[e]))] for e in range(len(E.a)))
    edges, verts = E.border()
    assert edges == {e for e, fs in ef.items() if len(fs) == 1} and verts == {v for e in edges for v in e}
