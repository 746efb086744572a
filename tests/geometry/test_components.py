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


def test_contact_bodies_join_a_piece_sunk_in_another():
    """A wing whose root sits inside a chest touches it though no vertex comes near the chest's
    surface: a small sphere through the surface of a large one is one body with it, one wholly
    inside too, one beside it is not."""
    V, F = sphere()
    for centre, expected in (((3.0, 0.1, 0), 1), ((0.5, 0, 0), 1), ((4.0, 0, 0), 2)):
        small = V * 0.3 + centre
        V2, F2 = np.vstack([V * 3.0, small]), np.vstack([F, F + len(V)])
        body = contact_bodies(V2, F2, tol=1e-3)
        assert len(np.unique(body)) == expected, centre
