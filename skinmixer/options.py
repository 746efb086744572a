"""The settable options of a mix: fusion thresholds, bone-map weights, animation completion.

Each is a frozen dataclass whose fields carry their valid range and a one-line description
in ``metadata``; a recipe sets them with an object of the same name (``"fusion"``,
``"bone_map"``, ``"completion"``), checked by :func:`parse_options`. Fusion thresholds are
multiples of the voxel size h (or plain ratios), never lengths: assets come in metres and
centimetres.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field


def _opt(default, lo, hi, doc: str, kind: str = "number", unit: str = ""):
    return field(default=default, metadata={"range": (lo, hi), "doc": doc, "kind": kind, "unit": unit})


@dataclass(frozen=True)
class FusionParams:
    """Thresholds of surface fusion (paper section 6); lengths are multiples of the voxel h."""

    voxel_factor: float = _opt(0.8, 0.1, 4.0, "voxel h = this x the smaller mean edge length of the inputs "
                                              "(paper section 6.1)")
    min_voxels_across: float = _opt(5.0, 1.0, 50.0, "at least this many voxels across the fusion region's "
                                                    "thinnest side (coarse meshes)")
    min_voxel_fraction: float = _opt(0.25, 0.01, 1.0, "... but never under this fraction of the paper's voxel")
    region_margin: float = _opt(4.0, 0.0, 50.0, "the fusion region extends this many h past the fuzzy faces")
    region_margin_diagonal: float = _opt(0.15, 0.0, 2.0, "... or this fraction of their box's diagonal, "
                                                         "whichever is larger")
    max_grid_cells: int = _opt(1_500_000, 1000, 50_000_000, "cell budget of the field grid; the voxel grows "
                                                            "by 1.25 until it fits", kind="int")
    band: float = _opt(8.0, 1.0, 100.0, "distances are exact within this many h of each surface")
    reach: float = _opt(6.0, 0.0, 100.0, "with 3+ models, a model farther than this many h ranks below "
                                         "the nearer ones in the blend")
    agree: float = _opt(0.25, 0.0, 10.0, "a preserved face lies within this many h of the blended surface")
    meet: float = _opt(3.0, 0.0, 20.0, "faces within this many h of the kept side of a model they are joined "
                                       "to go to the junction (where two kept parts meet)")
    near: float = _opt(1.0, 0.0, 10.0, "closing may re-add faces within this many h of the blended surface")
    stub: float = _opt(0.05, 0.0, 1.0, "a preserved piece under this fraction of its component's largest "
                                       "piece is dropped")
    trim: float = _opt(1.5, 0.1, 20.0, "the isosurface is cut this many h away from the preserved faces")
    trim_facing: float = _opt(0.25, 0.0, 20.0, "... and this many h where it faces them (a part lying "
                                               "over another)")
    keep_near: float = _opt(4.0, 0.0, 100.0, "junction pieces whose border comes within this many h of a "
                                             "cut loop are kept")
    pair: float = _opt(5.0, 0.1, 100.0, "loops further apart than this many h are not partners")
    pair_ratio: float = _opt(4.0, 1.0, 1000.0, "... nor loops whose widths differ by more than this factor")
    pair_step: float = _opt(0.5, 0.01, 10.0, "loops are compared resampled every this many h")
    pinhole: float = _opt(3.0, 0.0, 20.0, "a junction loop with no partner, no wider than this many h, is a "
                                          "pinhole of the junction and is filled")
    shadow_reach: float = _opt(3.0, 0.0, 100.0, "a lone cut loop opens junction faces within this many h")
    shadow_margin: float = _opt(1.0, 0.0, 10.0, "faces within this many h of a loop's outline are under it")
    project_reach: float = _opt(1.5, 0.0, 10.0, "remeshed vertices within this many h of the blended shape "
                                                "are projected onto it")
    project_fraction: float = _opt(0.9, 0.0, 1.0, "... this fraction of the way (two points must not land "
                                                  "on one corner)")
    sizing_floor: float = _opt(0.5, 0.01, 10.0, "the junction's target edge length is at least this many h")
    sizing_softening: float = _opt(0.1, 0.001, 10.0, "inverse-square sizing weights are softened by this "
                                                     "many h")
    split: float = _opt(1.4, 1.05, 4.0, "the remesher splits edges longer than this x the local target")
    collapse: float = _opt(0.8, 0.1, 0.95, "... and collapses edges shorter than this x the local target")
    remesh_iterations: int = _opt(6, 0, 100, "at least this many remeshing passes", kind="int")
    remesh_max_iterations: int = _opt(15, 1, 200, "at most this many remeshing passes", kind="int")
    max_dihedral: float = _opt(120.0, 30.0, 180.0, "junction edges bent by more than this many degrees are "
                                                   "fold-overs to smooth away")
    quad_corner_deviation: float = _opt(60.0, 0.0, 90.0, "two triangles pair into a quad when every corner "
                                                         "is within this many degrees of 90")
    presence_snap: float = _opt(0.02, 0.0, 0.5, "presence within this of 0 or 1 is snapped to it")
    presence_smoothing: int = _opt(3, 0, 100, "Laplacian smoothing steps of the fuzzy presence", kind="int")
    junction_width: float = _opt(2.0, 0.0, 50.0, "the junction is a band this many local edge lengths to "
                                                 "each side of the presence = 1/2 line; 0: every fuzzy face "
                                                 "(the paper)")
    secondary_variance: float = _opt(0.04, 0.0, 1.0, "a separate piece whose presence varies less than this "
                                                     "is kept or dropped whole")


@dataclass(frozen=True)
class BoneMapOptions:
    """Weights of the bone-to-bone similarity (paper section 5.1) and its injectivity bonus."""

    geometric: float = _opt(0.3, 0.0, 1.0, "weight of the geometric (position) similarity")
    topological: float = _opt(0.3, 0.0, 1.0, "weight of the topological (tree position) similarity")
    parametric: float = _opt(0.3, 0.0, 1.0, "weight of the parametric (position along the chain) similarity")
    valence: float = _opt(0.1, 0.0, 1.0, "weight of the valence (children count) similarity")
    bonus_unused: float = _opt(0.5, 0.0, 10.0, "bonus for an output joint no input joint maps to yet")
    bonus_uncertain: float = _opt(0.1, 0.0, 10.0, "bonus for an output joint already used, with confidence < 1")
    names: float = _opt(0.5, 0.0, 1.0, "weight of what the joints' names say of their roles (thigh, UpperLeg, "
                                       "Leg01...; beyond the paper)")
    sides: float = _opt(0.5, 0.0, 10.0, "penalty for mapping a joint onto one of another side: left onto right, "
                                        "or a sided joint onto a centre one and back (sides from names, else "
                                        "from positions across the body; beyond the paper)")
    method: str = _opt("skinmixer", "skinmixer", "paper", "\"skinmixer\": the paper's four criteria with the "
                       "names and sides (96 % of the labelled cross-studio pairs right); \"paper\": the paper's "
                       "criteria alone, names and sides ignored (37 %)", kind="choice")

    def criteria(self) -> "BoneMapOptions":
        """These options as the similarity uses them: with ``method`` "paper", no names or sides."""
        return dataclasses.replace(self, names=0.0, sides=0.0) if self.method == "paper" else self


@dataclass(frozen=True)
class Completion:
    """Options of animation completion (paper section 8.1; README "Animations")."""

    window: tuple[float, float] = _opt((0.2, 0.1), 0.0, 1.0, "weights of the neighbour frames at distance 1 "
                                                             "and 2 in the keyframe score", kind="pair")
    jump_cost: float = _opt(0.2, 0.0, 10.0, "Viterbi cost of leaving a candidate clip's own frame order "
                                            "(0: the paper's per-frame argmax)")
    crossfade: int = _opt(6, 0, 60, "frames over which each remaining jump between keyframes is blended",
                          kind="int", unit="frames")
    activity: float = _opt(0.2, 0.0, 10.0, "cost of a still completed part (angular speed under 0.4 of its "
                                            "model's mean) while the driver moves (over 1/2 of its own): 0 is "
                                            "the paper's score")
    gait: float = _opt(0.3, 0.0, 10.0, "cost of completed legs whose clip strides at another ground speed than "
                                      "the driver's feet (relative mismatch, 0-1; issue 16): a standing driver "
                                      "gets standing legs, a running one a run")
    travel: float = _opt(0.0, 0.0, 1.0, "how much of the driver's root motion over the ground (horizontal) a "
                                        "completed output root takes: a rider's dash carries its body (issue 16)")
    mean_pose: float = _opt(1.0, 0.0, 1.0, "how far the keyframe score compares poses as turns from each model's "
                                           "mean pose over its clips rather than from its rest pose: 1 for rigs "
                                           "of different rest conventions (a T-pose robot with an A-pose human; "
                                           "issue 15); 0: from rest (the paper)")
    burial: float = _opt(1.0, 0.0, 10.0, "cost of a candidate frame that buries the completed part in the rest "
                                          "of the body at rest: this times the share of its area newly inside "
                                          "(issue 16; 0: none)")
    clearance: float = _opt(0.0, 0.0, 45.0, "largest turn, in degrees, at a fused joint that lifts one part "
                                             "out of another where a clip makes them intersect (issue 16); 0: "
                                             "no correction", unit="degrees")
    limb_clearance: float = _opt(30.0, 0.0, 60.0, "largest turn, in degrees, at the root of a completed limb (an "
                                                   "arm, a tail) that a clip swings through another part: the limb "
                                                   "turns out of it where the part is over 1 % inside (issue 16); 0: "
                                                   "no turn", unit="degrees")
    own_limb_clearance: float = _opt(0.0, 0.0, 60.0, "the same for the limbs of the clip's own model (its arms "
                                                     "swinging through the body it rides); 0: none, so a clip's own "
                                                     "bones play exactly as in their source", unit="degrees")
    secondary: float = _opt(0.0, 0.0, 10.0, "gain of the secondary motion of completed parts: each of their "
                                            "joints swings like a damped spring (2 Hz) driven by its pivot's "
                                            "acceleration (issue 15); 0: none")
    plant: float = _opt(1.0, 0.0, 1.0, "how far the feet of completed legs are held on the ground where they "
                                       "touch it, and kept above it, by IK (issue 16): 0 leaves them as the "
                                       "chosen keyframes put them")
    lift: float = _opt(1.0, 0.0, 1.0, "how far the whole character rises where a foot of the completed legs "
                                      "would go under the floor and the driver has no legs of its own (IK-style "
                                      "hooves under a crouching rider; issue 16): 0 leaves it")


def _number(x) -> bool:
    return isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x)


def parse_options(cls, raw, key: str):
    """An instance of ``cls`` from a recipe's ``key`` object; unknown or out-of-range fields
    raise ``ValueError((field path, message))``, e.g. ``("fusion.trim", "must be a number in [0.1, 20]")``."""
    if not isinstance(raw, dict):
        raise ValueError((key, "must be an object"))
    fields = {f.name: f for f in dataclasses.fields(cls)}
    for name in raw:
        if name not in fields:
            raise ValueError((f"{key}.{name}", f"unknown field (expected {', '.join(sorted(fields))})"))
    values = {}
    for name, value in raw.items():
        meta = fields[name].metadata
        lo, hi = meta["range"]
        if meta["kind"] == "choice":
            if value not in (lo, hi):
                raise ValueError((f"{key}.{name}", f"must be \"{lo}\" or \"{hi}\""))
            values[name] = value
            continue
        span = f"in [{lo:g}, {hi:g}]"
        if meta["kind"] == "pair":
            if not (isinstance(value, list) and len(value) == 2 and all(_number(v) and lo <= v <= hi for v in value)):
                raise ValueError((f"{key}.{name}", f"must be two numbers {span} (distance 1 and 2)"))
            value = (float(value[0]), float(value[1]))
        elif meta["kind"] == "int":
            if not (isinstance(value, int) and not isinstance(value, bool) and lo <= value <= hi):
                unit = f" of {meta['unit']}" if meta["unit"] else ""
                raise ValueError((f"{key}.{name}", f"must be a whole number{unit} {span}"))
        else:
            if not (_number(value) and lo <= value <= hi):
                raise ValueError((f"{key}.{name}", f"must be a number {span}"))
            value = float(value)
        values[name] = value
    return cls(**values)


def options_reference(cls) -> list[tuple[str, object, str]]:
    """(name, default, description) of every field, for documentation."""
    return [(f.name, f.default, f.metadata["doc"]) for f in dataclasses.fields(cls)]
