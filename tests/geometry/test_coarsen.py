"""Batched edge collapses (skinmixer.geometry.coarsen): a dense patch comes near its target
with its border, orientation, topology and forbidden edges intact."""

import numpy as np
from shapes import disc, sphere

from skinmixer.geometry.coarsen import coarsen
from skinmixer.geometry.edges import edge_counts, face_edges
from skinmixer.geometry.loops import border_loops


def _normals(V, F):
    return np.cross(V[F[:, 1]] - V[F[:, 0]], V[F[:, 2]] - V[F[:, 0]])


def test_a_dense_disc_coarsens_with_its_border_fixed():
    V, F = disc(48, 24)
    ring = border_loops(F)[0]
    fixed = np.zeros(len(V), dtype=bool)
    fixed[ring] = True
    target = np.full(len(V), 0.2)
    CV, CF, k = coarsen(V, F, fixed, target, set(), 0.8, 1.4)
    assert k > 0 and len(CF) < 0.5 * len(F)
    assert np.array_equal(CV[ring], V[ring])                      # fixed vertices never move
    assert np.array_equal(np.sort(border_loops(CF)[0]), np.sort(ring))
    e, counts = edge_counts(CF)
    assert counts.max() == 2                                       # still a manifold disc
    used = np.unique(CF)
    assert len(used) - len(e) + len(CF) == 1                       # Euler characteristic of a disc
    assert (_normals(CV, CF)[:, 2] > 0).all()                      # no face turned over
    length = np.linalg.norm(CV[e[:, 0]] - CV[e[:, 1]], axis=1)
    before = np.linalg.norm(V[F[:, 0]] - V[F[:, 1]], axis=1).max()
    assert length.max() <= max(1.4 * 0.2, before) + 1e-12             # nothing stretched past a split
    inner = ~np.isin(e, ring).all(axis=1)
    # Most short edges are gone: what is left the remesher's passes finish.
    assert np.mean(length[inner] < 0.8 * 0.2) < 0.3


def test_a_closed_surface_keeps_its_topology_and_orientation():
    V, F = sphere(0.08)
    target = np.full(len(V), 0.3)
    CV, CF, k = coarsen(V, F, np.zeros(len(V), dtype=bool), target, set(), 0.8, 1.4)
    assert k > 0 and len(CF) < len(F) / 3
    e, counts = edge_counts(CF)
    assert (counts == 2).all()
    assert len(np.unique(CF)) - len(e) + len(CF) == 2             # still a sphere
    centre = CV[CF].mean(axis=1)
    assert ((_normals(CV, CF) * centre).sum(axis=1) > 0).all()     # outward, as before
    assert np.allclose(np.linalg.norm(CV[np.unique(CF)], axis=1), 1.0, atol=0.1)


def test_forbidden_edges_are_not_created_and_failures_stop_it():
    V, F = disc(12, 6)
    fixed = np.zeros(len(V), dtype=bool)
    fixed[border_loops(F)[0]] = True
    # Forbid every pair of vertices: no collapse can pass, and coarsen still returns.
    n = len(V)
    every = {(a, b) for a in range(n) for b in range(a + 1, n)}
    CV, CF, k = coarsen(V, F, fixed, np.full(n, 2.0), every, 0.8, 1.4)
    assert k == 0 and np.array_equal(CF, F) and np.array_equal(CV, V)
    # A forbidden pair among the originals' non-edges never appears.
    old = {tuple(x) for x in np.sort(face_edges(F), axis=1).tolist()}
    banned = {(a, b) for a in range(n) for b in range(a + 1, n) if (a, b) not in old and fixed[a] and fixed[b]}
    CV, CF, k = coarsen(V, F, fixed, np.full(n, 2.0), banned, 0.8, 1.4)
    made = {tuple(x) for x in np.sort(face_edges(CF), axis=1).tolist()}
    assert k > 0 and not (made & banned)
