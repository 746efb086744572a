"""Contract 3's self_intersection (issue 16): skinmixer/metrics/intersection.py."""

import numpy as np
import pytest

from conftest import mixed
from shapes import sphere
from skinmixer.metrics.intersection import intersection_parts, self_intersection
from skinmixer.model import Clip, Materials, Mesh, Model, Skeleton, Skin, Track


def _two_balls(gap: float, moves: float):
    """Two unit spheres (parts 0 and 1, each skinned to its own joint), ``gap`` apart at rest;
    a clip slides the second by ``moves`` towards the first over one second."""
    V, F = sphere(0.15)
    V1 = V + [2.0 + gap, 0, 0]
    pos = np.vstack([V, V1])
    tri = np.vstack([F, F + len(V)])
    n = len(V)
    joints = np.zeros((2 * n, 4), dtype=np.int64)
    joints[n:, 0] = 2
    weights = np.zeros((2 * n, 4))
    weights[:, 0] = 1
    t = np.zeros((3, 3))
    sk = Skeleton(["root", "a", "b"], np.array([-1, 0, 0]), t, np.tile([0, 0, 0, 1.0], (3, 1)), np.ones((3, 3)),
                  np.tile(np.eye(4), (3, 1, 1)))
    joints[:n, 0] = 1
    times = np.linspace(0, 1, 31)
    move = np.stack([-moves * times, 0 * times, 0 * times], axis=1)
    clip = Clip("slide", [Track(2, "translation", times, move)])
    m = Model("balls", Mesh(pos, tri, -np.ones(len(tri), dtype=np.int64)), sk, Skin(joints, weights), [clip], Materials())
    face_model = np.repeat([0, 1], len(F))
    return m, face_model


def test_a_part_pushed_into_another_is_measured():
    m, fm = _two_balls(gap=0.2, moves=1.2)           # ends 1 unit deep: a good share of each inside the other
    parts = intersection_parts(m, fm)
    share = self_intersection(m, m.clips[0], parts)
    assert 0.15 < share < 0.5, share
    still = Clip("still", [Track(2, "translation", np.array([0.0, 1.0]), np.zeros((2, 3)))])
    assert self_intersection(m, still, parts) == 0.0


def test_what_is_inside_at_rest_does_not_count():
    m, fm = _two_balls(gap=-0.6, moves=0.0)          # overlapping at rest, not moving
    parts = intersection_parts(m, fm)
    assert any(v.any() for v in parts.inside.values())
    assert self_intersection(m, m.clips[0], parts) == 0.0


def test_one_part_has_nothing_to_intersect():
    m, fm = _two_balls(gap=0.2, moves=1.2)
    assert intersection_parts(m, np.zeros_like(fm)) is None
    assert self_intersection(m, m.clips[0], None) == 0.0


@pytest.mark.slow
def test_real_centaur_hand_in_the_back():
    """The issue's figure: mannequiny's hand sinks into the fox's back on the backswing of its
    run and dash (6-9 %); standing clips stay clear."""
    a = {x["name"]: x for x in mixed("centaur").report["animations"]}
    assert a["human.idle_root.001"]["self_intersection"] < 0.01
    assert a["fox.Survey"]["self_intersection"] < 0.01
    assert 0.02 < max(a["human.run_root.001"]["self_intersection"], a["human.dash_root.001"]["self_intersection"]) < 0.2

