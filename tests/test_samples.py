"""Generated sample characters: valid, production-like, reproducible byte for byte."""

import json

import numpy as np
import pytest

from conftest import ROOT, assert_valid, tool_missing
from skinmixer.gltf import read
from skinmixer.info import model_info
from skinmixer.samples import RECIPES, generate
from skinmixer.skinning import pose
from skinmixer.geometry.edges import edge_counts, weld_by_position

SAMPLES = ROOT / "sample_assets"
NAMES = ["humanoid", "quadruped", "dolphin", "bird"]
CLIPS = {"humanoid": {"idle", "walk", "wave"}, "quadruped": {"idle", "walk", "gallop"}, "dolphin": {"swim"},
         "bird": {"idle", "flap"}}


@pytest.fixture(scope="module")
def regenerated(tmp_path_factory):
    out = tmp_path_factory.mktemp("samples")
    generate(out)
    return out


def test_generator_reproduces_committed_files(regenerated):
    for name in NAMES:
        assert (regenerated / f"{name}.glb").read_bytes() == (SAMPLES / f"{name}.glb").read_bytes(), name
    for name in RECIPES:
        assert (regenerated / f"{name}.mix.json").read_text() == (SAMPLES / f"{name}.mix.json").read_text()


def test_samples_validate():
    assert_valid(*[SAMPLES / f"{n}.glb" for n in NAMES])


@pytest.mark.parametrize("name", NAMES)
def test_sample_is_production_like(name):
    path = SAMPLES / f"{name}.glb"
    assert path.stat().st_size < 1_000_000
    m = read(path)
    assert {c.name for c in m.clips} == CLIPS[name]
    assert 2000 <= m.mesh.n_faces <= 15000
    assert m.mesh.uvs and m.mesh.normals is not None
    # Quad-dominant: consecutive triangle pairs share an edge (after welding UV seams).
    F = weld_by_position(m.mesh.positions)[m.mesh.triangles]
    shared = np.array([len(set(a) & set(b)) for a, b in zip(F[0::2], F[1::2])])
    assert (shared == 2).mean() > 0.9
    # Weights: 1-4 influences summing to 1, smooth (many vertices blend several joints).
    assert m.skin.max_influences <= 4
    assert np.allclose(m.skin.weights.sum(axis=1), 1.0, atol=1e-6)
    assert ((m.skin.weights > 0).sum(axis=1) >= 2).mean() > 0.3
    edges, _ = edge_counts(m.mesh.triangles)
    dense = m.skin.dense(m.skeleton.n_joints)
    assert np.abs(dense[edges[:, 0]] - dense[edges[:, 1]]).max() < 0.5    # no hard bone borders
    # Convention: metres, Y up, on the ground, facing +Z, the character's left on +X.
    rest = pose(m)
    assert abs(rest[:, 1].min()) < 1e-6
    head = m.skeleton.bind_matrices[m.skeleton.index("head"), :3, 3]
    centre = (rest.min(0) + rest.max(0)) / 2
    assert head[2] > centre[2] - 1e-6
    assert 0.5 < np.ptp(rest, axis=0).max() < 3.0
    # Every clip plays at 30 keys/s without NaN.
    for c in m.clips:
        for t in np.linspace(c.start, c.end, 9):
            assert np.isfinite(pose(m, c, t)).all()
        keys = max(t.times.size for t in c.tracks)
        assert (keys - 1) / c.duration == pytest.approx(30, rel=0.05)
        assert any(t.path == "rotation" for t in c.tracks)


def test_humanoid_has_awkward_parts():
    d = model_info(read(SAMPLES / "humanoid.glb"))
    assert d["mesh"]["open_boundary_loops"] >= 1      # the skirt and the hat's underside
    assert d["mesh"]["components"] >= 2               # hat and eyes are separate pieces
    assert 20 <= len(d["joints"]) <= 40
    assert any(c["channels"]["translation"] for c in d["clips"] if c["name"] == "walk")   # root motion


def test_recipes_reference_real_joints():
    for name, recipe in RECIPES.items():
        on_disk = json.loads((SAMPLES / f"{name}.mix.json").read_text())
        assert on_disk == recipe
        models = {k: read(SAMPLES / v["path"]) for k, v in recipe["models"].items()}
        for action in recipe["actions"]:
            for field in ("target", "source"):
                model, joint = action[field].split(":")
                assert joint in models[model].skeleton.names, (name, action[field])
        for model, spec in recipe["models"].items():
            for joint in spec.get("pose", {}):
                assert joint in models[model].skeleton.names


def test_contact_sheet_renders(tmp_path):
    """The offscreen renderer behind docs/samples.png draws the characters (not a blank frame)."""
    pytest.importorskip("moderngl")
    from PIL import Image

    from skinmixer.samples.sheet import contact_sheet
    try:
        contact_sheet([read(SAMPLES / "humanoid.glb")], tmp_path / "s.png", tile=128)
    except Exception as e:     # no EGL on this machine
        tool_missing(f"headless OpenGL unavailable: {e}")
    img = np.asarray(Image.open(tmp_path / "s.png").convert("RGB")).astype(int)
    background = np.array([237, 240, 245])
    drawn = (np.abs(img - background).sum(axis=2) > 30).mean()
    assert 0.02 < drawn < 0.5
