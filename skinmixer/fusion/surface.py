"""The fused surface M_R and where each of its parts comes from (paper section 6)."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..geometry.edges import unique_ids
from .field import Samples


@dataclass
class Surface:
    """The blended mesh and its birth records.

    Attributes
    ----------
    positions : (V, 3); triangles : (F, 3)
    models : model names, in plan order
    face_model : (F,) index into ``models``, -1 for junction faces
    face_source : (F,) source triangle index for preserved faces, -1 otherwise
    vertex_model, vertex_source : (V,) the same for vertices (preserved vertices are the
        source's own, UV-seam copies included; the junction faces use their own copies of
        the seam vertices, with the same provenance: see fusion.junction.split_seam)
    junction : Samples at every vertex (M, V): per model signed distance, presence at the
        closest point, closest source face and its barycentrics (the transfer stage blends
        attributes with them); meaningful for junction vertices
    facts : what the stage did, as plain data: ``voxel`` (h), ``grid``, loop counts
        (``loops_cut``, ``loops_junction``, ``loops_paired``), ``holes_opened``,
        ``fallback_caps``, ``fallback_flipped``, ``quad_pairs``, ``remesh_ops`` and
        per-step ``timings_s``; the report's figures are measured on the output by
        :mod:`skinmixer.metrics`, not taken from here
    cut_loops : (model index, (k, 3) points) of every preserved cut loop the stitch joined
        (the placement check measures gaps between them)
    presence : {model name: :class:`~.presence.PresenceBase`} the fusion computed, for the
        report to reuse (empty from the preview)
    bodies : (positions, triangles, tol, (F,) labels) of the placement check's
        :func:`~skinmixer.geometry.components.contact_bodies`, for the report to reuse
        on the same mesh, or None
    """

    positions: np.ndarray
    triangles: np.ndarray
    models: list[str]
    face_model: np.ndarray
    face_source: np.ndarray
    vertex_model: np.ndarray
    vertex_source: np.ndarray
    junction: Samples | None
    facts: dict = field(default_factory=dict)
    cut_loops: list = field(default_factory=list)
    presence: dict = field(default_factory=dict)
    bodies: tuple | None = None

    @property
    def junction_faces(self) -> np.ndarray:
        """(F,) bool faces made by the fusion."""
        return self.face_model < 0


def assemble(models: list, keep: list[np.ndarray]) -> tuple[list[np.ndarray], ...]:
    """The kept faces of every model with their own vertices, numbered one model after
    the other (source ids kept, UV-seam copies included).

    Returns per model: positions, triangles (global ids), face and vertex provenance
    (model index, source index), and ``remap`` (V_i,) from source vertex to global id (-1
    where unused).
    """
    pos, tris, fmodel, fsrc, vmodel, vsrc, remaps = [], [], [], [], [], [], []
    off = 0
    for mi, (m, k) in enumerate(zip(models, keep)):
        used = unique_ids(m.mesh.triangles[k])
        remap = -np.ones(m.mesh.n_vertices, dtype=np.int64)
        remap[used] = off + np.arange(len(used))
        pos.append(m.mesh.positions[used])
        tris.append(remap[m.mesh.triangles[k]])
        fmodel.append(np.full(int(k.sum()), mi))
        fsrc.append(np.nonzero(k)[0])
        vmodel.append(np.full(len(used), mi))
        vsrc.append(used)
        remaps.append(remap)
        off += len(used)
    return pos, tris, fmodel, fsrc, vmodel, vsrc, remaps
