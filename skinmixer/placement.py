"""Placement checked on the fused surface: a graft whose part ended up a body of its own.

:mod:`skinmixer.contact` moves a part whose cut touches nothing before the fusion; a part
can still end apart from its target when the two cuts, though near each other's surfaces,
are too far apart for the blend to join (a T-rex head whose neck lies forward of the neck
it replaces). The fused surface says so exactly: the part's preserved faces and its
target's are different bodies. The move is then the one that brings the part's cut loop
onto the nearest of its target's (or onto its target's surface where the target has none).
"""

from __future__ import annotations

import numpy as np

from .geometry import native
from .contact import Contact
from .fusion import Surface
from .geometry.components import contact_bodies
from .recipe import GRAFTS


def _majority(labels: np.ndarray) -> int | None:
    return int(np.bincount(labels).argmax()) if len(labels) else None


def apart_grafts(plan, surf: Surface) -> list[tuple[int, Contact]]:
    """(action index, the move that joins it) for every graft whose donor's preserved faces
    and its target's lie in different bodies of ``surf``."""
    if not len(surf.triangles) or not surf.cut_loops:
        return []
    h = float(surf.facts.get("voxel", 0.0))
    body = contact_bodies(surf.positions, surf.triangles, h)
    surf.bodies = (surf.positions.copy(), surf.triangles.copy(), h, body)   # for the report, if nothing changes
    names = list(surf.models)
    out = []
    for a in plan.recipe.actions:
        if a.op not in GRAFTS or a.source.model not in names or a.target.model not in names:
            continue
        d, t = names.index(a.source.model), names.index(a.target.model)
        bd, bt = _majority(body[surf.face_model == d]), _majority(body[surf.face_model == t])
        if bd is None or bt is None or bd == bt:
            continue
        mine = [pts for mi, pts in surf.cut_loops if mi == d]
        if not mine:
            # A rigid part (pieces kept whole: a robot's arm) has no cut loop: its nearest
            # point goes onto its target's body, half a voxel deep.
            move = _nearest_move(surf, (surf.face_model == d) & (body == bd), body == bt, h)
            if move is not None:
                out.append((a.index, Contact(a.source.model, a.target.model, float(np.linalg.norm(move)) - 0.5 * h,
                                             move, h / plan.recipe.fusion.voxel_factor)))
            continue
        theirs = [pts for mi, pts in surf.cut_loops if mi == t]
        best = None
        for loop in mine:
            c = loop.mean(axis=0)
            if theirs:
                goals = [x.mean(axis=0) for x in theirs]
            else:
                faces = surf.triangles[surf.face_model == t]
                _, _, C = native.point_mesh_squared_distance(c[None], surf.positions, faces)
                goals = [C[0]]
            for g in goals:
                if best is None or np.linalg.norm(g - c) < np.linalg.norm(best):
                    best = g - c
        gap = float(np.linalg.norm(best))
        if gap > 0:
            out.append((a.index, Contact(a.source.model, a.target.model, gap, best, h / plan.recipe.fusion.voxel_factor)))
    return out


def _nearest_move(surf: Surface, part: np.ndarray, target: np.ndarray, h: float) -> np.ndarray | None:
    """(3,) the move that puts the vertex of the ``part`` (F,) bool faces nearest the
    ``target`` faces onto them and ``h`` / 2 deeper, or None where either is empty."""
    if not part.any() or not target.any():
        return None
    V = surf.positions
    P = V[np.unique(surf.triangles[part])]
    d2, _, C = native.point_mesh_squared_distance(P, V, surf.triangles[target])
    k = int(np.argmin(d2))
    step = C[k] - P[k]
    gap = float(np.sqrt(d2[k]))
    return step * (gap + 0.5 * h) / gap if gap > 0 else None
