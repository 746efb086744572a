"""The isosurface of the blended field, cut off the preserved faces (paper section 6.1)."""

from __future__ import annotations

import numpy as np

from ..geometry import native
from ..geometry.isosurface import isosurface
from ..geometry.normals import face_normals, vertex_normals
from ..geometry.trim import trim
from ..options import FusionParams
from .preserve import preserved_soup


def cut_isosurface(delta: np.ndarray, points: np.ndarray, dims, models, blended_keep: list[np.ndarray], h: float,
                   params: FusionParams):
    """Marching cubes of the blended field ``delta`` (N,) on the grid ``points`` (N, 3), then
    cut ``trim`` h away from the blended bodies' preserved faces ``blended_keep`` (one (F_i,)
    bool per model).

    Only the blended bodies' faces cut: pieces kept whole (props, separate armour) have no
    cut loop, so the junction must not be cut open near them. Only where the isosurface
    runs along a preserved surface facing the same way does it duplicate it; a part lying
    over another (a wing root along an arm) faces it and is cut ``trim_facing`` h away
    instead, or the trim slits the junction open lengthwise.

    Returns
    -------
    MV (n, 3), MF (m, 3) the whole isosurface (the blended shape, for projection) and
    SV, SF the trimmed one.
    """
    MV, MF = isosurface(delta, points, dims)
    PV, PF = preserved_soup(models, blended_keep)
    if not (len(MF) and len(PF)):
        return MV, MF, MV, MF
    d2, I, _ = native.point_mesh_squared_distance(MV, PV, PF)
    facing = (vertex_normals(MV, MF) * face_normals(PV, PF)[I]).sum(axis=1) < 0
    d = np.sqrt(d2)
    SV, SF = trim(MV, MF, np.where(facing, d - params.trim_facing * h, d - params.trim * h))
    return MV, MF, SV, SF
