"""Midpoint subdivision of a rigged glb, for the density benchmark (issue 17; not a test).

    python benchmarks/densify.py IN.glb OUT.glb [--levels N]

Each level splits every triangle into four at its edge midpoints (edges keyed by vertex
index, so a UV seam's split vertices stay split and coincide). New vertices take the mean of
their edge's two ends: positions, normals (renormalized), UVs, colours, morph deltas, and
skin weights (the two ends' influences summed, halved, cut to the 4 largest, renormalized).
The skeleton, clips and materials are kept as they are.
"""

import argparse
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from skinmixer.gltf import read, write  # noqa: E402
from skinmixer.model import Mesh, Model, MorphTarget, Skin, cap_influences  # noqa: E402


def subdivide(model: Model) -> Model:
    """One level of midpoint subdivision: 4x the faces."""
    m, T = model.mesh, model.mesh.triangles
    V = m.n_vertices
    e = np.sort(np.stack([T[:, [0, 1]], T[:, [1, 2]], T[:, [2, 0]]], axis=1).reshape(-1, 2), axis=1)
    edges, inverse = np.unique(e, axis=0, return_inverse=True)
    mid = V + inverse.reshape(-1, 3)                     # (F, 3) midpoint of edges 01, 12, 20
    a, b, c = T[:, 0], T[:, 1], T[:, 2]
    m01, m12, m20 = mid[:, 0], mid[:, 1], mid[:, 2]
    tris = np.concatenate([np.stack([a, m01, m20], 1), np.stack([m01, b, m12], 1),
                           np.stack([m20, m12, c], 1), np.stack([m01, m12, m20], 1)])

    def mean(x):
        return None if x is None else np.concatenate([x, 0.5 * (x[edges[:, 0]] + x[edges[:, 1]])])

    normals = mean(m.normals)
    if normals is not None:
        normals /= np.maximum(np.linalg.norm(normals, axis=1, keepdims=True), 1e-12)
    sk = model.skin
    j2 = np.concatenate([sk.joints[edges[:, 0]], sk.joints[edges[:, 1]]], axis=1)
    w2 = 0.5 * np.concatenate([sk.weights[edges[:, 0]], sk.weights[edges[:, 1]]], axis=1)
    # Sum the two ends' weights per joint before the cut (a joint on both ends counts once).
    order = np.argsort(j2, axis=1, kind="stable")
    j2, w2 = np.take_along_axis(j2, order, 1), np.take_along_axis(w2, order, 1)
    same = np.zeros_like(j2, dtype=bool)
    same[:, 1:] = j2[:, 1:] == j2[:, :-1]
    for k in range(1, j2.shape[1]):           # fold runs of one joint into their first slot
        w2[:, k - 1] += np.where(same[:, k], w2[:, k], 0.0)
        w2[:, k] = np.where(same[:, k], 0.0, w2[:, k])
    jn, wn = cap_influences(j2, w2, sk.joints.shape[1])
    skin = Skin(np.concatenate([sk.joints, jn]), np.concatenate([sk.weights, wn]))
    mesh = Mesh(mean(m.positions), tris, np.tile(m.face_material, 4), normals, [mean(u) for u in m.uvs],
                [mean(c) for c in m.colors],
                [MorphTarget(t.name, mean(t.positions), mean(t.normals), t.weight) for t in m.morph_targets])
    return Model(model.name, mesh, model.skeleton, skin, model.clips, model.materials)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("input", type=Path)
    ap.add_argument("output", type=Path)
    ap.add_argument("--levels", type=int, default=1)
    a = ap.parse_args()
    m = read(a.input)
    for _ in range(a.levels):
        m = subdivide(m)
    write(m, a.output)
    print(f"{a.output}: {m.mesh.n_faces} triangles, {m.mesh.n_vertices} vertices")


if __name__ == "__main__":
    main()
