"""Per-clip metrics (skinmixer.metrics.animation): contract 3's far field, with no fitting."""

import copy

import numpy as np
import pytest

from conftest import mixed_sample
from skinmixer.metrics.animation import part_tops
from skinmixer.model import Track
from skinmixer.report import animation_section


def test_part_tops_climb_through_driven_joints_only():
    parents = np.array([-1, 0, 1, 2, 1, 4])
    driven = np.array([True, True, False, True, True, True])
    assert part_tops(parents, driven).tolist() == [0, 0, -1, 3, 0, 0]


@pytest.fixture(scope="module")
def centaur():
    return mixed_sample("centaur")


def test_far_field_is_float_noise_on_a_good_mix(centaur):
    assert max(a["far_field_error"] for a in centaur.report["animations"]) < 1e-6


def test_an_offset_joint_is_a_far_field_error(centaur):
    """A joint of the clip's own part moved off its source: no rigid fit may hide it."""
    r = centaur
    model = copy.deepcopy(r.model)
    clip = model.clip("human.wave")
    k = model.skeleton.index("lowerarm.l")
    times = clip.tracks[0].times
    offset = model.skeleton.translations[k] + [0.0, 0.05, 0.0]
    clip.tracks = [t for t in clip.tracks if not (t.joint == k and t.path == "translation")]
    clip.tracks.append(Track(k, "translation", times, np.tile(offset, (len(times), 1))))
    errors = {a["name"]: a["far_field_error"] for a in animation_section(r.plan, r.surface, model)}
    assert errors["human.wave"] > 1e-3
    assert errors["horse.walk"] < 1e-6               # the other clips are untouched


def test_a_part_turned_as_a_whole_is_a_far_field_error(centaur):
    """The whole human part turned about its top joint: the old rigid fit removed exactly this."""
    r = centaur
    model = copy.deepcopy(r.model)
    clip = model.clip("human.wave")
    k = model.skeleton.index("human_spine_02")
    times = clip.tracks[0].times
    for t in clip.tracks:
        if t.joint == k and t.path == "rotation":
            t.values = np.tile([0.0, np.sin(0.1), 0.0, np.cos(0.1)], (len(times), 1))
    errors = {a["name"]: a["far_field_error"] for a in animation_section(r.plan, r.surface, model)}
    assert errors["human.wave"] > 1e-3
