"""The one top-k weight capper (model.cap_influences) and its two callers: the transfer's
dense cap and the writer's JOINTS_0 / WEIGHTS_0."""

from __future__ import annotations

import numpy as np

from conftest import assert_valid
from gltf_builder import simple_skin
from skinmixer.gltf import read, write
from skinmixer.gltf.writer import _cap_weights
from skinmixer.model import Skin, cap_influences
from skinmixer.transfer import cap_weights


def test_all_zero_row_is_zero_not_nan():
    j, w = cap_influences(np.array([[3, 5], [1, 2]]), np.array([[0.0, 0.0], [0.25, 0.75]]))
    assert np.isfinite(w).all()
    assert np.array_equal(j, [[0, 0, 0, 0], [2, 1, 0, 0]])
    assert np.array_equal(w, [[0, 0, 0, 0], [0.75, 0.25, 0, 0]])


def test_ties_keep_the_lower_column_first():
    j, w = cap_influences(np.array([[7, 4, 9, 2]]), np.array([[0.25, 0.25, 0.25, 0.25]]), k=2)
    assert np.array_equal(j, [[7, 4]]) and np.allclose(w, [[0.5, 0.5]])
    j, w = cap_influences(np.array([[7, 4, 9]]), np.array([[0.2, 0.4, 0.4]]))
    assert np.array_equal(j, [[4, 9, 7, 0]])


def test_more_than_k_keeps_the_largest_renormalized():
    weights = np.array([[0.05, 0.3, 0.1, 0.25, 0.2, 0.1]])
    j, w = cap_influences(np.arange(10, 16)[None], weights)
    assert np.array_equal(j, [[11, 13, 14, 12]])      # 0.1 at columns 2 and 5: column 2 wins
    assert np.allclose(w, np.array([[0.3, 0.25, 0.2, 0.1]]) / 0.85)
    assert np.all(np.diff(w, axis=1) <= 0) and np.allclose(w.sum(axis=1), 1)


def test_min_weight_drops_small_and_equal_weights():
    weights = np.array([[0.5, 1e-6, 2e-6, 0.0], [1e-6, 1e-7, 0.0, 0.0]])
    j, w = cap_influences(np.array([[1, 2, 3, 4], [1, 2, 3, 4]]), weights, min_weight=1e-6)
    assert np.array_equal(j, [[1, 3, 0, 0], [0, 0, 0, 0]])
    assert np.allclose(w[0], [0.5 / (0.5 + 2e-6), 2e-6 / (0.5 + 2e-6), 0, 0])
    assert np.array_equal(w[1], [0, 0, 0, 0])


def test_negative_and_nan_weights_count_as_none():
    j, w = cap_influences(np.array([[1, 2, 3]]), np.array([[np.nan, -0.5, 0.5]]))
    assert np.array_equal(j, [[3, 0, 0, 0]]) and np.array_equal(w, [[1, 0, 0, 0]])


def test_transfer_cap_is_the_capper_on_dense_weights():
    rng = np.random.default_rng(3)
    W = rng.random((50, 9)) * (rng.random((50, 9)) < 0.6)
    W[:2] = 0.0
    W[1, :3] = [0.4, 0.4, 5e-7]
    skin = cap_weights(W)
    j, w = cap_influences(np.tile(np.arange(9), (50, 1)), W, 4, min_weight=1e-6)
    assert np.array_equal(skin.joints, j) and np.array_equal(skin.weights, w)
    assert np.array_equal(skin.weights[0], [0, 0, 0, 0]) and np.array_equal(skin.joints[1], [0, 1, 0, 0])


def test_writer_binds_a_weightless_vertex_to_joint_0():
    j, w = _cap_weights(np.array([[1, 1], [1, 0]]), np.array([[0.0, 0.0], [0.6, 0.4]]))
    assert w.dtype == np.float32 and np.isfinite(w).all()
    assert np.array_equal(j, [[0, 0, 0, 0], [1, 0, 0, 0]])
    assert np.array_equal(w[0], [1, 0, 0, 0]) and abs(w[1].astype(np.float64).sum() - 1) <= 2e-7


def _weightless_model(tmp_path):
    src = tmp_path / "s.glb"
    src.write_bytes(simple_skin().glb())
    m = read(src)
    V = m.mesh.n_vertices
    weights = np.tile([0.7, 0.3], (V, 1))
    weights[0] = 0.0
    m.skin = Skin(np.tile([1, 0], (V, 1)), weights)
    return m


def test_written_weightless_vertex_reads_back_bound_to_joint_0(tmp_path):
    write(_weightless_model(tmp_path), tmp_path / "o.glb")
    back = read(tmp_path / "o.glb")          # a NaN weight would be rejected here
    assert np.array_equal(back.skin.joints[0, :1], [0]) and back.skin.weights[0, 0] == 1.0
    assert np.allclose(back.skin.weights.sum(axis=1), 1)


def test_written_weightless_vertex_validates(tmp_path):
    write(_weightless_model(tmp_path), tmp_path / "o.glb")
    assert_valid(tmp_path / "o.glb")
