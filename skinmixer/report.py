"""Quality metrics recomputed from an output model itself (contract 3), not from the stages'
bookkeeping: junction faces are the faces of the material tagged ``extras.skinmixer =
"junction"``, topology is taken after welding vertices by position, quads are the
consecutive triangle pairs the writer keeps together."""

from __future__ import annotations

import numpy as np

from .model import Model
from .topology import border_loops, edge_counts, face_components, weld_by_position


def junction_faces(model: Model) -> np.ndarray:
    """(F,) bool faces whose material is the mix's junction material."""
    tagged = [i for i, m in enumerate(model.materials.materials) if (m.get("extras") or {}).get("skinmixer") == "junction"]
    return np.isin(model.mesh.face_material, tagged)


def mesh_metrics(model: Model) -> dict:
    """Seam, manifoldness, border loops, junction angles and quad pairing of ``model``'s mesh."""
    mesh = model.mesh
    T = weld_by_position(mesh.positions)[mesh.triangles]
    junction = junction_faces(model)
    edges, counts = edge_counts(T)
    border = {tuple(e) for e in edges[counts == 1].tolist()}
    je = {tuple(e) for e in np.sort(T[junction][:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2), axis=1).tolist()}
    out = {
        "vertices": mesh.n_vertices, "faces": mesh.n_faces,
        "junction_faces": int(junction.sum()), "preserved_faces": int((~junction).sum()),
        "open_seam_edges": len(je & border), "non_manifold_edges": int((counts > 2).sum()),
        "boundary_loops": len(border_loops(T)),
        "components": int(face_components(T, mesh.n_vertices).max() + 1) if mesh.n_faces else 0,
    }
    jt = mesh.positions[mesh.triangles[junction]]
    if len(jt):
        a = np.linalg.norm(jt[:, 1] - jt[:, 2], axis=1)
        b = np.linalg.norm(jt[:, 0] - jt[:, 2], axis=1)
        c = np.linalg.norm(jt[:, 0] - jt[:, 1], axis=1)
        cosines = [(b * b + c * c - a * a) / np.maximum(2 * b * c, 1e-30), (a * a + c * c - b * b) / np.maximum(2 * a * c, 1e-30),
                   (a * a + b * b - c * c) / np.maximum(2 * a * b, 1e-30)]
        ang = np.degrees(np.arccos(np.clip(np.max(cosines, axis=0), -1, 1)))
        out["junction_min_angle_deg"] = {"p5": float(np.percentile(ang, 5)), "median": float(np.median(ang))}
        idx = np.nonzero(junction)[0]
        pairs = 0
        k = 0
        while k + 1 < len(idx):
            f0, f1 = idx[k], idx[k + 1]
            if f1 == f0 + 1 and len(set(T[f0]) & set(T[f1])) == 2:
                pairs += 1
                k += 2
            else:
                k += 1
        out["junction_quad_ratio"] = 2.0 * pairs / len(idx)
    return out


def weight_metrics(model: Model) -> dict:
    """Influence count and weight-sum error of the skin."""
    w = model.skin.weights
    return {"max_influences": int((w > 0).sum(axis=1).max()), "max_sum_error": float(np.abs(w.sum(axis=1) - 1).max())}
