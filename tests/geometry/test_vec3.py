"""Single 3-vector arithmetic (skinmixer.geometry.vec3) agrees with numpy's."""

import numpy as np

from skinmixer.geometry.vec3 import cross3, norm3


def test_cross3_and_norm3_are_numpys():
    rng = np.random.default_rng(1)
    for a, b in rng.normal(size=(20, 2, 3)):
        assert np.allclose(cross3(a, b), np.cross(a, b))
        assert np.isclose(norm3(a), np.linalg.norm(a))
