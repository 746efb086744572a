"""Preliminary positioning (paper section 4.1): rigid single grafts, smooth multiple grafts, poses."""

import numpy as np

from conftest import ROOT
from skinmixer.gltf import read
from skinmixer.normalize import normalize
from skinmixer.pipeline import load_models
from skinmixer.plan import _positioning_order, make_plan, position_donors, prepare_models
from skinmixer.posing import _tree_laplacian, apply_pose, propagate_translations
from skinmixer.recipe import parse_recipe
from skinmixer.skinning import pose

SAMPLES = ROOT / "sample_assets"


def _recipe(actions, models=None):
    return parse_recipe({"models": models or {"human": "humanoid.glb", "bird": "bird.glb"}, "actions": actions},
                        SAMPLES, "t")


def test_harmonic_propagation_on_a_chain():
    parents = np.array([-1, 0, 1, 2, 3])
    d = propagate_translations(parents, {0: np.zeros(3), 4: np.array([4.0, 0, 0])})
    assert np.allclose(d[:, 0], [0, 1, 2, 3, 4])
    one = propagate_translations(parents, {2: np.array([1.0, 2, 3])})
    assert np.allclose(one, [1, 2, 3])


def _prepared(rec):
    raw = {m: read(s.path) for m, s in rec.models.items()}
    before = prepare_models(rec, raw)
    after = position_donors(rec, before, _positioning_order(rec))
    return before, after


def test_single_graft_moves_donor_rigidly():
    rec = _recipe([{"op": "attach", "target": "human:pelvis", "source": "dog:tail_01"}],
                  {"human": "humanoid.glb", "dog": "quadruped.glb"})
    before, after = _prepared(rec)
    shift = after["dog"].mesh.positions - before["dog"].mesh.positions
    diag = np.linalg.norm(np.ptp(before["dog"].mesh.positions, axis=0))
    assert np.abs(shift - shift[0]).max() / diag < 1e-9
    assert np.linalg.norm(shift[0]) > 0.1
    sk, hk = after["dog"].skeleton, after["human"].skeleton
    assert np.allclose(sk.bind_matrices[sk.index("tail_01"), :3, 3], hk.bind_matrices[hk.index("pelvis"), :3, 3])
    # Clips still pose the moved donor consistently: the rest pose is the moved bind pose.
    assert np.allclose(pose(after["dog"]), after["dog"].mesh.positions, atol=1e-9)


def test_two_grafts_deform_the_donor_smoothly():
    rec = _recipe([{"op": "attach", "target": "human:clavicle.l", "source": "bird:wing_01.l"},
                   {"op": "attach", "target": "human:clavicle.r", "source": "bird:wing_01.r"}])
    before, after = _prepared(rec)
    b, a, h = before["bird"].skeleton, after["bird"].skeleton, after["human"].skeleton
    for s in "lr":
        assert np.allclose(a.bind_matrices[a.index(f"wing_01.{s}"), :3, 3],
                           h.bind_matrices[h.index(f"clavicle.{s}"), :3, 3], atol=1e-12)
    d = a.bind_matrices[:, :3, 3] - b.bind_matrices[:, :3, 3]
    fixed = np.zeros(a.n_joints, dtype=bool)
    kids = a.children()
    for s in "lr":
        stack = [a.index(f"wing_01.{s}")]
        while stack:
            j = stack.pop()
            fixed[j] = True
            stack.extend(kids[j])
    residual = _tree_laplacian(a.parents) @ d
    assert np.abs(residual[~fixed]).max() < 1e-9           # free joints: mean of their neighbours
    assert np.ptp(d[fixed], axis=0).max() > 0.05            # the two wings moved differently: a deformation


def test_pose_rotates_and_becomes_rest():
    m = normalize(read(SAMPLES / "dolphin.glb"))
    posed = apply_pose(m, {"body": (-90.0, 0.0, 0.0)})
    sk = posed.skeleton
    head, tail = sk.bind_matrices[sk.index("head"), :3, 3], sk.bind_matrices[sk.index("tail_04"), :3, 3]
    assert head[1] - tail[1] > 0.8 and abs(head[2] - tail[2]) < 0.2      # upright: head above tail
    assert np.allclose(pose(posed), posed.mesh.positions, atol=1e-9)       # rest = bind after posing
    assert np.allclose(np.abs(sk.rotations[:, 3]), 1, atol=1e-9)
    assert np.isfinite(pose(posed, "swim", 0.4)).all()


def test_mermaid_plan_uses_the_pose():
    rec = parse_recipe(__import__("json").loads((SAMPLES / "mermaid.mix.json").read_text()), SAMPLES, "m")
    p = make_plan(rec, load_models(rec))
    fish = p.models["fish"].skeleton
    assert fish.bind_matrices[fish.index("head"), 1, 3] > fish.bind_matrices[fish.index("tail_04"), 1, 3]
