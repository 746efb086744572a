"""Clearance of intersecting parts by a turn at a fused joint (issue 16; skinmixer/clearance.py)."""

import numpy as np
import pytest

from metrics.test_intersection import _two_balls
from skinmixer.clearance import clear_intersections
from skinmixer.metrics.intersection import frame_shares, intersection_parts


def test_a_part_pushed_into_another_is_turned_out_of_it():
    m, fm = _two_balls(gap=0.2, moves=1.2)
    m.clips[0].name = "b.slide"
    parts = intersection_parts(m, fm)
    times = m.clips[0].tracks[0].times
    before = frame_shares(m, m.clips[0], parts, times)
    assert before.max() > 0.1
    # Joint 2 carries ball b, whose part hangs below it: it may turn, up to 45 degrees.
    done = clear_intersections(m, fm, {2: "b"}, 45.0)
    assert 0 < done["b.slide"] <= 45.0
    after = frame_shares(m, m.clips[0], parts, times)
    assert after.max() < 0.5 * before.max(), (before.max(), after.max())
    assert np.all(after[before <= 0.01] <= 0.01)          # frames that were clear stay clear


def test_no_bound_or_not_its_own_part_changes_nothing():
    m, fm = _two_balls(gap=0.2, moves=1.2)
    m.clips[0].name = "b.slide"
    values = [t.values.copy() for t in m.clips[0].tracks]
    assert clear_intersections(m, fm, {2: "b"}, 0.0) == {}
    assert clear_intersections(m, fm, {2: "a"}, 45.0) == {}        # ball a's joint is not this clip's part
    assert all(np.array_equal(v, t.values) for v, t in zip(values, m.clips[0].tracks))


@pytest.mark.slow
def test_real_centaur_rider_leans_out_of_the_fox():
    """mannequiny's hand in the fox's back in its run (6.6 %) is partly cleared by turning the
    rider at the seam (20 degrees at most), and the rider still moves as in its source."""
    from conftest import mixed, real_mix
    from skinmixer.pipeline import mix
    plain = {a["name"]: a for a in mixed("centaur").report["animations"]}
    r = mix(dict(real_mix("centaur"), completion={"clearance": 20}, animations=["human:run_root.001"]))
    a = r.report["animations"][0]
    assert 0 < a["clearance_deg"] <= 20
    assert a["self_intersection"] < 0.5 * plain["human.run_root.001"]["self_intersection"]
    assert a["far_field_error"] < 1e-5 and plain["human.run_root.001"]["clearance_deg"] == 0.0
