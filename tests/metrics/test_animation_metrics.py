"""Per-clip metrics (skinmixer.metrics.animation): contract 3's far field, with no fitting."""

import copy

import numpy as np
import pytest

from conftest import ROOT, mixed, mixed_sample
from skinmixer.metrics.animation import part_tops
from skinmixer.model import Track
from skinmixer.report import animation_section


def test_part_tops_climb_through_driven_joints_only():
    parents = np.array([-1, 0, 1, 2, 1, 4])
    driven = np.array([True, True, False, True, True, True])
    assert part_tops(parents, driven).tolist() == [0, 0, -1, 3, 0, 0]
    # With owners, a part of two models has a top in each: joints 4-5 are another model's.
    owner = ["fox", "fox", "man", "fox", "human", "human"]
    assert part_tops(parents, driven, owner).tolist() == [0, 0, -1, 3, 4, 4]


@pytest.mark.slow
def test_a_part_of_two_models_is_measured_in_each_models_frame():
    """The composite (fox body, human torso, cesium man's arm): in the man's clip0 the
    completed part is the fox and the human together. Measured from the fox's root, the
    human's joints had no top in their own model and read still in the source (their
    own frame), so local_jitter_ratio was 15.5 for a walk that is no jerkier than its
    sources; each model's joints are now measured from their own top (1.1)."""
    from conftest import mixed
    a = next(a for a in mixed("composite").report["animations"] if a["name"] == "man.clip0")
    assert a["local_jitter_ratio"] <= 2 and a["angular_jitter_ratio"] <= 2, a


@pytest.fixture(scope="module")
def centaur():
    return mixed_sample("centaur")


def test_far_field_is_float_noise_on_a_good_mix(centaur):
    assert max(a["far_field_error"] for a in centaur.report["animations"]) < 1e-6


def _errors_with_track(r, joint: str, path: str, value) -> dict:
    """Far-field errors of every clip after holding ``joint``'s ``path`` at ``value`` in
    human.wave (a copy of the mix)."""
    model = copy.deepcopy(r.model)
    clip = model.clip("human.wave")
    k = model.skeleton.index(joint)
    times = clip.tracks[0].times
    clip.tracks = [t for t in clip.tracks if not (t.joint == k and t.path == path)]
    clip.tracks.append(Track(k, path, times, np.tile(value, (len(times), 1))))
    return {a["name"]: a["far_field_error"] for a in animation_section(r.plan, r.surface, model)}


def test_an_offset_joint_is_a_far_field_error(centaur):
    """A joint of the clip's own part moved off its source: no rigid fit may hide it."""
    k = centaur.model.skeleton.index("lowerarm.l")
    errors = _errors_with_track(centaur, "lowerarm.l", "translation",
                                centaur.model.skeleton.translations[k] + [0.0, 0.05, 0.0])
    assert errors["human.wave"] > 1e-3
    assert errors["horse.walk"] < 1e-6               # the other clips are untouched


def test_a_part_turned_as_a_whole_is_a_far_field_error(centaur):
    """The whole human part turned about its top joint: the old rigid fit removed exactly this."""
    errors = _errors_with_track(centaur, "human_spine_02", "rotation", [0.0, np.sin(0.1), 0.0, np.cos(0.1)])
    assert errors["human.wave"] > 1e-3


def test_mesh_stretch_and_frozen_fraction():
    """A still clip is frozen and unstretched; a joint pulled away by a translation key
    stretches the skin between it and its parent."""
    from conftest import ROOT
    from skinmixer.gltf import read
    from skinmixer.metrics.animation import frozen_fraction, mesh_stretch
    from skinmixer.model import Clip
    m = read(ROOT / "sample_assets" / "humanoid.glb")
    times = np.linspace(0, 1, 31)
    k = m.skeleton.index("calf.l")
    still = Clip("still", [Track(k, "rotation", times, np.tile(m.skeleton.rotations[k], (31, 1)))])
    assert frozen_fraction(m, still, np.array([k])) == 1.0
    assert abs(mesh_stretch(m, still) - 1.0) < 1e-6
    pull = m.skeleton.translations[k] * (1 + np.linspace(0, 1, 31))[:, None]      # up to twice its rest offset
    pulled = Clip("pull", [Track(k, "translation", times, pull)])
    assert frozen_fraction(m, pulled, np.array([k])) == 0.0
    assert mesh_stretch(m, pulled) > 1.5


@pytest.mark.slow
def test_completed_parts_are_no_stiller_than_their_source_on_the_centaur():
    """Issue 15's frozen bound on the real centaur: in every clip the completed part is
    frozen in at most 0.1 more of the frames than it is in its own model's clips, and the
    source figure is the frame-weighted share over those clips."""
    from skinmixer.metrics.animation import frozen_fraction, source_frozen_fraction
    r = mixed("centaur")
    for a in r.report["animations"]:
        assert 0.0 <= a["source_frozen_fraction"] <= 1.0
        assert a["frozen_fraction"] <= a["source_frozen_fraction"] + 0.1, a["name"]
    plan = r.plan
    done = np.array([k for k in range(plan.skeleton.n_joints) if plan.drivers[k] != "fox"])   # in fox's clips
    human = plan.models["human"]
    js = np.array(sorted(human.skeleton.index(next(o.joint for o in plan.origins[k] if o.model == "human"))
                         for k in done))
    n = [len(c.tracks[0].times) - 1 for c in human.clips]
    expected = sum(k * frozen_fraction(human, c, js) for k, c in zip(n, human.clips)) / sum(n)
    assert source_frozen_fraction(plan, done, {}) == pytest.approx(expected)


@pytest.mark.slow
def test_far_field_holds_where_the_fused_joint_keeps_the_receivers_bone_frame():
    """A cesium leg on mannequiny: the fused thigh keeps mannequiny's rotated bone frame over
    the cesium leg's axis-aligned one. The leg moves exactly as in cesium's own clip, and the
    far field says so (it read 0.57 of the diagonal when it used the joints' world frames)."""
    from conftest import ASSETS, asset
    from real_mixes import ALL_MIXES
    from skinmixer.pipeline import mix
    models, actions = ALL_MIXES["leg_swap"]
    for spec in models.values():
        asset(spec["path"][:-4])
    r = mix({"models": {k: dict(v, path=str(ASSETS / v["path"])) for k, v in models.items()}, "actions": actions,
             "animations": ["man:clip0"], "name": "leg_swap"})
    k = r.plan.skeleton.index("thigh.l")
    src = r.plan.models["man"]
    turned = r.plan.skeleton.bind_matrices[k][:3, :3] @ src.skeleton.bind_matrices[src.skeleton.index("leg_joint_L_1")][:3, :3].T
    assert np.degrees(np.arccos(np.clip((np.trace(turned) - 1) / 2, -1, 1))) > 90
    (a,) = r.report["animations"]
    assert a["name"] == "man.clip0" and a["far_field_error"] < 1e-5
    assert not any(w["code"] == "far_field" for w in r.report["warnings"])


def _driven(plan, name):
    return np.array([plan.drivers[k] == name and any(o.model == name for o in plan.origins[k])
                     for k in range(plan.skeleton.n_joints)])


def _motion_with(r, clip_name, change):
    """part_motion of ``clip_name`` of a copy of the mix after ``change(clip, completed joints)``."""
    from skinmixer.metrics.animation import part_motion
    model = copy.deepcopy(r.model)
    clip = model.clip(clip_name)
    driven = _driven(r.plan, clip_name.split(".")[0])
    change(clip, np.nonzero(~driven)[0])
    diag = float(np.linalg.norm(np.ptp(model.mesh.positions, axis=0)))
    return part_motion(r.plan, model, clip, driven, diag, {})


def test_part_motion_sees_a_frozen_part_noise_and_not_a_bounce(centaur):
    """Contract 3's part-frame figures: a completed part held still has no activity; jitter on
    its local rotations raises the angular and local jitter; the whole body bounced by its
    root moves the part's joints globally but not in its top joint's frame."""
    base = _motion_with(centaur, "horse.walk", lambda c, ks: None)
    assert 0.3 < base["activity_ratio"] < 3 and base["driver_activity"] == pytest.approx(1.0, abs=0.3)

    def freeze(clip, ks):
        for t in clip.tracks:
            if t.joint in ks and t.path == "rotation":
                t.values[:] = t.values[0]
    frozen = _motion_with(centaur, "horse.walk", freeze)
    assert frozen["activity_ratio"] < 0.02 and frozen["angular_jitter_ratio"] < 0.02

    def shake(clip, ks):
        rng = np.random.default_rng(0)
        for t in clip.tracks:
            if t.joint in ks and t.path == "rotation":
                q = t.values + rng.normal(0, 0.02, t.values.shape)
                t.values[:] = q / np.linalg.norm(q, axis=1, keepdims=True)
    shaken = _motion_with(centaur, "horse.walk", shake)
    assert shaken["angular_jitter_ratio"] > 3 * base["angular_jitter_ratio"]
    assert shaken["local_jitter_ratio"] > 2 * base["local_jitter_ratio"]

    def bounce(clip, ks):
        times = clip.tracks[0].times
        rest = centaur.model.skeleton.translations[0]
        clip.tracks = [t for t in clip.tracks if not (t.joint == 0 and t.path == "translation")]
        clip.tracks.append(Track(0, "translation", times.copy(),
                                 rest + np.outer(np.sin(np.arange(len(times)) * 2.0), [0, 0.05, 0])))
    bounced = _motion_with(centaur, "horse.walk", bounce)
    assert bounced["local_jitter_ratio"] == pytest.approx(base["local_jitter_ratio"], rel=1e-6)


@pytest.mark.slow
def test_a_part_rigid_in_its_source_reads_finite_jitter():
    """The fox's head on a human (anthro_fox): in the fox's clips the head never moves in its
    neck's frame, so the source's positional jitter is zero and the output's is float noise
    (1e-9 of the diagonal). That is no motion, not an infinite ratio."""
    from conftest import ASSETS, asset
    from real_mixes import ALL_MIXES
    from skinmixer.pipeline import mix
    models, actions = ALL_MIXES["anthro_fox"]
    for spec in models.values():
        asset(spec["path"][:-4])
    r = mix({"models": {k: dict(v, path=str(ASSETS / v["path"])) for k, v in models.items()}, "actions": actions,
             "animations": ["human:idle_root.001", "human:run_root.001"], "name": "anthro_fox"})
    assert len(r.report["animations"]) == 2
    for a in r.report["animations"]:
        assert a["local_jitter_ratio"] <= 2 and np.isfinite(a["angular_jitter_ratio"]), a


def test_feet_and_their_figures():
    """Contract 3's feet (issue 16): the sample humanoid's feet are its two lowest chain ends;
    the completed horse legs of the sample centaur slide in contact about as the human's own
    feet do when it walks, and sinking the body shows as foot_below_ground."""
    from skinmixer.gltf import read
    from skinmixer.metrics.animation import feet, foot_figures
    h = read(ROOT / "sample_assets" / "humanoid.glb")
    f = feet(h.skeleton, np.arange(h.skeleton.n_joints))
    names = sorted(h.skeleton.names[j] for j in f)
    assert len(names) == 2 and names[0].endswith(".l") and names[1].endswith(".r"), names
    r = mixed_sample("centaur")
    diag = float(np.linalg.norm(np.ptp(r.model.mesh.positions, axis=0)))
    base = {a["name"]: a for a in r.report["animations"]}
    assert base["horse.walk"]["foot_slide"] == 0.0          # the human torso has no feet
    assert abs(base["human.idle"]["foot_slide"]) < 0.05 and base["human.idle"]["foot_below_ground"] < 0.01
    # The whole body lowered by 5 % of the diagonal in human.idle: every foot goes as deep.
    model = copy.deepcopy(r.model)
    clip = model.clip("human.idle")
    times = clip.tracks[0].times
    rest = model.skeleton.translations[0]
    clip.tracks = [t for t in clip.tracks if not (t.joint == 0 and t.path == "translation")]
    clip.tracks.append(Track(0, "translation", times.copy(), np.tile(rest - [0, 0.05 * diag, 0], (len(times), 1))))
    sunk = foot_figures(r.plan, model, clip, _driven(r.plan, "human"), diag, {})
    assert sunk["foot_below_ground"] == pytest.approx(base["human.idle"]["foot_below_ground"] + 0.05, abs=0.01)
