"""Weights and attributes of mixed meshes (paper section 7)."""

import numpy as np
import pytest

from conftest import ASSETS, REAL_MIXES, ROOT, asset, mixed
from seams import seam_colours
from skinmixer.pipeline import mix
from skinmixer.skinning import pose

SAMPLES = ROOT / "sample_assets"
@pytest.fixture(scope="module", params=[pytest.param(n, marks=pytest.mark.slow) for n in sorted(REAL_MIXES)]
                + ["sample:centaur"])
def result(request):
    """The session's shared mix (read only): the real-asset ones, and the sample centaur."""
    from conftest import mixed_sample
    name = request.param
    return mixed_sample(name[len("sample:"):]) if name.startswith("sample:") else mixed(name)


def test_weights_are_valid(result):
    skin = result.model.skin
    n = (skin.weights > 0).sum(axis=1)
    assert n.min() >= 1 and n.max() <= 4
    assert np.abs(skin.weights.sum(axis=1) - 1).max() < 1e-6
    w = result.report["weights"]
    assert w["preserved_weight_l1"] == 0 and w["max_influences"] <= 4


def test_no_vertex_is_weighted_only_to_far_joints(result):
    """Each vertex's nearest influencing bone is within 3x its nearest bone overall (+ a voxel)."""
    m = result.model
    sk = m.skeleton
    P = sk.bind_matrices[:, :3, 3]
    kids = sk.children()
    segs, owner = [], []
    for j in range(sk.n_joints):
        for c in kids[j] or [j]:
            segs.append((P[j], P[c]))
            owner.append(j)
    segs, owner = np.array(segs), np.array(owner)
    a, b = segs[:, 0], segs[:, 1]
    ab = b - a
    V = m.mesh.positions
    t = np.clip(np.einsum("vsk,sk->vs", V[:, None] - a[None], ab) / np.maximum((ab * ab).sum(1), 1e-18), 0, 1)
    d = np.linalg.norm(V[:, None] - (a[None] + t[..., None] * ab[None]), axis=2)       # (V, S)
    nearest_any = d.min(axis=1)
    infl = np.zeros((len(V), sk.n_joints), dtype=bool)
    np.put_along_axis(infl, m.skin.joints, m.skin.weights > 0, axis=1)
    d_infl = np.where(infl[:, owner], d, np.inf).min(axis=1)
    h = result.report["mesh"]["voxel"]
    bad = d_infl > 3 * nearest_any + 2 * h
    assert bad.mean() < 0.01, bad.sum()


def test_left_out_joints_hand_their_weights_to_the_nearest_kept_joint(result):
    """Every input joint not in the output (removed, replaced, off the donated part) skins
    with the output joint of its nearest joint in the output, never with the bone map's
    guess: the mermaid's fish head had gone to the human's pole target."""
    from skinmixer.transfer import weight_map
    plan = result.plan
    for name, m in plan.models.items():
        sk = m.skeleton
        inside = {sk.names.index(o.joint) for origins in plan.origins for o in origins if o.model == name}
        target = weight_map(plan, name)
        kept_targets = {int(plan.bone_maps[name][0][j]) for j in inside}
        for j in range(sk.n_joints):
            if j in inside:
                assert target[j] == plan.bone_maps[name][0][j]
            elif inside:
                assert int(target[j]) in kept_targets, (name, sk.names[j], plan.skeleton.names[target[j]])


@pytest.mark.slow
def test_the_mermaid_tail_skin_follows_no_helper():
    """The game mermaid (a dolphin's tail on a humanoid with its legs removed): no vertex is
    weighted to an IK helper (a pole target), and the human's Death clip
    stretches its skin no more than 1.4x (2.0 when the junction took the cut-off fish head's
    weights through the bone map, onto the human's pole target)."""
    from conftest import mixed_still
    from real_mixes import GAME_MIXES
    from skinmixer.joint_names import role
    from skinmixer.metrics.animation import mesh_stretch
    r = mixed_still("mermaid")
    names = r.model.skeleton.names
    used = np.unique(r.model.skin.joints[r.model.skin.weights > 0])
    assert not [names[j] for j in used if role(names[j]) == "helper"]
    models, actions = GAME_MIXES["mermaid"]
    full = mix({"models": {k: dict(v, path=str(ASSETS / v["path"])) for k, v in models.items()}, "actions": actions,
                "animations": ["hum:CharacterArmature|Death"], "name": "mermaid"})
    assert mesh_stretch(full.model, full.model.clips[0]) < 1.4


def test_rest_pose_is_the_mesh_and_far_field_is_exact(result):
    m = result.model
    diag = np.linalg.norm(np.ptp(m.mesh.positions, axis=0))
    assert np.abs(pose(m) - m.mesh.positions).max() / diag < 1e-6
    for a in result.report["animations"]:
        assert a["far_field_error"] < 1e-5, a


def test_materials_and_uvs_are_carried(result):
    m = result.model
    mats = m.materials.materials
    assert mats[-1]["name"] == "junction"
    assert (m.mesh.face_material[: result.report["mesh"]["preserved_faces"]] >= -1).all()
    assert len(m.mesh.uvs) >= 1 and all(u.shape == (m.mesh.n_vertices, 2) for u in m.mesh.uvs)
    assert m.mesh.normals is not None and np.allclose(np.linalg.norm(m.mesh.normals, axis=1), 1, atol=1e-6)


def test_seam_vertices_have_the_colour_of_the_faces_around_them(result):
    """No white outline (issue 14): every seam vertex of the junction shows the colour the
    preserved faces show there, within 0.1."""
    seam, around = seam_colours(result.model)
    assert len(seam)
    diff = np.abs(result.model.mesh.colors[0][seam, :3] - around).max(axis=1)
    assert diff.max() < 0.1, (diff.max(), int((diff >= 0.1).sum()), len(seam))


def test_seam_colour_continues_into_the_junction(result):
    """The junction's baked colours one edge in from the seam stay near the seam's."""
    from skinmixer.geometry.edges import face_edges
    from skinmixer.metrics import junction_faces
    m = result.model
    seam, _ = seam_colours(result.model)
    on_seam = np.zeros(m.mesh.n_vertices, dtype=bool)
    on_seam[seam] = True
    e = face_edges(m.mesh.triangles[junction_faces(m)])
    pairs = e[on_seam[e[:, 0]] & ~on_seam[e[:, 1]]]
    assert len(pairs)
    col = m.mesh.colors[0][:, :3]
    diff = np.abs(col[pairs[:, 0]] - col[pairs[:, 1]]).max(axis=1)
    assert np.median(diff) < 0.12, np.median(diff)


@pytest.mark.slow
def test_morph_targets_survive_a_mix(tmp_path):
    """robot_expressive's face shapes ride along when its head is grafted (zero off the head)."""
    asset("robot_expressive")
    r = mix({"models": {"human": {"path": str(ASSETS / "mannequiny.glb")},
                        "robot": {"path": str(ASSETS / "robot_expressive.glb"), "scale": "auto"}},
             "actions": [{"op": "replace", "target": "human:neck_01", "source": "robot:Neck"}], "name": "robot_head"})
    names = [t.name for t in r.model.mesh.morph_targets]
    assert names == ["robot.Angry", "robot.Surprised", "robot.Sad"]
    moved = np.abs(r.model.mesh.morph_targets[0].positions).max(axis=1) > 0
    assert 0 < moved.sum() < 0.5 * r.model.mesh.n_vertices
    robot_clips = [c for c in r.model.clips if c.name.startswith("robot.")]
    assert robot_clips and all(c.morph_tracks for c in robot_clips)
    from skinmixer.gltf import write
    write(r.model, tmp_path / "rh.glb")
    from conftest import assert_valid
    assert_valid(tmp_path / "rh.glb")


def test_weight_map_takes_the_lowest_of_the_nearest_kept_joints():
    """weight_map on random trees against the brute force: each left-out joint takes the
    target of its nearest kept joint in tree hops, the lowest index on a tie; a joint cut off
    from every kept one keeps the bone map's guess."""
    from types import SimpleNamespace
    from skinmixer.transfer import weight_map
    rng = np.random.default_rng(5)
    for trial in range(30):
        J = int(rng.integers(2, 40))
        parents = np.array([-1] + [int(rng.integers(0, j)) if rng.random() > 0.1 else -1 for j in range(1, J)])
        inside = rng.random(J) < 0.3
        inside[int(rng.integers(J))] = True
        names = [f"j{j}" for j in range(J)]
        guess = rng.integers(0, 100, J)
        origins = [[SimpleNamespace(model="m", joint=names[j])] for j in np.nonzero(inside)[0]]
        plan = SimpleNamespace(models={"m": SimpleNamespace(skeleton=SimpleNamespace(names=names, parents=parents,
                                                                                     n_joints=J))},
                               bone_maps={"m": (guess, np.ones(J))}, origins=origins)
        adj = [set() for _ in range(J)]
        for j, p in enumerate(parents):
            if p >= 0:
                adj[j].add(int(p))
                adj[p].add(j)
        want = guess.copy()
        for j in np.nonzero(~inside)[0]:
            frontier, seen = {int(j)}, {int(j)}
            while frontier and not any(inside[k] for k in frontier):
                frontier = {n for k in frontier for n in adj[k]} - seen
                seen |= frontier
            hit = sorted(k for k in frontier if inside[k])
            if hit:
                want[j] = guess[hit[0]]
        assert np.array_equal(weight_map(plan, "m"), want), trial
