"""What a joint's name says about it (issue 15's bone maps beyond the paper): its side and
its role in the body, from the naming habits of game rigs (``thigh.l``, ``UpperLeg.L``,
``b_LeftLeg01_015``, ``mixamorig:LeftUpLeg``, ``Skeleton_arm_joint_L__4_``). Names are a
cue, never the whole answer: the bone map weighs them with the paper's criteria."""

from __future__ import annotations

import re

import numpy as np

# Role of a token sequence: the first rule whose tokens all appear wins.
_ROLES = [
    # IK helpers and roots carry no limb's motion: nothing but their like maps onto them.
    (("pole",), "helper"), (("target",), "helper"), (("ik",), "helper"), (("ctrl",), "helper"),
    (("root",), "root"),
    (("head",), "head"), (("skull",), "head"),
    (("neck",), "neck"),
    (("hand",), "hand"), (("fist",), "hand"), (("palm",), "hand"), (("wrist",), "hand"),
    (("foot",), "foot"), (("ankle",), "foot"), (("toe",), "foot"), (("ball",), "foot"),
    (("forearm",), "forearm"), (("lower", "arm"), "forearm"), (("lowerarm",), "forearm"), (("elbow",), "forearm"),
    (("upper", "arm"), "upperarm"), (("upperarm",), "upperarm"),
    (("clavicle",), "shoulder"), (("collar",), "shoulder"), (("shoulder",), "shoulder"),
    (("thigh",), "thigh"), (("upleg",), "thigh"), (("up", "leg"), "thigh"), (("upper", "leg"), "thigh"),
    (("upperleg",), "thigh"),
    (("calf",), "shin"), (("shin",), "shin"), (("lower", "leg"), "shin"), (("lowerleg",), "shin"), (("knee",), "shin"),
    (("tail",), "tail"),
    (("thumb",), "finger"), (("index",), "finger"), (("middle",), "finger"), (("ring",), "finger"),
    (("pinky",), "finger"), (("finger",), "finger"),
    (("pelvis",), "hips"), (("hip",), "hips"), (("hips",), "hips"),
    (("spine",), "spine"), (("abdomen",), "spine"), (("torso",), "spine"), (("chest",), "spine"),
    (("arm",), "arm"), (("leg",), "leg"),
]
# Roles that may stand for one another: a quadruped's front legs are a biped's arms.
_ALIKE = {frozenset(p) for p in [("arm", "upperarm"), ("arm", "forearm"), ("arm", "hand"), ("leg", "thigh"),
                                  ("leg", "shin"), ("leg", "foot"), ("spine", "hips")]}


def tokens(name: str) -> list[str]:
    """Lower-case word tokens: camelCase split, separators and digits apart."""
    name = re.sub(r"^.*[:|]", "", name)                      # namespaces (mixamorig:Hips)
    parts = re.findall(r"[A-Z]+(?![a-z])|[A-Z]?[a-z]+|\d+", name)
    return [p.lower() for p in parts]


def side(name: str) -> int:
    """+1 left, -1 right, 0 unknown or centre."""
    t = tokens(name)
    left = any(x in ("l", "left", "lft") for x in t)
    right = any(x in ("r", "right", "rt", "rgt") for x in t)
    return 0 if left == right else (1 if left else -1)


def sides(names: list[str], pos, margin: float = 0.05) -> np.ndarray:
    """(J,) +1 left, -1 right, 0 centre for joints ``names`` at positions ``pos`` (J, 3): from
    the name where it says, else from the position across the body (x, the glTF left,
    beyond ``margin`` of the skeleton's height from its median)."""
    pos = np.asarray(pos, dtype=np.float64).reshape(-1, 3)
    named = np.array([side(n) for n in names], dtype=np.int64)
    if not len(pos):
        return named
    height = max(float(np.ptp(pos[:, 1])), 1e-12)
    across = pos[:, 0] - float(np.median(pos[:, 0]))
    placed = np.where(across > margin * height, 1, np.where(across < -margin * height, -1, 0))
    return np.where(named != 0, named, placed)


def role(name: str) -> str:
    """The body part a name says, or "" (see _ROLES)."""
    t = set(tokens(name))
    joined = "".join(tokens(name))
    for need, r in _ROLES:
        if all(x in t or (len(need) > 1 and "".join(need) in joined) for x in need):
            return r
    return ""


def _role_similarity(ra: str, rb: str) -> float:
    if not ra or not rb:
        return 0.5
    if ra == rb:
        return 1.0
    return 0.5 if frozenset((ra, rb)) in _ALIKE else 0.0


def name_similarity(a: str, b: str) -> float:
    """1 for the same role, 0.5 for roles that stand for one another, 0 for different ones,
    0.5 where either name says nothing."""
    return _role_similarity(role(a), role(b))


def name_similarities(names_a: list[str], names_b: list[str]):
    """(len(a), len(b)) :func:`name_similarity` of every pair, from each name's role once
    (a rig of thousands of joints has a handful of roles)."""
    ra, rb = [role(n) for n in names_a], [role(n) for n in names_b]
    kinds = sorted(set(ra) | set(rb))
    table = np.array([[_role_similarity(x, y) for y in kinds] for x in kinds])
    ia = np.array([kinds.index(r) for r in ra], dtype=np.int64)
    ib = np.array([kinds.index(r) for r in rb], dtype=np.int64)
    return table[ia][:, ib]
