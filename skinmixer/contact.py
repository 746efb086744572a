"""Automatic contact: a grafted part placed by its fused joint may touch nothing (issue 14).

A donor is positioned so that its fused joint lands on the target joint (paper section 4).
Game rigs put joints anywhere - deep inside a body, or at a part's far end - so a part can
hang in the air beside the body or lie on the floor, and the blend has nothing to join. This
stage measures the gap between the part the donor gives and what the receiver keeps, and
when they do not touch, moves the part across the gap: the points of its cut that are
nearest the receiver's kept surface land on it, one edge length deep.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .geometry import native
from .geometry.edges import mean_edge_length, unique_ids
from .model import Model


@dataclass
class Contact:
    """A part moved to touch: ``donor`` / ``target`` model names, ``gap`` before the move and
    the ``translation`` (3,) applied, in the receiver's units, and the local edge length."""

    donor: str
    target: str
    gap: float
    translation: np.ndarray
    edge: float

    def message(self) -> str:
        t = ", ".join(f"{v:.4g}" for v in self.translation)
        return (f"{self.donor}'s part did not reach {self.target} (gap {self.gap:.4g}, {self.gap / self.edge:.1f} "
                f"edge lengths): moved by [{t}] to join it; set the model's \"offset\" (or \"contact\": false) to "
                "place it yourself")


def part_surface(model: Model, geometry: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The faces (k, 3) a model keeps (presence >= 1/2 at every corner), and (V,) bool the
    vertices of its cut: kept corners of faces that also have a removed one; where no face
    spans the cut (a segmented character's pieces), the kept vertices within one edge length
    of a removed piece; every kept vertex where nothing is removed."""
    p = model.skin.weight_on(geometry) >= 0.5
    T = model.mesh.triangles
    corners = p[T]
    kept = corners.all(axis=1)
    mixed = corners.any(axis=1) & ~kept
    cut = np.zeros(len(p), dtype=bool)
    cut[T[mixed].ravel()] = True
    cut &= p
    removed = ~corners.any(axis=1)
    if not cut.any() and removed.any() and kept.any():
        used = unique_ids(T[kept])
        d2, _, _ = native.point_mesh_squared_distance(model.mesh.positions[used], model.mesh.positions, T[removed])
        cut[used[d2 <= mean_edge_length(model.mesh.positions, T[kept]) ** 2]] = True
    return T[kept], cut if cut.any() else p


# How far (in edge lengths) a cut may stay from the receiver's kept surface: a replace
# blends the two fields across a gap of a few edges (paper Eq. 1); a union (attach) is the
# min of the two, which joins nothing that does not touch.
BRIDGE, TOUCH = 4.0, 2.0


def contact(donor: Model, donor_geometry: np.ndarray, receiver: Model, receiver_geometry: np.ndarray,
            names: tuple[str, str], tolerance: float = TOUCH, steps: int = 64) -> Contact | None:
    """The translation that makes the donor's cut touch the receiver's kept surface, or
    None where it already does (within ``tolerance`` edge lengths) or either side keeps
    nothing.

    The part slides along its graft - from its centroid towards its cut - in steps of half
    an edge length (or finer) until its cut comes within one edge length of the receiver's kept
    surface, then one edge length deeper; a part that no slide brings there (it points
    away) takes the shortest move from its cut to that surface instead. The edge length is
    the smaller mean edge length of the two kept surfaces, never an absolute length.
    """
    dF, cut = part_surface(donor, donor_geometry)
    rF, _ = part_surface(receiver, receiver_geometry)
    if not len(dF) or not len(rF) or not cut.any():
        return None
    dV, rV = donor.mesh.positions, receiver.mesh.positions
    edge = min(mean_edge_length(dV, dF), mean_edge_length(rV, rF))
    P = dV[np.nonzero(cut)[0]]
    # The cut, not any point of the part: a sword held low may touch the body while the
    # torso it belongs to hovers above it.
    d2, _, C = native.point_mesh_squared_distance(P, rV, rF)
    gap = float(np.sqrt(d2.min()))
    if gap <= tolerance * edge or edge <= 0:
        return None
    axis = P.mean(axis=0) - dV[unique_ids(dF)].mean(axis=0)
    length = float(np.linalg.norm(axis))
    if length > 0:
        u = axis / length
        reach = 2.0 * gap + np.linalg.norm(np.ptp(P, axis=0))
        ts = np.arange(1, steps + 1) * max(0.5 * edge, reach / steps)
        moved = (P[None, :, :] + ts[:, None, None] * u).reshape(-1, 3)
        dd, _, _ = native.point_mesh_squared_distance(moved, rV, rF)
        hit = np.nonzero((dd.reshape(len(ts), -1) <= edge * edge).any(axis=1))[0]
        if len(hit):
            return Contact(names[0], names[1], gap, (ts[hit[0]] + edge) * u, edge)
    k = int(np.argmin(d2))
    step = C[k] - P[k]
    return Contact(names[0], names[1], gap, step * (gap + edge) / gap, edge)
