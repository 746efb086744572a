"""Mesh metrics measured on an output (skinmixer.metrics.mesh): each catches the defect it names."""

import dataclasses

import numpy as np
import pytest

from conftest import mixed_sample
from skinmixer.geometry.edges import weld_by_position
from skinmixer.metrics.mesh import face_provenance, junction_faces, mesh_metrics, model_mesh_metrics


@pytest.fixture(scope="module")
def centaur():
    r = mixed_sample("centaur")
    inputs = {n: r.plan.models[n].mesh for n in r.surface.models}
    return r, inputs, r.surface.facts["voxel"]


def _metrics(r, inputs, h, positions=None, triangles=None, junction=None):
    V = r.model.mesh.positions if positions is None else positions
    T = r.model.mesh.triangles if triangles is None else triangles
    J = junction_faces(r.model) if junction is None else junction
    return mesh_metrics(V, T, J, list(inputs.values()), list(inputs), h)


def test_the_sample_centaur_is_clean(centaur):
    r, inputs, h = centaur
    m = model_mesh_metrics(r.model, inputs, h)
    assert m["open_seam_edges"] == 0 and m["new_border_edges"] == 0 and m["non_manifold_edges_added"] == 0
    assert m["preserved_faces_verbatim"] == m["preserved_faces"] > 0
    assert m["main_body_models"] == ["horse", "human"] and m["bodies"] == 1


def test_a_missing_junction_face_opens_the_seam(centaur):
    r, inputs, h = centaur
    J = junction_faces(r.model)
    drop = np.nonzero(J)[0][len(np.nonzero(J)[0]) // 2]
    keep = np.arange(r.model.mesh.n_faces) != drop
    m = _metrics(r, inputs, h, triangles=r.model.mesh.triangles[keep], junction=J[keep])
    assert m["new_border_edges"] == 3 and m["boundary_loops_out"] == m["boundary_loops_surviving"] + 1


def test_a_missing_face_at_the_seam_is_an_open_seam_edge(centaur):
    r, inputs, h = centaur
    J = junction_faces(r.model)
    T = r.model.mesh.triangles
    # A preserved face sharing an edge (welded: the junction has its own seam vertices) with the junction.
    W = weld_by_position(r.model.mesh.positions)[T]
    jverts = set(W[J].ravel().tolist())
    seam_face = next(f for f in np.nonzero(~J)[0] if len(jverts & set(W[f].tolist())) >= 2)
    keep = np.arange(len(T)) != seam_face
    assert _metrics(r, inputs, h, triangles=T[keep], junction=J[keep])["open_seam_edges"] > 0


def test_a_moved_preserved_vertex_is_not_verbatim(centaur):
    r, inputs, h = centaur
    V = r.model.mesh.positions.copy()
    v = r.model.mesh.triangles[~junction_faces(r.model)][0, 0]
    V[v] += 1e-3
    m = _metrics(r, inputs, h, positions=V)
    assert m["preserved_faces"] - m["preserved_faces_verbatim"] >= 1


def test_a_floating_part_is_a_body_of_its_own(centaur):
    r, inputs, h = centaur
    T, V = r.model.mesh.triangles, r.model.mesh.positions
    fm, _ = face_provenance(V, T, list(inputs.values()))
    human = T[fm == 1]
    # A copy of the rider floating above the horse, not touching it.
    V2 = np.vstack([V, V + [0, 10.0 * np.ptp(V[:, 1]), 0]])
    T2 = np.vstack([T, human + len(V)])
    J2 = np.concatenate([junction_faces(r.model), np.zeros(len(human), dtype=bool)])
    m = _metrics(r, inputs, h, positions=V2, triangles=T2, junction=J2)
    assert m["bodies"] == 2 and m["main_body_models"] == ["horse", "human"]


def test_provenance_finds_each_face_of_its_input():
    V = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [5, 5, 5]], float)
    from skinmixer.model import Mesh
    a = Mesh(V[:3], np.array([[0, 1, 2]]), np.zeros(1, dtype=np.int64))
    b = Mesh(V[1:], np.array([[0, 1, 2]]), np.zeros(1, dtype=np.int64))
    T = np.array([[0, 1, 2], [1, 2, 3], [2, 1, 0]])
    fm, fs = face_provenance(V, T, [a, b])
    assert fm.tolist() == [0, 1, -1] and fs.tolist() == [0, 0, -1]    # corner order counts


def test_provenance_by_hash_equals_the_exact_search_even_when_hashes_collide(centaur, monkeypatch):
    """Faces matched by their 64-bit hash, every match confirmed on the whole key: the same
    input and first identical source face as the exact search, which is also what a hash
    shared by every face falls back to."""
    import skinmixer.metrics.mesh as mm
    r, inputs, _ = centaur
    V, T = r.model.mesh.positions, r.model.mesh.triangles
    meshes = list(inputs.values())
    dup = dataclasses.replace(meshes[0], triangles=np.vstack([meshes[0].triangles, meshes[0].triangles[:5]]))
    fast = face_provenance(V, T, [dup] + meshes[1:])
    monkeypatch.setattr(mm, "_hash", lambda keys: np.zeros(len(keys), dtype=np.uint64))
    exact = face_provenance(V, T, [dup] + meshes[1:])
    assert np.array_equal(fast[0], exact[0]) and np.array_equal(fast[1], exact[1])
    assert (fast[0] >= 0).sum() == (~junction_faces(r.model)).sum() and fast[1][fast[0] == 0].max() < len(meshes[0].triangles)


def test_quads_are_consecutive_pairs(centaur):
    r, inputs, h = centaur
    m = model_mesh_metrics(r.model, inputs, h)
    J = np.nonzero(junction_faces(r.model))[0]
    rng = np.random.default_rng(0)
    order = np.arange(r.model.mesh.n_faces)
    order[J] = rng.permutation(J)              # the writer's pairing order lost
    shuffled = dataclasses.replace(r.model.mesh, triangles=r.model.mesh.triangles[order],
                                   face_material=r.model.mesh.face_material[order])
    m2 = model_mesh_metrics(dataclasses.replace(r.model, mesh=shuffled), inputs, h)
    assert m["junction_quad_ratio"] > 0.7 > m2["junction_quad_ratio"]
