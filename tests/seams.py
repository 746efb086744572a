"""Test helper: the colour on both sides of a mix's seam."""

import numpy as np

from skinmixer.geometry.edges import weld_by_position
from skinmixer.metrics import junction_faces
from skinmixer.textures import BaseColor


def seam_colours(m):
    """The junction's seam vertices (k,) of the output model ``m``, and (k, 3) the base
    colour (texture x factor x vertex colour, sampled at each corner's UV) of the preserved
    corners at their positions, averaged."""
    F, J = m.mesh.triangles, junction_faces(m)
    seam = np.unique(F[J])
    canon = weld_by_position(m.mesh.positions)
    pres = np.nonzero(~J)[0]
    c = BaseColor(m).at(np.repeat(pres, 3), np.tile(np.eye(3), (len(pres), 1)))[:, :3]
    acc, cnt = np.zeros((m.mesh.n_vertices, 3)), np.zeros(m.mesh.n_vertices)
    np.add.at(acc, canon[F[pres].ravel()], c)
    np.add.at(cnt, canon[F[pres].ravel()], 1)
    seam = seam[cnt[canon[seam]] > 0]                 # junction vertices on a preserved face's corner
    return seam, acc[canon[seam]] / cnt[canon[seam], None]
