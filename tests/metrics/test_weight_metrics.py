"""Weight metrics measured on an output skin (skinmixer.metrics.weights)."""

import dataclasses

import numpy as np

from conftest import mixed_sample
from skinmixer.metrics.weights import weight_metrics
from skinmixer.model import Skin
from skinmixer.transfer import weight_map


def _inputs(r):
    return {n: r.plan.models[n] for n in r.surface.models}, {n: weight_map(r.plan, n) for n in r.surface.models}


def test_preserved_weights_are_the_sources():
    r = mixed_sample("centaur")
    w = weight_metrics(r.model, *_inputs(r))
    assert w == {"max_influences": 4, "max_sum_error": w["max_sum_error"], "preserved_weight_l1": 0.0}
    assert w["max_sum_error"] < 1e-12


def test_a_changed_preserved_weight_is_caught():
    r = mixed_sample("centaur")
    v = r.model.mesh.triangles[r.surface.face_model >= 0][0, 0]
    joints, weights = r.model.skin.joints.copy(), r.model.skin.weights.copy()
    joints[v] = np.roll(joints[v], 1)                      # the same weights on other joints
    bad = dataclasses.replace(r.model, skin=Skin(joints, weights))
    assert weight_metrics(bad, *_inputs(r))["preserved_weight_l1"] > 0.1
    weights[v] *= 1.5
    assert weight_metrics(dataclasses.replace(r.model, skin=Skin(joints, weights)))["max_sum_error"] > 0.4
