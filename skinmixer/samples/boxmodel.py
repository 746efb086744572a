"""Box modelling in code: quad tubes along splines, quad caps, extrusions from quad patches.

This is how a games artist builds a low-poly character: a torso tube, limbs extruded from
rectangular patches of its quads, every tube capped with a quad grid. Every surface is a
:class:`Grid` of vertex ids (periodic in columns for tubes), so any surface - tube wall or
cap - can be extruded from again (a neck from the torso's top cap, a thumb from a hand).
The result is all quads, with edge loops around every limb.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass
class Grid:
    """A quad surface: vertex ids (R, C); quads between neighbouring rows and columns.

    ``periodic`` grids (tube walls) wrap in columns. ``quads`` holds the builder's quad id
    of each cell, (R-1, C) if periodic else (R-1, C-1).
    """

    ids: np.ndarray
    quads: np.ndarray
    periodic: bool
    part: str
    axis: np.ndarray | None = None      # tube direction at the last ring (caps dome along it)


def catmull_rom(points: np.ndarray, samples: int) -> tuple[np.ndarray, np.ndarray]:
    """Centripetal-free uniform Catmull-Rom through ``points`` (K, 3), resampled by arc length.

    Returns
    -------
    P : (samples, 3) positions, T : (samples, 3) unit tangents.
    """
    p = np.asarray(points, dtype=np.float64)
    if len(p) == 2:
        p = np.array([p[0], (2 * p[0] + p[1]) / 3, (p[0] + 2 * p[1]) / 3, p[1]])
    ext = np.vstack([2 * p[0] - p[1], p, 2 * p[-1] - p[-2]])
    fine = []
    steps = 32
    for i in range(1, len(ext) - 2):
        p0, p1, p2, p3 = ext[i - 1:i + 3]
        t = np.linspace(0, 1, steps, endpoint=False)[:, None]
        fine.append(0.5 * ((2 * p1) + (-p0 + p2) * t + (2 * p0 - 5 * p1 + 4 * p2 - p3) * t ** 2
                           + (-p0 + 3 * p1 - 3 * p2 + p3) * t ** 3))
    fine.append(p[-1:])
    fine = np.vstack(fine)
    seg = np.linalg.norm(np.diff(fine, axis=0), axis=1)
    s = np.concatenate([[0], np.cumsum(seg)]) / max(seg.sum(), 1e-12)
    u = np.linspace(0, 1, samples)
    P = np.stack([np.interp(u, s, fine[:, k]) for k in range(3)], axis=1)
    T = np.gradient(P, axis=0)
    T /= np.linalg.norm(T, axis=1, keepdims=True)
    return P, T


def transport_frames(T: np.ndarray, n0: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Rotation-minimizing frames along tangents ``T`` (R, 3) starting from normal ``n0``.

    Returns N, B (R, 3) with N x B = T.
    """
    N = np.zeros_like(T)
    n = n0 - T[0] * (n0 @ T[0])
    N[0] = n / np.linalg.norm(n)
    for i in range(1, len(T)):
        n = N[i - 1] - T[i] * (N[i - 1] @ T[i])
        N[i] = n / np.linalg.norm(n)
    B = np.cross(T, N)
    return N, B


def _interp_profile(values, rows: int) -> np.ndarray:
    v = np.asarray(values, dtype=np.float64)
    if v.ndim == 1:
        v = v[:, None]
    x = np.linspace(0, 1, len(v))
    u = np.linspace(0, 1, rows)
    return np.stack([np.interp(u, x, v[:, k]) for k in range(v.shape[1])], axis=1)


class Builder:
    """Collects vertices and quads, with a part label per quad."""

    def __init__(self):
        self.points: list[np.ndarray] = []
        self.quads: list[tuple[int, int, int, int]] = []
        self.quad_part: list[str] = []
        self.alive: list[bool] = []
        self.quad_uv: list[np.ndarray] = []     # (4, 2) grid-normalized corner coordinates
        self.quad_grid: list[int] = []          # which grid (UV tile) each quad belongs to
        self.n_grids = 0
        self.n = 0

    def add_points(self, p: np.ndarray) -> np.ndarray:
        p = np.atleast_2d(np.asarray(p, dtype=np.float64))
        ids = np.arange(self.n, self.n + len(p))
        self.points.append(p)
        self.n += len(p)
        return ids

    def add_quad(self, a, b, c, d, part: str, uv=None, grid: int = -1) -> int:
        self.quads.append((int(a), int(b), int(c), int(d)))
        self.quad_part.append(part)
        self.alive.append(True)
        self.quad_uv.append(np.zeros((4, 2)) if uv is None else np.asarray(uv, dtype=np.float64))
        self.quad_grid.append(grid)
        return len(self.quads) - 1

    def flip(self, qid: int):
        a, b, c, d = self.quads[qid]
        self.quads[qid] = (a, d, c, b)
        self.quad_uv[qid] = self.quad_uv[qid][[0, 3, 2, 1]]

    @property
    def positions(self) -> np.ndarray:
        return np.vstack(self.points)

    def _grid_quads(self, ids: np.ndarray, periodic: bool, part: str, flip: bool) -> np.ndarray:
        R, C = ids.shape
        cols = C if periodic else C - 1
        span = C if periodic else C - 1
        g = self.n_grids
        self.n_grids += 1
        q = np.empty((R - 1, cols), dtype=np.int64)
        for i in range(R - 1):
            for k in range(cols):
                k1 = (k + 1) % C
                uv = np.array([[k, i], [k + 1, i], [k + 1, i + 1], [k, i + 1]], dtype=np.float64)
                uv /= [span, R - 1]
                q[i, k] = self.add_quad(ids[i, k], ids[i, k1], ids[i + 1, k1], ids[i + 1, k], part, uv, g)
                if flip:
                    self.flip(q[i, k])
        return q

    # -- primitives ---------------------------------------------------------------------------------
    def tube(self, path, radii, rings: int, n: int, part: str, normal=(1.0, 0.0, 0.0), shape=None) -> Grid:
        """A tube of ``rings`` rings of ``n`` vertices along a spline through ``path``.

        Parameters
        ----------
        path : (K, 3) control points
        radii : (K, 2) ellipse radii along the frame's N and B axes (or (K,) round)
        normal : initial N direction (angle 0 of every ring)
        shape : optional f(theta (n,)) -> (n,) radius multiplier (flattening, ridges)
        """
        P, T = catmull_rom(path, rings)
        N, B = transport_frames(T, np.asarray(normal, dtype=np.float64))
        r = _interp_profile(radii, rings)
        if r.shape[1] == 1:
            r = np.repeat(r, 2, axis=1)
        theta = 2 * np.pi * np.arange(n) / n
        m = shape(theta) if shape is not None else np.ones(n)
        pts = (P[:, None] + (r[:, 0:1, None] * (np.cos(theta) * m)[None, :, None]) * N[:, None]
               + (r[:, 1:2, None] * (np.sin(theta) * m)[None, :, None]) * B[:, None])
        ids = self.add_points(pts.reshape(-1, 3)).reshape(rings, n)
        return Grid(ids, self._grid_quads(ids, True, part, flip=False), True, part, T[-1])

    def cap(self, grid: Grid, end: str, a: int, b: int, dome: float, part: str, offset: int = 0) -> Grid:
        """Close the first (``end="start"``) or last ring of a tube with an a x b quad grid.

        The ring must have 2(a+b) vertices. Interior vertices come from a Coons patch of the
        ring, pushed outward by ``dome`` (a length) with a smooth bump.
        """
        ring = grid.ids[0 if end == "start" else -1]
        n = len(ring)
        if n != 2 * (a + b):
            raise ValueError(f"a {n}-vertex ring needs a + b = {n // 2}")
        ring = np.roll(ring, -offset)
        P = self.positions
        g = -np.ones((a + 1, b + 1), dtype=np.int64)
        border = ([(i, 0) for i in range(a)] + [(a, j) for j in range(b)]
                  + [(i, b) for i in range(a, 0, -1)] + [(0, j) for j in range(b, 0, -1)])
        for (i, j), vid in zip(border, ring):
            g[i, j] = vid
        pos = np.zeros((a + 1, b + 1, 3))
        mask = g >= 0
        pos[mask] = P[g[mask]]
        u = np.linspace(0, 1, a + 1)[:, None, None]
        v = np.linspace(0, 1, b + 1)[None, :, None]
        c0, c1 = pos[:, :1], pos[:, -1:]
        d0, d1 = pos[:1, :], pos[-1:, :]
        coons = ((1 - v) * c0 + v * c1 + (1 - u) * d0 + u * d1
                 - ((1 - u) * (1 - v) * pos[0, 0] + u * (1 - v) * pos[-1, 0]
                    + (1 - u) * v * pos[0, -1] + u * v * pos[-1, -1]))
        centre = P[ring].mean(axis=0)
        # Dome direction: away from the tube body.
        body = P[grid.ids[1 if end == "start" else -2]].mean(axis=0)
        axis = centre - body
        axis /= max(np.linalg.norm(axis), 1e-12)
        bump = (1 - (2 * u - 1) ** 2) * (1 - (2 * v - 1) ** 2)
        inner = coons + dome * bump * axis
        interior = ~mask
        g[interior] = self.add_points(inner[interior])
        q = self._grid_quads(g, False, part, flip=False)
        # Orient outward: the first quad's normal must point along the dome axis.
        P = self.positions
        qa = self.quads[q[0, 0]]
        nrm = np.cross(P[qa[1]] - P[qa[0]], P[qa[3]] - P[qa[0]])
        if np.dot(nrm, axis) < 0:
            for qid in q.ravel():
                self.flip(qid)
        return Grid(g, q, False, part, axis)

    def extrude(self, grid: Grid, rows: tuple[int, int], cols: tuple[int, int], path, radii,
                rings: int, part: str, blend_rings: int = 2, shape=None, normal=None) -> Grid:
        """Remove a block of quads from ``grid`` and grow a tube out of the hole.

        Parameters
        ----------
        rows, cols : vertex index ranges (r0, r1), (c0, c1) of the block; columns may wrap
            on periodic grids (c1 > C means modulo C)
        path : (K, 3) control points after the hole (the hole centre is prepended)
        radii : (K, 2) or (K,) radii at those points
        rings : rings after the hole
        blend_rings : rings over which the hole's shape turns into the ellipse
        normal : direction of the ellipse's first axis (default: towards the hole's first vertex)
        """
        r0, r1 = rows
        c0, c1 = cols
        C = grid.ids.shape[1]
        col = lambda c: c % C if grid.periodic else c
        loop = ([grid.ids[r0, col(c)] for c in range(c0, c1)] + [grid.ids[r, col(c1)] for r in range(r0, r1)]
                + [grid.ids[r1, col(c)] for c in range(c1, c0, -1)] + [grid.ids[r, col(c0)] for r in range(r1, r0, -1)])
        loop = np.array(loop)
        P = self.positions
        outward = np.zeros(3)
        for r in range(r0, r1):
            for c in range(c0, c1):
                qid = grid.quads[r, col(c)]
                a, b, _, d = self.quads[qid]
                outward += np.cross(P[b] - P[a], P[d] - P[a])
                self.alive[qid] = False
                grid.quads[r, col(c)] = -1
        outward /= np.linalg.norm(outward)
        hole = P[loop]
        centre = hole.mean(axis=0)
        area = 0.5 * np.sum(np.cross(hole - centre, np.roll(hole, -1, axis=0) - centre), axis=0)
        if area @ outward < 0:
            loop, hole = loop[::-1], hole[::-1]
        n = len(loop)
        pts = np.vstack([centre, np.asarray(path, dtype=np.float64)])
        Pc, T = catmull_rom(pts, rings + 1)
        # Start the spline along the surface normal so the limb leaves the body cleanly.
        T[0] = outward
        n0 = hole[0] - centre if normal is None else np.asarray(normal, dtype=np.float64)
        N, B = transport_frames(T, n0 - outward * (n0 @ outward))
        rel = hole - centre
        theta = np.unwrap(np.arctan2(rel @ B[0], rel @ N[0]))   # increasing: the loop winds about T
        uniform = theta[0] + 2 * np.pi * np.arange(n) / n
        r = _interp_profile(radii, rings)
        if r.shape[1] == 1:
            r = np.repeat(r, 2, axis=1)
        m = shape(uniform) if shape is not None else np.ones(n)
        ids = [loop]
        for j in range(1, rings + 1):
            s = min(1.0, j / max(blend_rings, 1))
            th = (1 - s) * theta + s * uniform
            ring = (Pc[j] + (r[j - 1, 0] * np.cos(th) * m)[:, None] * N[j]
                    + (r[j - 1, 1] * np.sin(th) * m)[:, None] * B[j])
            ids.append(self.add_points(ring))
        ids = np.stack(ids)
        return Grid(ids, self._grid_quads(ids, True, part, flip=False), True, part, T[-1])

    def block_near(self, grid: Grid, point, h: int, w: int) -> tuple[tuple[int, int], tuple[int, int]]:
        """The h x w block of live quads of ``grid`` whose centre is nearest ``point``."""
        P = self.positions
        R, C = grid.ids.shape
        cols = C if grid.periodic else C - w
        best, arg = np.inf, None
        for r in range(R - h):
            for c in range(cols):
                cells = [(rr, (cc % C) if grid.periodic else cc) for rr in range(r, r + h) for cc in range(c, c + w)]
                if any(grid.quads[cell] < 0 for cell in cells):
                    continue
                verts = [grid.ids[rr, (cc % C) if grid.periodic else cc]
                         for rr in range(r, r + h + 1) for cc in range(c, c + w + 1)]
                d = np.linalg.norm(P[verts].mean(axis=0) - point)
                if d < best:
                    best, arg = d, ((r, r + h), (c, c + w))
        if arg is None:
            raise ValueError("no free block of that size")
        return arg

    def shell(self, path, radii, rings: int, n: int, part: str, normal=(1.0, 0.0, 0.0), shape=None) -> Grid:
        """An open tube (both ends left open): skirts, sleeves, collars."""
        return self.tube(path, radii, rings, n, part, normal, shape)

    # -- output ----------------------------------------------------------------------------------------
    def live(self):
        """Live quads (Q, 4), their corner UVs (Q, 4, 2), grid ids (Q,) and part names."""
        keep = [i for i, ok in enumerate(self.alive) if ok]
        return (np.array([self.quads[i] for i in keep], dtype=np.int64), np.array([self.quad_uv[i] for i in keep]),
                np.array([self.quad_grid[i] for i in keep], dtype=np.int64), [self.quad_part[i] for i in keep])
