"""Secondary motion of completed parts (issue 15; skinmixer/secondary.py)."""

import numpy as np
import pytest

from skinmixer.model import Clip, Skeleton, Track
from skinmixer.secondary import add_secondary
from skinmixer.skinning import global_transforms, local_poses


def _tail() -> Skeleton:
    """A host (root) carrying a 3-bone tail pointing back along -z."""
    t = np.array([[0, 1.0, 0], [0, 0, -0.3], [0, 0, -0.3], [0, 0, -0.3]])
    sk = Skeleton(["host", "t1", "t2", "t3"], np.array([-1, 0, 1, 2]), t, np.tile([0, 0, 0, 1.0], (4, 1)),
                  np.ones((4, 3)), np.zeros((4, 4, 4)))
    sk.bind_matrices = global_transforms(sk, t[None], sk.rotations[None], np.ones((1, 4, 3)))[0]
    return sk


def _clip(sk, bob: float) -> Clip:
    """The host bobbing up and down by ``bob`` at 1.5 Hz; the tail's joints keyed at rest."""
    times = np.arange(61) / 30.0
    host = sk.translations[0] + np.stack([0 * times, bob * np.sin(2 * np.pi * 1.5 * times), 0 * times], axis=1)
    tracks = [Track(0, "translation", times, host)]
    tracks += [Track(j, "rotation", times, np.tile([0, 0, 0, 1.0], (len(times), 1))) for j in (1, 2, 3)]
    return Clip("bob", tracks)


def _swing(sk, clip) -> float:
    """The largest angle (degrees) the tail's tip bone turns from its rest direction."""
    times = clip.tracks[0].times
    G = global_transforms(sk, *local_poses(sk, clip, times))
    d = G[:, 3, :3, 3] - G[:, 2, :3, 3]
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    return float(np.degrees(np.arccos(np.clip(d @ [0, 0, -1.0], -1, 1))).max())


def test_a_bobbing_host_swings_its_tail_and_a_still_one_does_not():
    sk = _tail()
    completed = np.array([False, True, True, True])
    swings = []
    for gain in (0.5, 1.0, 2.0):
        c = _clip(sk, 0.05)
        assert add_secondary(sk, c, completed, gain) == 2          # t1 and t2 swing (t3 has no child)
        swings.append(_swing(sk, c))
    assert 0.5 < swings[0] < swings[1] < swings[2] <= 30.0 + 1e-6, swings
    # The host, a driven joint, is left as it was.
    c = _clip(sk, 0.05)
    before = c.tracks[0].values.copy()
    add_secondary(sk, c, completed, 1.0)
    assert np.array_equal(c.tracks[0].values, before)
    still = _clip(sk, 0.0)
    values = [t.values.copy() for t in still.tracks]
    assert add_secondary(sk, still, completed, 1.0) == 0
    assert all(np.array_equal(v, t.values) for v, t in zip(values, still.tracks))
    assert add_secondary(sk, _clip(sk, 0.05), completed, 0.0) == 0


@pytest.mark.slow
def test_real_tail_follows_the_walk():
    """The fox's tail on cesium_man, in the man's walk: with secondary motion it moves more,
    and the man's own vertices still move as in his clip."""
    from conftest import real_mix
    from skinmixer.pipeline import mix
    plain = mix(dict(real_mix("tail"), animations=["man:clip0"])).report["animations"][0]
    swung = mix(dict(real_mix("tail"), animations=["man:clip0"], completion={"secondary": 3})).report["animations"][0]
    assert swung["activity_ratio"] > plain["activity_ratio"] + 0.02
    assert swung["far_field_error"] < 1e-5 and swung["mesh_stretch"] <= plain["mesh_stretch"] + 0.05
