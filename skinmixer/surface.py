"""Surface fusion: one mesh M_R from the plan's inputs (paper section 6).

:func:`fuse` runs presence -> fusion region -> signed fields and their blend -> preserved
faces (presence 1 and on the blended surface, regularized) -> isosurface -> trim ->
stitch to the preserved cut loops -> birth records. Every threshold is a multiple of the
voxel size h = 0.8 x the smaller mean edge length of the inputs.
"""

from __future__ import annotations

import logging
import time
from dataclasses import dataclass, field

import igl
import numpy as np

from . import junction as J
from .errors import SkinmixerError
from .field import ModelField, Samples, blend, grid, sample
from .plan import Plan
from .presence import ModelPresence, model_presence, open_close
from .recipe import GRAFTS
from .remesh import face_pairs, folded_edges
from .topology import (border_loops, contact_bodies, edge_counts, face_components, simple_loops, vertex_normals,
                       weld_by_position)

log = logging.getLogger("skinmixer.surface")

VOXEL_FACTOR = 0.8      # voxel = 0.8 x the smaller mean edge length (paper section 6.1)
AGREE = 0.25            # a preserved face lies within 0.25 h of the blended surface
TRIM = 1.5              # the isosurface is cut 1.5 h away from the preserved faces
PAIR = 5.0              # loops further apart than 5 h are not partners
BAND = 8.0              # grid distances are exact within 8 h of each surface
STUB = 0.05             # a preserved piece under 5 % of its component's largest piece is dropped
REACH = 6.0             # with 3+ models, a pair within 6 h blends (see field.blend)


@dataclass
class Surface:
    """The blended mesh and where each of its parts comes from.

    Attributes
    ----------
    positions : (V, 3); triangles : (F, 3)
    models : model names, in plan order
    face_model : (F,) index into ``models``, -1 for junction faces
    face_source : (F,) source triangle index for preserved faces, -1 otherwise
    vertex_model, vertex_source : (V,) the same for vertices (preserved vertices are the
        source's own, UV-seam copies included)
    junction : Samples at every vertex (M, V): per model signed distance, presence at the
        closest point, closest source face and its barycentrics (the transfer stage blends
        attributes with them); meaningful for junction vertices
    stats : the report's ``mesh`` section and per-step timings
    """

    positions: np.ndarray
    triangles: np.ndarray
    models: list[str]
    face_model: np.ndarray
    face_source: np.ndarray
    vertex_model: np.ndarray
    vertex_source: np.ndarray
    junction: Samples
    stats: dict = field(default_factory=dict)


def _mean_edge(V: np.ndarray, F: np.ndarray) -> float:
    e = F[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2)
    return float(np.linalg.norm(V[e[:, 0]] - V[e[:, 1]], axis=1).mean()) if len(F) else 0.0


def _relations(plan: Plan, names: list[str]) -> tuple[np.ndarray, np.ndarray]:
    """(M, M) bool ``union`` (joined by attach or a union replace: ``min``) and ``linked``
    (joined by any graft)."""
    idx = {n: i for i, n in enumerate(names)}
    U = np.zeros((len(names), len(names)), dtype=bool)
    L = np.zeros_like(U)
    for a in plan.recipe.actions:
        if a.op in GRAFTS:
            i, j = idx[a.target.model], idx[a.source.model]
            L[i, j] = L[j, i] = True
            U[i, j] = U[j, i] = a.op == "attach" or a.blend == "union"
    return U, L


def preview(plan: Plan) -> Surface:
    """The paper's quick preview: the posed inputs' faces with presence >= 1/2, no fusion.

    Whole-decided components go as decided; every other face stays when the mean presence
    of its corners is at least 1/2. Seams stay open - this is for iterating on a recipe.
    """
    from .field import Samples

    names = list(plan.order)
    pos, tris, fm, fs, vm, vs = [], [], [], [], [], []
    off = 0
    for mi, n in enumerate(names):
        m = plan.models[n]
        p = model_presence(m, plan.geometry[n])
        keep = np.where(p.decided >= 0, p.decided == 1, p.face_presence().mean(axis=1) >= 0.5)
        used = np.unique(m.mesh.triangles[keep])
        remap = -np.ones(m.mesh.n_vertices, dtype=np.int64)
        remap[used] = off + np.arange(len(used))
        pos.append(m.mesh.positions[used])
        tris.append(remap[m.mesh.triangles[keep]])
        fm.append(np.full(int(keep.sum()), mi))
        fs.append(np.nonzero(keep)[0])
        vm.append(np.full(len(used), mi))
        vs.append(used)
        off += len(used)
    V = np.vstack(pos)
    M = len(names)
    empty = Samples(np.zeros((M, len(V))), np.zeros((M, len(V))), -np.ones((M, len(V)), dtype=np.int64),
                    np.zeros((M, len(V), 3)))
    s = Surface(V, np.vstack(tris), names, np.concatenate(fm), np.concatenate(fs), np.concatenate(vm),
                np.concatenate(vs), empty)
    s.stats = {"preview": True, "vertices": len(V), "faces": len(s.triangles), "preserved_faces": len(s.triangles),
               "junction_faces": 0, "open_seam_edges": None, "timings_s": {}}
    return s


def fuse(plan: Plan, progress=None) -> Surface:
    """Build M_R from a plan (see the module docstring); ``progress(step, done, total)`` is
    called during the long steps."""
    t0 = time.perf_counter()
    timings = {}
    names = list(plan.order)
    models = [plan.models[n] for n in names]
    # 1. Presence, first without the region, to find the fuzzy faces that define it.
    pres = [model_presence(m, plan.geometry[n]) for n, m in zip(names, models)]
    fuzzy_pts = []
    for m, p in zip(models, pres):
        fp = p.face_presence()
        fuzzy = (p.decided < 0) & ~((fp == 1).all(1) | (fp == 0).all(1))
        fuzzy_pts.append(m.mesh.positions[m.mesh.triangles[fuzzy]].reshape(-1, 3))
    fuzzy_pts = np.vstack(fuzzy_pts)
    if len(fuzzy_pts) == 0:
        # Rigidly weighted inputs: fall back on the fused joints as the junction's centre.
        fuzzy_pts = np.array([plan.skeleton.bind_matrices[j, :3, 3] for j, o in enumerate(plan.origins) if len(o) > 1])
    edge = min(_mean_edge(m.mesh.positions, m.mesh.triangles) for m in models)
    h = VOXEL_FACTOR * edge
    lo, hi = fuzzy_pts.min(0), fuzzy_pts.max(0)
    # A coarse mesh (rigged_simple: 2.2-unit edges around a radius-1 cylinder) would get a
    # voxel too big to resolve the part at all: at least 5 voxels across the fuzzy region's
    # thinnest side, never less than a quarter of the paper's voxel.
    h = min(h, max(float((hi - lo).min()) / 5, h / 4))
    margin = max(4 * h, 0.15 * float(np.linalg.norm(hi - lo)))
    region = (lo - margin, hi + margin)
    pres = [model_presence(m, plan.geometry[n], region) for n, m in zip(names, models)]
    timings["presence"] = time.perf_counter() - t0
    # 2. Fields of the parts that can appear.
    t = time.perf_counter()
    union, linked = _relations(plan, names)
    fields = []
    for i, (n, m, p) in enumerate(zip(names, models, pres)):
        # A model joined only by unions (an attached part) enters the min with the part it
        # keeps (presence >= 1/2); a faint fringe would otherwise bulge out of the receiver.
        only_union = linked[i].any() and not (linked[i] & ~union[i]).any()
        fmax = p.face_presence().max(axis=1)
        use = (p.decided < 0) & ((fmax >= 0.5) if only_union else (fmax > 0))
        fields.append(ModelField(n, m.mesh.positions, p.tris[use], p.presence, np.nonzero(use)[0]))
    pts, dims, h_grid = grid(region[0], region[1], h)
    if h_grid > h:
        # The grid was coarsened to stay within its cell budget: every later threshold is
        # relative to the voxel actually used, or trims and loop pairing work at a scale
        # the isosurface cannot resolve.
        log.info("fusion grid coarsened: voxel %.4g instead of %.4g", h_grid, h)
        h = h_grid
    samples = sample(fields, pts, band=BAND * h)
    delta = blend(samples, union, REACH * h, linked)
    timings["field"] = time.perf_counter() - t
    # 3. Preserved faces.
    t = time.perf_counter()
    keep = []
    for m, p in zip(models, pres):
        keep.append(_preserved(m, p, fields, union, linked, region, h))
    timings["faces"] = time.perf_counter() - t
    # 4. Isosurface, trimmed off the preserved faces.
    t = time.perf_counter()
    MV, MF = J.isosurface(delta, pts, dims)
    # Trim against the blended bodies' preserved faces only: pieces kept whole (props,
    # separate armour) have no cut loop, so the junction must not be cut open near them.
    PV, PF = _preserved_soup(models, [k & (p.decided < 0) for k, p in zip(keep, pres)])
    SV, SF = MV, MF
    if len(SF) and len(PF):
        d2, I, _ = igl.point_mesh_squared_distance(SV, PV, PF)
        # Only where the isosurface runs along a preserved surface facing the same way
        # does it duplicate it; a part lying over another (a wing root along an arm) faces
        # it and must stay, or the trim slits the junction open lengthwise.
        vn = vertex_normals(SV, SF)
        fn = J.face_normals(PV, PF)
        facing = (vn * fn[I]).sum(axis=1) < 0
        SV, SF = J.trim(SV, SF, np.where(facing, np.sqrt(d2) - 0.25 * h, np.sqrt(d2) - TRIM * h))
    timings["isosurface"] = time.perf_counter() - t
    # 5. Stitch, then remesh the junction with a graded sizing field and pair it into quads.
    t = time.perf_counter()
    # The junction: only components that reach a cut loop; then open holes for lone loops.
    cut = _cut_loops(models, pres, keep)
    if len(SF) and (cut or any((k & (p.decided < 0)).any() for k, p in zip(keep, pres))):
        # (With nothing of the blended bodies preserved - a part too coarse or too thin
        # for any face to survive - the field's surface is all there is: keep it whole.)
        anchors = [models[mi].mesh.positions[loop] for mi, loop in cut]
        SV, SF = J.keep_near(SV, SF, np.vstack(anchors) if anchors else np.zeros((0, 3)), 4 * h)
    keep, SF, holes = _open_lone_loops(models, pres, keep, cut, SV, SF, h)
    out = _stitch(plan, names, models, pres, keep, SV, SF, h, holes)
    if not len(out.triangles):
        raise SkinmixerError(f"{plan.recipe.name}: the mix keeps no geometry (every face of the kept parts was "
                             "blended away and the fused surface is empty); check the recipe's joints")
    timings["stitch"] = time.perf_counter() - t
    t = time.perf_counter()
    _remesh_junction(out, MV, MF, h, progress)
    timings["remesh"] = time.perf_counter() - t
    t = time.perf_counter()
    out.junction = sample(fields, out.positions)
    timings["birth"] = time.perf_counter() - t
    out.stats.update(mesh_stats(out, models, pres, h))
    out.stats["voxel"] = h
    out.stats["grid"] = list(dims)
    timings["total"] = time.perf_counter() - t0
    out.stats["timings_s"] = {k: round(v, 4) for k, v in timings.items()}
    return out


def _loop_lengths(s: Surface) -> tuple[np.ndarray, np.ndarray]:
    """Preserved border vertices of the junction and the mean length of their border edges."""
    junction = s.face_model < 0
    F = s.triangles[junction]
    e = np.sort(F[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2), axis=1)
    edges, counts = np.unique(e, axis=0, return_counts=True)
    border = edges[counts == 1]
    length = np.linalg.norm(s.positions[border[:, 0]] - s.positions[border[:, 1]], axis=1)
    verts = np.unique(border)
    acc = np.zeros(len(s.positions))
    cnt = np.zeros(len(s.positions))
    np.add.at(acc, border.ravel(), np.repeat(length, 2))
    np.add.at(cnt, border.ravel(), 1)
    return verts, acc[verts] / np.maximum(cnt[verts], 1)


def _sizing(s: Surface, h: float):
    """The local input edge length as a function of position.

    Every seam loop carries the length of its border edges near each point; the loops
    are blended by inverse squared distance (one weight per loop, not per vertex, or a
    finely tessellated loop would outvote a coarse one), so the target grades from one
    side's resolution to the other's.
    """
    from scipy.spatial import cKDTree

    bverts, blen = _loop_lengths(s)
    if not len(bverts):
        return lambda q: np.full(len(q), h / VOXEL_FACTOR)
    junction = s.triangles[s.face_model < 0]
    e = np.sort(junction[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2), axis=1)
    edges, counts = np.unique(e, axis=0, return_counts=True)
    border = edges[counts == 1]
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components
    idx = {v: k for k, v in enumerate(bverts)}
    a = np.array([idx[v] for v in border[:, 0]])
    b = np.array([idx[v] for v in border[:, 1]])
    _, label = connected_components(coo_matrix((np.ones(len(a)), (a, b)), shape=(len(bverts),) * 2), directed=False)
    loops = [(cKDTree(s.positions[bverts[label == c]]), blen[label == c]) for c in np.unique(label)]

    def f(q):
        num = np.zeros(len(q))
        den = np.zeros(len(q))
        for tree, lengths in loops:
            d, i = tree.query(q)
            w = 1.0 / (d ** 2 + (0.1 * h) ** 2)
            num += w * lengths[i]
            den += w
        return np.clip(num / den, 0.5 * h, None)
    return f


def _remesh_junction(s: Surface, MV: np.ndarray, MF: np.ndarray, h: float, progress=None):
    """Remesh the junction faces in place (preserved vertices fixed), then pair into quads."""
    from .remesh import pair_quads, remesh, unfold

    junction = s.face_model < 0
    if not junction.any():
        s.stats["quad_pairs"] = 0
        return
    n_pres = int((s.vertex_model >= 0).sum())
    JF = s.triangles[junction]
    local, JF_local = np.unique(JF, return_inverse=True)
    JF_local = JF_local.reshape(-1, 3)
    JV = s.positions[local]
    fixed = local < n_pres
    sizing = _sizing(s, h)

    def project(q):
        # Onto the blended shape; a cap far from it (an unpaired loop) just relaxes, or
        # everything there would land on one nearest point.
        # Nine tenths of the way only: two points whose nearest feature is the same mesh
        # corner must not land on one position.
        d2, _, C = igl.point_mesh_squared_distance(q, MV, MF)
        return np.where((d2 < (1.5 * h) ** 2)[:, None], q + 0.9 * (C - q), q)

    # Edges of the preserved mesh between two seam vertices must not be created again -
    # matched by position, since a preserved face may use a UV-seam copy of a seam vertex.
    canon = weld_by_position(s.positions)
    copies: dict[int, list[int]] = {}
    for k, c in enumerate(canon[local].tolist()):
        copies.setdefault(c, []).append(k)
    pe = canon[s.triangles[~junction][:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2)]
    pe = pe[np.isin(pe, list(copies)).all(axis=1)]
    forbidden = {tuple(sorted((x, y))) for p, q in pe.tolist() for x in copies[p] for y in copies[q] if x != y}
    RV, RF, _, info = remesh(JV, JF_local, fixed, sizing, project if len(MF) else None, forbidden=forbidden,
                             progress=(lambda d, t: progress("remesh", d, t)) if progress else None)
    used = info["used"]
    # Map back: surviving original locals keep their global ids; new vertices are appended.
    glob = np.empty(len(used), dtype=np.int64)
    old = used < len(local)
    glob[old] = local[used[old]]
    n_new = int((~old).sum())
    start = len(s.positions)
    glob[~old] = start + np.arange(n_new)
    positions = np.vstack([s.positions, RV[~old]])
    positions[glob[old]] = RV[old]          # junction vertices moved; preserved ones did not
    newF = glob[RF]
    free = np.zeros(len(positions), dtype=bool)
    free[glob] = True
    free[: n_pres] = False
    positions = unfold(positions, np.vstack([s.triangles[~junction], newF]), free)
    pairs = pair_quads(positions, newF)
    paired = np.zeros(len(newF), dtype=bool)
    order = []
    for a, b in pairs:
        order += [a, b]
        paired[[a, b]] = True
    order += list(np.nonzero(~paired)[0])
    newF = newF[order]
    T = np.vstack([s.triangles[~junction], newF])
    keepF = ~junction
    s.face_model = np.concatenate([s.face_model[keepF], np.full(len(newF), -1)])
    s.face_source = np.concatenate([s.face_source[keepF], np.full(len(newF), -1)])
    # Drop vertices no face uses any more (collapsed junction vertices).
    used_v, T = np.unique(T, return_inverse=True)
    s.triangles = T.reshape(-1, 3)
    vm = np.concatenate([s.vertex_model, np.full(n_new, -1)])
    vs = np.concatenate([s.vertex_source, np.full(n_new, -1)])
    s.positions, s.vertex_model, s.vertex_source = positions[used_v], vm[used_v], vs[used_v]
    s.stats["quad_pairs"] = len(pairs)
    s.stats["remesh_ops"] = {k: v for k, v in info.items() if k != "used"}


def _preserved(m, p: ModelPresence, fields, union, linked, region, h) -> np.ndarray:
    """(F,) bool faces of one model kept verbatim."""
    fp = p.face_presence()
    whole = p.decided == 1
    cand = (p.decided < 0) & (fp >= 1.0).all(axis=1)
    V = m.mesh.positions
    tri = m.mesh.triangles
    inside = ((V[tri] >= region[0]) & (V[tri] <= region[1])).all(axis=2).any(axis=1)
    test = cand & inside
    ok = cand.copy()
    near = cand.copy()
    if test.any():
        idx = np.nonzero(test)[0]
        a, b, c = V[tri[idx, 0]], V[tri[idx, 1]], V[tri[idx, 2]]
        q = np.concatenate([a, b, c, (a + b) / 2, (b + c) / 2, (c + a) / 2, (a + b + c) / 3])
        d = np.abs(blend(sample(fields, q), union, REACH * h, linked)).reshape(7, -1).max(axis=0)
        ok[idx] = d <= AGREE * h
        near[idx] = d <= 1.0 * h
    sel = open_close(ok, p.tris, len(p.canon), near) & cand
    return _drop_stubs(sel, p) | whole


def _drop_stubs(sel: np.ndarray, p: ModelPresence) -> np.ndarray:
    """Drop the small pieces a cut leaves behind: a fin tip whose root was blended away
    would float beside the junction. Pieces of the selection under STUB x the largest
    piece's face count go; separate input components are not pieces of one another."""
    if not sel.any():
        return sel
    comp = face_components(p.tris[sel], len(p.canon))
    idx = np.nonzero(sel)[0]
    out = sel.copy()
    for c in np.unique(p.component[idx]):          # per input component
        in_c = p.component[idx] == c
        sizes = np.bincount(comp[in_c])
        small = sizes < STUB * sizes.max()
        out[idx[in_c][small[comp[in_c]]]] = False
    return out


def _preserved_soup(models, keep):
    V, F, off = [], [], 0
    for m, k in zip(models, keep):
        V.append(m.mesh.positions)
        F.append(m.mesh.triangles[k] + off)
        off += len(m.mesh.positions)
    return np.vstack(V), np.vstack(F).astype(np.int64)


def _cut_loops(models, pres, keep) -> list[tuple[int, np.ndarray]]:
    """(model index, welded vertex ids in winding order) of every border loop of the
    blended bodies' preserved faces that the fusion cut (input open borders excluded)."""
    out = []
    for mi, (m, p, k) in enumerate(zip(models, pres, keep)):
        full_edges, counts = edge_counts(p.tris)
        input_border = {tuple(e) for e in full_edges[counts == 1].tolist()}
        for loop in border_loops(p.tris[k & (p.decided < 0)]):
            edges = [tuple(sorted((int(loop[i]), int(loop[(i + 1) % len(loop)])))) for i in range(len(loop))]
            if not all(e in input_border for e in edges):     # an input open border (sleeve, skirt) stays open
                out += [(mi, x) for x in simple_loops(loop)]
    return out


def _open_lone_loops(models, pres, keep, cut, SV, SF, h):
    """Open a hole for every loop that has no partner, where the surface it faces allows.

    A junction loop with no cut loop near it ends against a receiver that the attached
    part only touches (a tail on a back): the receiver's faces under it are removed. A cut
    loop with no junction loop faces a junction piece that ended short (a thin part lost
    between voxels): that piece's faces under it are removed. A junction piece joined to
    nothing is dropped. The stitch then pairs the
    new holes like any other. ``cut`` is :func:`_cut_loops` of ``keep``. Returns the new
    keep masks, junction faces and hole count.
    """
    L_pts = [models[mi].mesh.positions[loop] for mi, loop in cut]
    C_loops = [x for loop in border_loops(SF) for x in simple_loops(loop)] if len(SF) else []
    _, lone_l, lone_c = J.pair_loops(L_pts, [SV[c] for c in C_loops], h / 2, PAIR * h)
    keep = [k.copy() for k in keep]
    holes = 0
    opened: set[int] = set()
    for j in lone_c:
        best = None
        for mi, (m, p) in enumerate(zip(models, pres)):
            faces = np.nonzero(keep[mi] & (p.decided < 0))[0]
            patch = J.shadow(m.mesh.positions, p.tris[faces], SV[C_loops[j]], 3 * h, h)
            if patch.any():
                d = float(np.linalg.norm(m.mesh.positions[p.tris[faces[patch]]].mean(axis=(0, 1)) - SV[C_loops[j]].mean(0)))
                if best is None or d < best[0]:
                    best = (d, mi, faces[patch])
        if best is not None:
            keep[best[1]][best[2]] = False
            holes += 1
            opened.add(j)
    # A junction piece none of whose loops has a partner or a hole is a speck the trim left
    # near a preserved surface: drop it rather than cap it.
    if len(SF):
        comp = face_components(SF, len(SV))
        vcomp = np.full(len(SV), -1)
        vcomp[SF.ravel()] = np.repeat(comp, 3)
        joined = {int(vcomp[C_loops[j][0]]) for j in range(len(C_loops)) if j not in lone_c or j in opened}
        loose = {int(vcomp[C_loops[j][0]]) for j in lone_c} - joined
        if loose:
            SF = SF[~np.isin(comp, list(loose))]
    for i in lone_l:
        patch = J.shadow(SV, SF, L_pts[i], PAIR * h, h)
        if patch.any():
            SF = SF[~patch]
            holes += 1
    return keep, SF, holes


def _stitch(plan, names, models, pres, keep, SV, SF, h, holes=0) -> Surface:
    # Output vertices: every preserved face's vertices (source ids kept, UV copies included).
    pos, tris, fmodel, fsrc, vmodel, vsrc = [], [], [], [], [], []
    welded_to_out: list[dict] = []
    off = 0
    for mi, (m, p, k) in enumerate(zip(models, pres, keep)):
        used = np.unique(m.mesh.triangles[k])
        remap = -np.ones(m.mesh.n_vertices, dtype=np.int64)
        remap[used] = off + np.arange(len(used))
        pos.append(m.mesh.positions[used])
        vmodel.append(np.full(len(used), mi))
        vsrc.append(used)
        tris.append(remap[m.mesh.triangles[k]])
        fmodel.append(np.full(int(k.sum()), mi))
        fsrc.append(np.nonzero(k)[0])
        w2o = {}
        for v in used:
            w2o.setdefault(int(p.canon[v]), int(remap[v]))
        welded_to_out.append(w2o)
        off += len(used)
    cut = _cut_loops(models, pres, keep)
    L_loops = [np.array([welded_to_out[mi][int(v)] for v in loop]) for mi, loop in cut]
    L_pts = [models[mi].mesh.positions[loop] for mi, loop in cut]
    P = np.vstack(pos) if pos else np.zeros((0, 3))
    base_faces = np.vstack(tris) if tris else np.zeros((0, 3), dtype=np.int64)
    n_p = len(P)
    C_loops = [x + n_p for loop in border_loops(SF) for x in simple_loops(loop)] if len(SF) else []
    allV = np.vstack([P, SV]) if len(SV) else P
    C_pts = [allV[c] for c in C_loops]
    pairs, lone_l, lone_c = J.pair_loops(L_pts, C_pts, h / 2, PAIR * h)
    log.debug("cut loops %s; junction loops %s; pairs %s",
              [(len(x), np.round(allV[x].mean(0), 3).tolist()) for x in L_loops],
              [(len(x), np.round(allV[x].mean(0), 3).tolist()) for x in C_loops], pairs)
    new_tris = [SF + n_p] if len(SF) else []
    extra = []
    flipped = 0
    for i, j in pairs:
        L, C = L_loops[i], C_loops[j]
        aL = np.cross(allV[L], np.roll(allV[L], -1, axis=0)).sum(0)
        aC = np.cross(allV[C], np.roll(allV[C], -1, axis=0)).sum(0)
        if aL @ aC > 0:      # same direction: the junction piece is inside out; keep P's winding
            C = C[::-1]
            flipped += 1
        new_tris.append(J.loft(L, C, allV[L], allV[C]))
    caps = 0
    for loops in ([L_loops[i] for i in lone_l], [C_loops[j] for j in lone_c]):
        for loop in loops:
            centre = len(allV) + len(extra)
            extra.append(allV[loop].mean(axis=0))
            new_tris.append(J.fan(loop, centre))
            caps += 1
    if extra:
        allV = np.vstack([allV, np.array(extra)])
    junction_faces = np.vstack(new_tris) if new_tris else np.zeros((0, 3), dtype=np.int64)
    T = np.vstack([base_faces, junction_faces])
    fm = np.concatenate(fmodel + [np.full(len(junction_faces), -1)])
    fs = np.concatenate(fsrc + [np.full(len(junction_faces), -1)])
    vm = np.concatenate(vmodel + [np.full(len(allV) - n_p, -1)])
    vs = np.concatenate(vsrc + [np.full(len(allV) - n_p, -1)])
    s = Surface(allV, T.astype(np.int64), names, fm, fs, vm.astype(np.int64), vs.astype(np.int64), None)
    s.stats.update({"loops_cut": len(L_loops), "loops_junction": len(C_loops), "loops_paired": len(pairs),
                    "holes_opened": holes, "fallback_caps": caps, "fallback_flipped": flipped})
    if caps or flipped:
        log.warning("junction: %d loops capped with a fan, %d strips flipped (see the report)", caps, flipped)
    return s


def mesh_stats(s: Surface, models, pres, h) -> dict:
    """The report's ``mesh`` section, computed from the output mesh itself."""
    canon = weld_by_position(s.positions)
    T = canon[s.triangles]
    edges, counts = edge_counts(T)
    junction = s.face_model < 0
    je = np.sort(T[junction][:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2), axis=1)
    border = {tuple(e) for e in edges[counts == 1].tolist()}
    open_seam = len({tuple(e) for e in je.tolist()} & border)
    nm_out = int((counts > 2).sum())
    nm_in = 0
    loops_in = 0
    surviving = 0
    input_border = set()
    for mi, (m, p) in enumerate(zip(models, pres)):
        e_in, c = edge_counts(p.tris)
        nm_in += int((c > 2).sum())
        P = m.mesh.positions
        input_border |= {_pos_key(P[a], P[b]) for a, b in e_in[c == 1].tolist()}
        loops = border_loops(p.tris)
        loops_in += len(loops)
        # An input border loop survives when every one of its edges is on a preserved face.
        kept = p.tris[s.face_source[s.face_model == mi]]
        kept_edges = {tuple(e) for e in np.sort(kept[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2), axis=1).tolist()}
        in_edges = {tuple(e) for e in e_in.tolist()}
        for loop in loops:
            # An open chain (non-manifold input) or a one-vertex pinch has closing "edges"
            # that are no edges: only its real edges must all be kept.
            ring = [tuple(e) for e in np.sort(np.stack([loop, np.roll(loop, -1)], axis=1), axis=1).tolist()]
            real = [e for e in ring if e in in_edges]
            surviving += all(e in kept_edges for e in real) if real else bool(set(loop.tolist()) & set(kept.ravel().tolist()))
    out_border = edges[counts == 1]
    new_border = sum(1 for a, b in out_border.tolist() if _pos_key(s.positions[a], s.positions[b]) not in input_border)
    comp = face_components(T, len(s.positions))
    sizes = np.bincount(comp)
    # The main body: the largest component holding junction faces; which inputs it joins.
    jcomp = comp[junction]
    main = int(np.bincount(jcomp).argmax()) if len(jcomp) else int(sizes.argmax())
    joined = sorted({s.models[m] for m in np.unique(s.face_model[(comp == main) & ~junction]).tolist()})
    # Bodies: pieces that touch (within a voxel) count as one, as a segmented input's do.
    body = contact_bodies(s.positions, s.triangles, h)
    main_body = int(np.bincount(body[junction]).argmax()) if junction.any() else int(np.bincount(body).argmax())
    in_body = sorted({s.models[m] for m in np.unique(s.face_model[(body == main_body) & ~junction]).tolist()})
    jt = s.positions[s.triangles[junction]]
    stats = {
        "vertices": int(len(s.positions)), "faces": int(len(s.triangles)),
        "preserved_faces": int((~junction).sum()), "junction_faces": int(junction.sum()),
        "open_seam_edges": int(open_seam), "non_manifold_edges_added": max(0, nm_out - nm_in),
        "boundary_loops_in": int(loops_in), "boundary_loops_out": len(border_loops(T)),
        "boundary_loops_surviving": int(surviving),
        "new_border_edges": int(new_border),
        "components": int(len(sizes)),
        "main_component_models": joined,
        "bodies": int(len(np.unique(body))), "main_body_models": in_body,
    }
    if len(jt):
        e = np.linalg.norm(jt - np.roll(jt, -1, axis=1), axis=2).ravel()
        mid = (0.5 * (jt + np.roll(jt, -1, axis=1))).reshape(-1, 3)
        ratio = e / _sizing(s, h)(mid)
        stats["junction_edge_ratio"] = {"p5": float(np.percentile(ratio, 5)), "median": float(np.median(ratio)),
                                        "p95": float(np.percentile(ratio, 95))}
        ang = _min_angles(jt)
        stats["junction_min_angle_deg"] = {"p5": float(np.percentile(ang, 5)), "median": float(np.median(ang))}
        stats["junction_quad_ratio"] = 2.0 * s.stats.get("quad_pairs", 0) / max(int(junction.sum()), 1)
        stats["junction_folded_edges"] = folded_edges(s.positions, s.triangles, junction)
        # How sharply the junction meets the preserved surface: the angle between the two
        # faces on each seam edge (0 = the surface continues smoothly).
        fa, fb = face_pairs(s.positions, s.triangles)
        seam = junction[fa] != junction[fb]
        if seam.any():
            n = J.face_normals(s.positions, s.triangles)
            ang = np.degrees(np.arccos(np.clip((n[fa[seam]] * n[fb[seam]]).sum(axis=1), -1, 1)))
            stats["seam_dihedral_deg"] = {"median": float(np.median(ang)), "p95": float(np.percentile(ang, 95))}
    return stats


def _pos_key(a, b):
    a, b = tuple(a.tolist()), tuple(b.tolist())
    return (a, b) if a <= b else (b, a)


def _min_angles(tri: np.ndarray) -> np.ndarray:
    a = np.linalg.norm(tri[:, 1] - tri[:, 2], axis=1)
    b = np.linalg.norm(tri[:, 0] - tri[:, 2], axis=1)
    c = np.linalg.norm(tri[:, 0] - tri[:, 1], axis=1)
    angs = []
    for x, y, z in ((a, b, c), (b, c, a), (c, a, b)):
        cos = np.clip((y * y + z * z - x * x) / np.maximum(2 * y * z, 1e-30), -1, 1)
        angs.append(np.degrees(np.arccos(cos)))
    return np.min(angs, axis=0)
