"""Headless render time of a 512x512 frame of a ~50k-vertex skinned character (not a test).

    python benchmarks/bench_render.py
"""

import sys
import time
from pathlib import Path

import igl
import numpy as np
from scipy.spatial import cKDTree

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from skinmixer.gltf import read  # noqa: E402
from skinmixer.model import Mesh, Skin  # noqa: E402
from skinmixer_viewer import Renderer  # noqa: E402


def dense_humanoid(levels=2):
    """The sample humanoid, loop-subdivided; each new vertex takes its nearest source vertex's weights."""
    m = read(ROOT / "sample_assets" / "humanoid.glb")
    V, F = igl.upsample(m.mesh.positions, m.mesh.triangles, levels)
    _, near = cKDTree(m.mesh.positions).query(V)
    fm = np.repeat(m.mesh.face_material, 4 ** levels)
    m.mesh = Mesh(V, F, fm, m.mesh.normals[near])
    m.skin = Skin(m.skin.joints[near], m.skin.weights[near])
    return m


if __name__ == "__main__":
    for levels in (2, 3):                       # ~36k and ~145k vertices
        m = dense_humanoid(levels)
        r = Renderer(m, (512, 512))
        r.render("walk", 0.1)                   # warm up (shader compile, uploads)
        for kind in ("lbs", "dqs"):
            t = time.perf_counter()
            n = 10
            for i in range(n):
                r.render("walk", 0.1 * i, kind)
            dt = (time.perf_counter() - t) / n
            print(f"{kind}: {m.mesh.n_vertices} vertices, {m.mesh.n_faces} triangles, 512x512: {dt * 1000:.1f} ms/frame")
    print("renderer:", r.ctx.info["GL_RENDERER"])
