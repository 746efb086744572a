"""Face components and contact bodies (skinmixer.geometry.components)."""

import numpy as np
from shapes import sphere, two_quads_with_uv_seam

from skinmixer.geometry.components import contact_bodies, face_components
from skinmixer.geometry.edges import weld_by_position


def test_components_join_faces_sharing_a_vertex():
    V, F = two_quads_with_uv_seam()
    assert face_components(F, len(V)).max() == 1                          # unwelded: two pieces
    assert face_components(weld_by_position(V)[F], len(V)).max() == 0     # welded: one
    assert face_components(F[:0], len(V)).shape == (0,)


def test_contact_bodies_merge_pieces_that_touch_only():
    V, F = sphere()
    for gap, expected in ((0.01, 1), (0.5, 2)):                # two unit spheres, 2 + gap apart
        V2 = np.vstack([V, V + [2.0 + gap, 0, 0]])
        F2 = np.vstack([F, F + len(V)])
        body = contact_bodies(V2, F2, tol=0.1)
        assert len(np.unique(body)) == expected and len(np.unique(face_components(F2, len(V2)))) == 2
