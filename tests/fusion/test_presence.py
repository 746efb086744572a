"""Presence: snapping, smoothing that keeps fixed values, the seam band, morphological regularization."""

import numpy as np

from conftest import ROOT
from shapes import quad_grid
from skinmixer.gltf import read
from skinmixer.fusion.presence import model_presence, narrow_presence, open_close, smooth_presence
from skinmixer.geometry.isoline import vertex_edge_length
from skinmixer.options import FusionParams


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
    # Closing never eats the border of a selection that ends where faces are not allowed.
    half = np.arange(len(F)) < len(F) // 2
    assert np.array_equal(open_close(half, F, len(V), half), half)


def test_open_close_is_the_morphology_of_the_face_graph():
    """Opening then closing by shared vertices, as the faces x faces graph (faces sharing a
    vertex, each its own neighbour) defines it, on random selections."""
    V, F = quad_grid(7)
    G = np.zeros((len(F), len(F)), dtype=bool)
    for i, f in enumerate(F):
        G[i] = np.isin(F, f).any(axis=1)
    rng = np.random.default_rng(6)
    for _ in range(20):
        sel, allowed = rng.random(len(F)) < 0.6, rng.random(len(F)) < 0.8
        erode = lambda s: s & ~(G @ ~s)                           # noqa: E731
        dilate = lambda s: s | ((G @ s) & allowed)                # noqa: E731
        opened = dilate(erode(sel))
        assert np.array_equal(open_close(sel, F, len(V), allowed), opened | erode(dilate(opened)))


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


def test_narrowing_puts_the_blend_in_a_band_around_the_half_line():
    """Weights blended over a whole region (presence 0 -> 1 over 20 edges) become a band
    ``width`` edges to each side of the 1/2 line; a blend already narrower stays as it is."""
    V, F = quad_grid(20)
    p = V[:, 0] / 20.0
    q = narrow_presence(p, F, V, 2.0)
    x = V[:, 0]
    edge = vertex_edge_length(V, F)[x == 10].max()      # 1.14: the grid's diagonals count
    band = (q > 0) & (q < 1)
    assert band.any() and np.all(np.abs(x[band] - 10) < 2 * edge)
    assert (q[np.abs(x - 10) >= 2 * edge] % 1 == 0).all()
    assert np.all((q >= 0.5) == (p >= 0.5))           # nothing changes side
    sharp = np.clip((V[:, 0] - 9.5) / 1.0, 0, 1)
    assert np.allclose(narrow_presence(sharp, F, V, 2.0), sharp, atol=1e-9)


def test_model_presence_narrows_only_blended_pieces():
    m = read(ROOT / "sample_assets" / "humanoid.glb")
    geometry = np.ones(m.skeleton.n_joints, dtype=bool)
    geometry[[m.skeleton.index(j) for j in ("upperarm.l", "lowerarm.l", "hand.l")]] = False
    wide = model_presence(m, geometry, params=FusionParams(junction_width=0))
    narrow = model_presence(m, geometry)
    assert np.array_equal(wide.decided, narrow.decided)
    fuzzy = lambda p: int(((p.presence > 0) & (p.presence < 1)).sum())   # noqa: E731
    assert 0 < fuzzy(narrow) <= fuzzy(wide)
    assert np.array_equal(wide.presence >= 0.5, narrow.presence >= 0.5)


def test_a_small_region_snapped_to_the_kept_side_is_blended_not_dropped():
    """An alpaca's tail is 36 of its 4,000 vertices: the one-piece mesh's presence varies
    less than a prop's weight noise (``secondary_variance``), and the piece went whole with
    the body it grows from, the tail with it. Faces snapped to the other side's presence
    make it span the cut; a stray vertex does not."""
    from types import SimpleNamespace
    V, F = quad_grid(20)

    def piece(kept):
        w = np.zeros(len(V))
        w[kept] = 1.0
        return SimpleNamespace(mesh=SimpleNamespace(positions=V.astype(float), triangles=F),
                               skin=SimpleNamespace(weight_on=lambda geometry: w))
    tail = np.nonzero((V[:, 0] <= 2) & (V[:, 1] <= 2))[0]          # 9 vertices, 8 faces at 1
    p = model_presence(piece(tail), None)
    assert p.presence.var() < FusionParams().secondary_variance
    assert (p.decided == -1).all()
    stray = model_presence(piece(tail[:1]), None)                    # one corner vertex: noise
    assert (stray.decided == 0).all()
