"""Signed fields: winding-number sign, presence at the closest point, the blend rules."""

import numpy as np

from skinmixer.fusion.field import ModelField, Samples, blend, grid, sample


def _sphere():
    from skinmixer.geometry.isosurface import isosurface
    pts, dims, _ = grid(-np.ones(3) * 1.3, np.ones(3) * 1.3, 0.08)
    return isosurface(np.linalg.norm(pts, axis=1) - 1.0, pts, dims)


def test_sign_and_presence():
    V, F = _sphere()
    f = ModelField("a", V, F, np.where(V[:, 0] > 0, 1.0, 0.0), np.arange(len(F)))
    Q = np.array([[0, 0, 0], [2, 0, 0], [0.9, 0, 0], [-0.9, 0, 0]])
    s = sample([f], Q)
    assert s.dist[0, 0] < 0 and s.dist[0, 1] > 0
    assert abs(s.dist[0, 1] - 1.0) < 0.01
    assert s.pres[0, 2] > 0.9 and s.pres[0, 3] < 0.1
    band = sample([f], Q, band=0.3)
    assert band.dist[0, 1] == 0.3 and band.dist[0, 0] == -0.3 and abs(band.dist[0, 2] - s.dist[0, 2]) < 1e-12


def test_banded_samples_ask_only_blocks_near_the_surface_with_the_same_values():
    """The band's block screen: every grid point within the band is asked, the far blocks
    are not, and the banded samples are those of asking every point."""
    from skinmixer.fusion.field import _within
    from skinmixer.geometry import native
    V, F = _sphere()
    pts, dims, _ = grid(-np.ones(3) * 2.0, np.ones(3) * 2.0, 0.05)
    band = 0.2
    ask = _within(pts, V, F, band)
    assert np.array_equal(_within(pts, V, F, band, grid_dims=dims), ask)     # the grid's blocks without a sort
    S = native.signed_distance(pts, V, F, native.SIGNED_DISTANCE_TYPE_FAST_WINDING_NUMBER,
                               lower_bound=-band, upper_bound=band)[0]
    assert np.isin(np.nonzero(np.isfinite(S))[0], ask).all() and len(ask) < 0.5 * len(pts)
    f = ModelField("a", V, F, np.clip(V[:, 0] + 0.5, 0, 1), np.arange(len(F)))
    a = sample([f], pts, band=band)
    assert np.array_equal(a.dist[0][np.isfinite(S)], S[np.isfinite(S)])
    assert set(np.unique(a.dist[0][~np.isfinite(S)])) == {-band, band}


def test_open_mesh_sign_closes_the_hole():
    V, F = _sphere()
    keep = ~(V[F][:, :, 2] > 0.8).all(axis=1)        # cut a cap off: an open mesh
    f = ModelField("a", V, F[keep], np.ones(len(V)), np.nonzero(keep)[0])
    s = sample([f], np.array([[0, 0, 0.5], [0, 0, 1.5]]))
    assert s.dist[0, 0] < 0 and s.dist[0, 1] > 0


def test_blend_rules():
    d = np.array([[-1.0, -1.0, 2.0, 1.0], [3.0, 3.0, -1.0, 1.0]])
    p = np.array([[1.0, 0.5, 0.5, 0.0], [0.2, 0.5, 0.5, 0.0]])
    s = Samples(d, p, np.zeros((2, 4), dtype=int), np.zeros((2, 4, 3)))
    replace = blend(s, np.zeros((2, 2), dtype=bool))
    assert replace[0] == -1.0                         # one side fully present: its distance exactly
    assert np.isclose(replace[1], 1.0) and np.isclose(replace[2], 0.5)   # Eq. 1
    assert replace[3] == 1.0                          # both absent: the mean
    union = blend(s, np.ones((2, 2), dtype=bool))
    assert np.array_equal(union, d.min(axis=0))


def test_three_models_blend_the_joined_pair_within_reach():
    # Model 0 (a body kept whole, far away, presence 1), 1 (the shoulder, fading) and 2 (the
    # donated arm, fading in); 1-2 and 0-1 are joined, 0-2 are not. At this point the arm
    # and the shoulder must blend by Eq. 1, not the far body with either of them.
    d = np.array([[5.0], [0.4], [-0.2]])
    p = np.array([[1.0], [0.3], [0.6]])
    s = Samples(d, p, np.zeros((3, 1), dtype=int), np.zeros((3, 1, 3)))
    linked = np.array([[0, 1, 0], [1, 0, 1], [0, 1, 0]], dtype=bool)
    eq1 = (0.3 * 0.4 + 0.6 * -0.2) / 0.9
    out = blend(s, np.zeros((3, 3), dtype=bool), reach=1.0, linked=linked)
    assert np.isclose(out[0], eq1)
    # Without reach the far body ranks first, and without partners it pairs with the arm.
    assert blend(s, np.zeros((3, 3), dtype=bool))[0] == 5.0
    assert not np.isclose(blend(s, np.zeros((3, 3), dtype=bool), reach=1.0)[0], 5.0)


def test_grid_layout_and_cap():
    pts, dims, h = grid(np.zeros(3), np.array([1.0, 2.0, 3.0]), 0.5)
    assert dims == (3, 5, 7) and len(pts) == 105 and np.allclose(pts[1] - pts[0], [0.5, 0, 0])
    pts, dims, h = grid(np.zeros(3), np.ones(3) * 10, 0.01, max_cells=10_000)
    assert np.prod(dims) <= 10_000 and h > 0.01


def test_far_signs_from_the_lattice_are_the_exact_signs():
    """The far voxels' sign from the coarse lattice (issue 17) is the winding number's at
    every far voxel, on a closed sphere and on one with a wide hole (where the winding number
    varies through the far region), and the lattice skips most of the exact evaluations."""
    from skinmixer.fusion.field import _far_inside
    from skinmixer.geometry import native
    V, F = _sphere()
    pts, dims, h = grid(-np.ones(3) * 2.5, np.ones(3) * 2.5, 0.04)
    band = 8 * h
    for T in (F, F[~(V[F][:, :, 2] > 0.5).all(axis=1)]):        # closed; a hole 1.7 wide
        S = native.signed_distance(pts, V, T, native.SIGNED_DISTANCE_TYPE_UNSIGNED,
                                   lower_bound=-band, upper_bound=band)[0]
        far = ~np.isfinite(S)
        exact = native.fast_winding_number(V, T, pts[far]) > 0.5
        calls = []
        real = native.fast_winding_number

        def counted(V_, F_, Q_):
            calls.append(len(Q_))
            return real(V_, F_, Q_)
        native.fast_winding_number = counted
        try:
            got = _far_inside(V, T, pts, far, dims, band)
        finally:
            native.fast_winding_number = real
        assert np.array_equal(got, exact)
        assert exact.any() and sum(calls) < 0.5 * far.sum(), (sum(calls), far.sum())


def test_presence_is_measured_wherever_the_blend_reads_it():
    """Far points whose presence presence_needed leaves out blend the same whatever that
    presence is: the same sign everywhere (marching cubes reads no more where no neighbour
    changes sign), the same value wherever some model's presence is needed."""
    from skinmixer.fusion.field import presence_needed
    rng = np.random.default_rng(8)
    band, n = 8.0, 4000
    for M, empty in ((1, None), (2, None), (2, 0), (2, 1), (3, None)):
        near = rng.random((M, n)) < 0.3
        dist = np.where(near, rng.uniform(-band, band, (M, n)), np.where(rng.random((M, n)) < 0.5, -band, band))
        if empty is not None:
            dist[empty] = np.inf
        pres = np.where(rng.random((M, n)) < 0.5, rng.integers(0, 2, (M, n)).astype(float), rng.random((M, n)))
        if empty is not None:
            pres[empty] = 0.0
        s = Samples(dist, pres, -np.ones((M, n), dtype=np.int64), np.zeros((M, n, 3)))
        need = presence_needed(dist, band)
        other = np.where(need | near, pres, rng.random((M, n)))
        if empty is not None:
            other[empty] = 0.0
        union = np.zeros((M, M), dtype=bool)
        for u in (union, ~np.eye(M, dtype=bool)):
            a = blend(s, u, 6.0)
            b = blend(Samples(dist, other, s.face, s.bary), u, 6.0)
            assert np.array_equal(np.sign(a), np.sign(b)), (M, empty)
            # One model, or one with no faces: the other's distance, to the bit, everywhere.
            read = need.any(axis=0) | (M == 1 or empty is not None)
            assert np.array_equal(a[read], b[read]), (M, empty)
