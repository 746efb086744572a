"""Presence: snapping, smoothing that keeps fixed values, morphological regularization."""

import numpy as np

from conftest import ROOT
from shapes import quad_grid
from skinmixer.gltf import read
from skinmixer.fusion.presence import model_presence, open_close, smooth_presence


def test_smoothing_keeps_snapped_values():
    V, F = quad_grid(6)
    p = np.clip(V[:, 0] / 6.0, 0, 1)
    p[0] = 0.01                                  # snaps to 0
    q = smooth_presence(p, F)
    assert q[0] == 0.0 and (q[V[:, 0] == 6] == 1.0).all() and (q[V[:, 0] == 0] == 0.0).all()
    inner = (V[:, 0] > 0) & (V[:, 0] < 6)
    assert np.all((q[inner] > 0) & (q[inner] < 1))


def test_open_close_removes_specks_and_fills_pinholes():
    V, F = quad_grid(8)
    sel = np.ones(len(F), dtype=bool)
    sel[40] = False                              # a pinhole
    allowed = np.ones(len(F), dtype=bool)
    out = open_close(sel, F, len(V), allowed)
    assert out[40]
    speck = np.zeros(len(F), dtype=bool)
    speck[10] = True
    assert not open_close(speck, F, len(V), allowed).any()


def test_secondary_components_are_decided_whole():
    m = read(ROOT / "sample_assets" / "humanoid.glb")
    geometry = np.ones(m.skeleton.n_joints, dtype=bool)
    for j in ("thigh.l", "calf.l", "foot.l", "toe.l", "thigh.r", "calf.r", "foot.r", "toe.r", "pelvis"):
        geometry[m.skeleton.index(j)] = False
    p = model_presence(m, geometry)
    # The skirt (weighted to pelvis and thighs) goes whole; the hat (head) stays whole.
    mat = {mm["name"]: i for i, mm in enumerate(m.materials.materials)}
    skirt = m.mesh.face_material == mat["skirt"]
    hat = m.mesh.face_material == mat["hat"]
    assert (p.decided[skirt] == 0).all() and (p.decided[hat] == 1).all()
    body = m.mesh.face_material == mat["shirt"]
    assert (p.decided[body] == -1).all()        # the body spans the cut: it is blended
