"""The sample characters: humanoid, quadruped, dolphin, bird.

All share one convention so mixes line up without scaling: metres, Y up, facing +Z,
feet (or belly) on y = 0, the character's left on +X, rest joint rotations identity.
Each is box-modelled from quads (see :mod:`.boxmodel`), heat-weighted, and keyed at
30 keys per second.
"""

from __future__ import annotations

import numpy as np

from ..model import Model
from .boxmodel import Builder
from .character import Part, build_model
from .rig import Rig, axes, keyed_clip, wave

SKIN = (0.86, 0.67, 0.52, 1.0)


def _eye(b: Builder, centre, r: float, part: str = "eye"):
    """A small closed sphere-like component (tube with two caps)."""
    c = np.asarray(centre, dtype=np.float64)
    g = b.tube([c - [0, 0, r], c + [0, 0, r]], [[r * 0.55, r * 0.55], [r, r], [r * 0.55, r * 0.55]], 4, 8, part)
    b.cap(g, "start", 2, 2, r * 0.45, part, offset=-1)
    b.cap(g, "end", 2, 2, r * 0.45, part, offset=-1)


def _mirror(side: str, v):
    v = np.asarray(v, dtype=np.float64)
    return v * [1 if side == "l" else -1, 1, 1]


# -- humanoid --------------------------------------------------------------------------------------
def humanoid() -> Model:
    r = Rig()
    r.add("root", None, [0, 0, 0])
    r.add("pelvis", "root", [0, 0.98, 0])
    r.add("spine_01", "pelvis", [0, 1.08, 0])
    r.add("spine_02", "spine_01", [0, 1.20, 0])
    r.add("spine_03", "spine_02", [0, 1.32, 0])
    r.add("neck_01", "spine_03", [0, 1.50, 0])
    r.add("head", "neck_01", [0, 1.60, 0.01], tip=[0, 1.84, 0.02])
    for s in "lr":
        m = lambda v: _mirror(s, v)
        r.add(f"clavicle.{s}", "spine_03", m([0.05, 1.44, 0.0]))
        r.add(f"upperarm.{s}", f"clavicle.{s}", m([0.19, 1.43, 0.0]))
        r.add(f"lowerarm.{s}", f"upperarm.{s}", m([0.45, 1.33, 0.0]))
        r.add(f"hand.{s}", f"lowerarm.{s}", m([0.69, 1.245, 0.0]))
        r.add(f"fingers.{s}", f"hand.{s}", m([0.79, 1.21, 0.0]), tip=m([0.90, 1.17, 0.0]))
        r.add(f"thumb.{s}", f"hand.{s}", m([0.73, 1.23, 0.04]), tip=m([0.79, 1.205, 0.09]))
    for s in "lr":
        m = lambda v: _mirror(s, v)
        r.add(f"thigh.{s}", "pelvis", m([0.095, 0.92, 0.0]))
        r.add(f"calf.{s}", f"thigh.{s}", m([0.10, 0.50, 0.01]))
        r.add(f"foot.{s}", f"calf.{s}", m([0.10, 0.09, -0.02]))
        r.add(f"toe.{s}", f"foot.{s}", m([0.10, 0.03, 0.11]), tip=m([0.10, 0.03, 0.19]))

    b = Builder()
    torso = b.tube([[0, 0.90, 0], [0, 1.10, 0], [0, 1.32, 0], [0, 1.52, 0]],
                   [[0.165, 0.115], [0.14, 0.10], [0.175, 0.115], [0.10, 0.075]], 14, 32, "torso")
    bottom = b.cap(torso, "start", 8, 8, 0.03, "torso", offset=-4)
    top = b.cap(torso, "end", 8, 8, 0.01, "torso", offset=-4)
    # Neck and head: one tube out of the top cap.
    rows, cols = b.block_near(top, [0, 1.53, 0], 4, 4)
    head = b.extrude(top, rows, cols, [[0, 1.56, 0.005], [0, 1.62, 0.012], [0, 1.70, 0.015], [0, 1.78, 0.012]],
                     [[0.05, 0.05], [0.075, 0.085], [0.09, 0.10], [0.075, 0.085]], 12, "head", normal=[1, 0, 0])
    b.cap(head, "end", 4, 4, 0.04, "head", offset=-2)
    rows, cols = b.block_near(head, [0, 1.665, 0.11], 1, 2)
    nose = b.extrude(head, rows, cols, [[0, 1.655, 0.125]], [[0.012, 0.012]], 2, "head", blend_rings=1)
    b.cap(nose, "end", 1, 2, 0.006, "head")
    for s in "lr":
        m = lambda v: _mirror(s, v)
        rows, cols = b.block_near(torso, m([0.18, 1.415, 0]), 2, 4)
        arm = b.extrude(torso, rows, cols,
                        [m([0.23, 1.415, 0]), m([0.45, 1.33, 0]), m([0.69, 1.245, 0]), m([0.78, 1.215, 0]),
                         m([0.89, 1.175, 0])],
                        [[0.055, 0.055], [0.045, 0.043], [0.034, 0.03], [0.045, 0.016], [0.035, 0.012]],
                        22, f"arm.{s}", normal=[0, 0, 1])
        b.cap(arm, "end", 2, 4, 0.012, f"arm.{s}", offset=-1)
        rows, cols = b.block_near(arm, m([0.74, 1.225, 0.035]), 1, 2)
        thumb = b.extrude(arm, rows, cols, [m([0.765, 1.215, 0.07]), m([0.79, 1.205, 0.095])],
                          [[0.012, 0.011], [0.01, 0.009]], 4, f"thumb.{s}", blend_rings=1)
        b.cap(thumb, "end", 1, 2, 0.006, f"thumb.{s}")
        rows, cols = b.block_near(bottom, m([0.095, 0.87, 0]), 3, 3)
        leg = b.extrude(bottom, rows, cols,
                        [m([0.10, 0.80, 0.0]), m([0.10, 0.50, 0.015]), m([0.10, 0.25, -0.01]), m([0.10, 0.07, -0.02])],
                        [[0.085, 0.085], [0.058, 0.058], [0.06, 0.06], [0.042, 0.042]], 18, f"leg.{s}",
                        normal=[1, 0, 0])
        b.cap(leg, "end", 3, 3, 0.02, f"leg.{s}", offset=-1)
        rows, cols = b.block_near(leg, m([0.10, 0.085, 0.04]), 2, 3)
        foot = b.extrude(leg, rows, cols, [m([0.10, 0.045, 0.10]), m([0.10, 0.038, 0.19])],
                         [[0.045, 0.035], [0.042, 0.03]], 5, f"foot.{s}", blend_rings=1, normal=[1, 0, 0])
        b.cap(foot, "end", 2, 3, 0.02, f"foot.{s}")
        _eye(b, m([0.032, 1.69, 0.087]), 0.014)
    # Hat (closed top, open underneath) and skirt (open at both ends): separate components.
    hat = b.shell([[0, 1.755, -0.005], [0, 1.80, -0.005], [0, 1.86, -0.005]], [[0.112, 0.122], [0.1, 0.11], [0.085, 0.09]],
                  4, 16, "hat")
    b.cap(hat, "end", 4, 4, 0.03, "hat", offset=-2)
    b.shell([[0, 1.02, 0], [0, 0.88, 0], [0, 0.72, 0]], [[0.18, 0.13], [0.22, 0.17], [0.26, 0.21]], 6, 32, "skirt")

    arm_j = lambda s: (f"clavicle.{s}", f"upperarm.{s}", f"lowerarm.{s}", f"hand.{s}", f"fingers.{s}")
    parts = {
        "torso": Part("shirt", ("pelvis", "spine_01", "spine_02", "spine_03", "clavicle.l", "clavicle.r", "neck_01",
                                "thigh.l", "thigh.r")),
        "head": Part("skin", ("neck_01", "head", "spine_03")),
        "eye": Part("eye", rigid="head"),
        "hat": Part("hat", rigid="head"),
        "skirt": Part("skirt", ("pelvis", "spine_01", "thigh.l", "thigh.r")),
    }
    for s in "lr":
        parts[f"arm.{s}"] = Part("skin", arm_j(s))
        parts[f"thumb.{s}"] = Part("skin", (f"thumb.{s}", f"hand.{s}"))
        parts[f"leg.{s}"] = Part("trousers", ("pelvis", f"thigh.{s}", f"calf.{s}", f"foot.{s}"))
        parts[f"foot.{s}"] = Part("boots", (f"foot.{s}", f"toe.{s}", f"calf.{s}"))
    colors = {"shirt": (0.20, 0.38, 0.70, 1), "skin": SKIN, "eye": (0.05, 0.05, 0.06, 1), "hat": (0.70, 0.15, 0.12, 1),
              "skirt": (0.25, 0.55, 0.30, 1), "trousers": (0.22, 0.22, 0.26, 1), "boots": (0.40, 0.25, 0.12, 1)}

    arms_down = {"upperarm.l": axes(z=-55), "upperarm.r": axes(z=55), "lowerarm.l": axes(y=-10), "lowerarm.r": axes(y=10)}
    idle = keyed_clip("idle", r, 2.0, {
        "spine_02": axes(x=lambda p: wave(p, 1.5)),
        "spine_03": axes(x=lambda p: wave(p, 1.5, 0.2)),
        "neck_01": axes(y=lambda p: wave(p, 4, 0.1)),
        "head": axes(x=lambda p: wave(p, 2, 0.3), y=lambda p: wave(p, 6, 0.1)),
        "upperarm.l": axes(y=lambda p: wave(p, 2), z=lambda p: wave(p, 2, 0.25, base=-55)),
        "upperarm.r": axes(y=lambda p: wave(p, 2, 0.5), z=lambda p: wave(p, 2, 0.25, base=55)),
        "lowerarm.l": axes(y=-10), "lowerarm.r": axes(y=10),
    }, root_translation=lambda p, t: np.stack([0 * p, 0.004 * np.sin(2 * np.pi * p), 0 * p], 1), root="pelvis")
    walk = keyed_clip("walk", r, 1.0, {
        "pelvis": axes(y=lambda p: wave(p, 5)),
        "spine_02": axes(y=lambda p: wave(p, -6), x=3),
        "thigh.l": axes(x=lambda p: wave(p, -25)), "thigh.r": axes(x=lambda p: wave(p, -25, 0.5)),
        "calf.l": axes(x=lambda p: 22 + wave(p, 20, 0.3)), "calf.r": axes(x=lambda p: 22 + wave(p, 20, 0.8)),
        "foot.l": axes(x=lambda p: wave(p, -12, 0.1)), "foot.r": axes(x=lambda p: wave(p, -12, 0.6)),
        "upperarm.l": axes(y=lambda p: wave(p, 22), z=-60), "upperarm.r": axes(y=lambda p: wave(p, 22), z=60),
        "lowerarm.l": axes(y=lambda p: wave(p, 8, 0.1, base=-20)), "lowerarm.r": axes(y=lambda p: wave(p, -8, 0.1, base=20)),
    }, root_translation=lambda p, t: np.stack([0 * p, 0 * p, 1.2 * t], 1), root="root")
    env = lambda p: np.sin(np.pi * p) ** 2
    wave_clip = keyed_clip("wave", r, 2.4, {
        "upperarm.r": axes(z=lambda p: 55 - 125 * env(p), y=lambda p: 10 * env(p)),
        "lowerarm.r": axes(z=lambda p: -45 * env(p), y=lambda p: 10 + env(p) * wave(p, 25, 0, 4)),
        "hand.r": axes(z=lambda p: -10 * env(p)),
        "upperarm.l": axes(z=-55), "lowerarm.l": axes(y=-10),
        "head": axes(y=lambda p: -10 * env(p)),
        "spine_03": axes(z=lambda p: 3 * env(p)),
    })
    del arms_down
    return build_model("humanoid", b, r, parts, colors, [idle, walk, wave_clip])


# -- quadruped (dog) ---------------------------------------------------------------------------------
def quadruped() -> Model:
    r = Rig()
    r.add("root", None, [0, 0, 0])
    r.add("pelvis", "root", [0, 0.70, -0.36])
    r.add("spine_01", "pelvis", [0, 0.71, -0.14])
    r.add("spine_02", "spine_01", [0, 0.72, 0.08])
    r.add("chest", "spine_02", [0, 0.73, 0.26])
    r.add("neck_01", "chest", [0, 0.80, 0.40])
    r.add("neck_02", "neck_01", [0, 0.90, 0.47])
    r.add("head", "neck_02", [0, 0.97, 0.53], tip=[0, 0.92, 0.78])
    for s in "lr":
        m = lambda v: _mirror(s, v)
        r.add(f"shoulder.{s}", "chest", m([0.10, 0.66, 0.28]))
        r.add(f"upperarm.{s}", f"shoulder.{s}", m([0.12, 0.52, 0.31]))
        r.add(f"forearm.{s}", f"upperarm.{s}", m([0.12, 0.30, 0.29]))
        r.add(f"frontpaw.{s}", f"forearm.{s}", m([0.12, 0.06, 0.30]), tip=m([0.12, 0.03, 0.38]))
        r.add(f"thigh.{s}", "pelvis", m([0.10, 0.66, -0.40]))
        r.add(f"shin.{s}", f"thigh.{s}", m([0.11, 0.43, -0.33]))
        r.add(f"hock.{s}", f"shin.{s}", m([0.11, 0.22, -0.44]))
        r.add(f"hindpaw.{s}", f"hock.{s}", m([0.11, 0.06, -0.41]), tip=m([0.11, 0.03, -0.33]))
    r.add("tail_01", "pelvis", [0, 0.73, -0.52])
    r.add("tail_02", "tail_01", [0, 0.72, -0.65])
    r.add("tail_03", "tail_02", [0, 0.69, -0.78])
    r.add("tail_04", "tail_03", [0, 0.64, -0.90], tip=[0, 0.58, -1.01])

    b = Builder()
    body = b.tube([[0, 0.71, -0.53], [0, 0.70, -0.30], [0, 0.70, 0.05], [0, 0.73, 0.38]],
                  [[0.12, 0.13], [0.13, 0.15], [0.125, 0.16], [0.13, 0.16]], 16, 24, "body")
    rear = b.cap(body, "start", 6, 6, 0.05, "body", offset=-3)
    front = b.cap(body, "end", 6, 6, 0.05, "body", offset=-3)
    rows, cols = b.block_near(front, [0, 0.78, 0.42], 3, 3)
    head = b.extrude(front, rows, cols,
                     [[0, 0.84, 0.45], [0, 0.93, 0.50], [0, 0.98, 0.56], [0, 0.95, 0.66], [0, 0.92, 0.77]],
                     [[0.075, 0.085], [0.075, 0.08], [0.085, 0.085], [0.05, 0.05], [0.035, 0.035]], 14, "head",
                     normal=[1, 0, 0])
    b.cap(head, "end", 3, 3, 0.02, "head", offset=-1)
    rows, cols = b.block_near(rear, [0, 0.74, -0.58], 2, 2)
    tail = b.extrude(rear, rows, cols, [r["tail_02"], r["tail_03"], r["tail_04"], [0, 0.58, -1.01]],
                     [[0.04, 0.04], [0.035, 0.035], [0.03, 0.03], [0.015, 0.015]], 12, "tail")
    b.cap(tail, "end", 2, 2, 0.01, "tail", offset=-1)
    for s in "lr":
        m = lambda v: _mirror(s, v)
        rows, cols = b.block_near(body, m([0.09, 0.59, 0.28]), 3, 3)
        leg = b.extrude(body, rows, cols, [m([0.12, 0.50, 0.31]), m([0.12, 0.30, 0.29]), m([0.12, 0.07, 0.30])],
                        [[0.055, 0.06], [0.04, 0.04], [0.035, 0.035]], 14, f"frontleg.{s}", normal=[1, 0, 0])
        b.cap(leg, "end", 3, 3, 0.015, f"frontleg.{s}", offset=-1)
        rows, cols = b.block_near(leg, m([0.12, 0.06, 0.33]), 2, 2)
        toe = b.extrude(leg, rows, cols, [m([0.12, 0.035, 0.39])], [[0.035, 0.025]], 2, f"frontleg.{s}", blend_rings=1,
                        normal=[1, 0, 0])
        b.cap(toe, "end", 2, 2, 0.01, f"frontleg.{s}")
        rows, cols = b.block_near(body, m([0.09, 0.60, -0.38]), 3, 3)
        leg = b.extrude(body, rows, cols,
                        [m([0.11, 0.48, -0.34]), m([0.11, 0.42, -0.34]), m([0.11, 0.22, -0.44]), m([0.11, 0.07, -0.41])],
                        [[0.07, 0.075], [0.055, 0.055], [0.035, 0.035], [0.032, 0.032]], 16, f"hindleg.{s}",
                        normal=[1, 0, 0])
        b.cap(leg, "end", 3, 3, 0.015, f"hindleg.{s}", offset=-1)
        rows, cols = b.block_near(leg, m([0.11, 0.06, -0.38]), 2, 2)
        toe = b.extrude(leg, rows, cols, [m([0.11, 0.035, -0.33])], [[0.032, 0.024]], 2, f"hindleg.{s}",
                        blend_rings=1, normal=[1, 0, 0])
        b.cap(toe, "end", 2, 2, 0.01, f"hindleg.{s}")
        rows, cols = b.block_near(head, m([0.045, 1.04, 0.54]), 1, 2)
        ear = b.extrude(head, rows, cols, [m([0.07, 1.11, 0.52]), m([0.08, 1.15, 0.51])],
                        [[0.028, 0.01], [0.012, 0.006]], 4, "ear", blend_rings=1, normal=[0, 0, 1])
        b.cap(ear, "end", 1, 2, 0.004, "ear")
        _eye(b, m([0.045, 1.0, 0.62]), 0.014)
    # A collar: an open band around the neck, a separate component with two border loops.
    b.shell([[0, 0.83, 0.42], [0, 0.87, 0.45]], [[0.095, 0.095], [0.09, 0.09]], 3, 16, "collar")

    parts = {
        "body": Part("fur", ("pelvis", "spine_01", "spine_02", "chest", "neck_01", "shoulder.l", "shoulder.r",
                             "thigh.l", "thigh.r", "tail_01")),
        "head": Part("fur", ("neck_01", "neck_02", "head")),
        "ear": Part("dark", ("head",)),
        "tail": Part("fur", ("tail_01", "tail_02", "tail_03", "tail_04", "pelvis")),
        "eye": Part("eye", rigid="head"),
        "collar": Part("collar", ("neck_01", "neck_02")),
    }
    for s in "lr":
        parts[f"frontleg.{s}"] = Part("fur", (f"shoulder.{s}", f"upperarm.{s}", f"forearm.{s}", f"frontpaw.{s}"))
        parts[f"hindleg.{s}"] = Part("fur", (f"thigh.{s}", f"shin.{s}", f"hock.{s}", f"hindpaw.{s}"))
    colors = {"fur": (0.72, 0.50, 0.28, 1), "dark": (0.35, 0.22, 0.12, 1), "eye": (0.05, 0.05, 0.06, 1),
              "collar": (0.75, 0.10, 0.12, 1)}

    def legs(amp_f, amp_h, phases, knee=18):
        keys = {}
        for s, (pf, ph) in zip("lr", phases):
            keys[f"upperarm.{s}"] = axes(x=lambda p, pf=pf: wave(p, -amp_f, pf))
            keys[f"forearm.{s}"] = axes(x=lambda p, pf=pf: np.maximum(0, wave(p, -knee * 1.5, pf + 0.25)))
            keys[f"thigh.{s}"] = axes(x=lambda p, ph=ph: wave(p, -amp_h, ph))
            keys[f"hock.{s}"] = axes(x=lambda p, ph=ph: wave(p, -knee, ph + 0.2))
        return keys

    idle = keyed_clip("idle", r, 2.0, {
        "spine_02": axes(x=lambda p: wave(p, 1.5)),
        "neck_01": axes(y=lambda p: wave(p, 6)), "head": axes(x=lambda p: wave(p, 4, 0.3), y=lambda p: wave(p, 10, 0.1)),
        "tail_01": axes(y=lambda p: wave(p, 15, 0, 2)), "tail_02": axes(y=lambda p: wave(p, 15, 0.1, 2)),
        "tail_03": axes(y=lambda p: wave(p, 15, 0.2, 2)),
    })
    walk = keyed_clip("walk", r, 1.0, {
        **legs(20, 22, [(0.25, 0.0), (0.75, 0.5)]),
        "chest": axes(y=lambda p: wave(p, 3, 0.25)), "head": axes(x=lambda p: wave(p, 3, 0, 2)),
        "tail_01": axes(y=lambda p: wave(p, 10)),
    }, root_translation=lambda p, t: np.stack([0 * p, 0.01 * np.cos(4 * np.pi * p), 0.9 * t], 1), root="root")
    gallop = keyed_clip("gallop", r, 0.5, {
        **legs(38, 40, [(0.55, 0.0), (0.65, 0.1)], knee=30),
        "spine_01": axes(x=lambda p: wave(p, 8, 0.1)), "chest": axes(x=lambda p: wave(p, -6, 0.1)),
        "neck_01": axes(x=lambda p: wave(p, 8, 0.3)),
        "tail_01": axes(x=lambda p: wave(p, -15, 0.2)), "tail_02": axes(x=lambda p: wave(p, -10, 0.3)),
    }, root_translation=lambda p, t: np.stack([0 * p, 0.05 * np.sin(2 * np.pi * p), 4.0 * t], 1), root="root")
    return build_model("quadruped", b, r, parts, colors, [idle, walk, gallop])


# -- dolphin -------------------------------------------------------------------------------------------
def dolphin() -> Model:
    r = Rig()
    y = 0.24
    r.add("root", None, [0, 0, 0])
    r.add("body", "root", [0, y, 0.05])
    r.add("head", "body", [0, y, 0.38], tip=[0, y - 0.03, 0.80])
    r.add("tail_01", "body", [0, y, -0.22])
    r.add("tail_02", "tail_01", [0, y, -0.46])
    r.add("tail_03", "tail_02", [0, y + 0.01, -0.66])
    r.add("tail_04", "tail_03", [0, y + 0.01, -0.82], tip=[0, y + 0.01, -0.98])
    for s in "lr":
        m = lambda v: _mirror(s, v)
        r.add(f"flipper.{s}", "body", m([0.11, y - 0.08, 0.22]), tip=m([0.30, y - 0.17, 0.10]))
        r.add(f"fluke.{s}", "tail_04", m([0.03, y + 0.01, -0.86]), tip=m([0.24, y + 0.01, -1.0]))
    r.add("dorsal", "body", [0, y + 0.17, 0.0], tip=[0, y + 0.33, -0.14])

    b = Builder()
    body = b.tube([[0, y + 0.01, -0.90], [0, y + 0.01, -0.62], [0, y, -0.25], [0, y, 0.10], [0, y, 0.42],
                   [0, y - 0.03, 0.62], [0, y - 0.03, 0.80]],
                  [[0.035, 0.05], [0.07, 0.09], [0.15, 0.17], [0.19, 0.22], [0.15, 0.17], [0.06, 0.05], [0.025, 0.02]],
                  30, 24, "body", normal=[1, 0, 0])
    b.cap(body, "start", 6, 6, 0.02, "body", offset=-3)
    b.cap(body, "end", 6, 6, 0.015, "body", offset=-3)
    for s in "lr":
        m = lambda v: _mirror(s, v)
        rows, cols = b.block_near(body, m([0.13, y - 0.10, 0.22]), 2, 2)
        fl = b.extrude(body, rows, cols, [m([0.20, y - 0.13, 0.17]), m([0.30, y - 0.17, 0.10])],
                       [[0.05, 0.012], [0.02, 0.006]], 6, f"flipper.{s}", blend_rings=1, normal=[0, 0, 1])
        b.cap(fl, "end", 2, 2, 0.005, f"flipper.{s}", offset=-1)
        rows, cols = b.block_near(body, m([0.03, y + 0.01, -0.86]), 2, 1)
        fk = b.extrude(body, rows, cols, [m([0.12, y + 0.01, -0.94]), m([0.24, y + 0.01, -1.0])],
                       [[0.06, 0.01], [0.025, 0.005]], 6, f"fluke.{s}", blend_rings=1, normal=[0, 0, 1])
        b.cap(fk, "end", 1, 2, 0.004, f"fluke.{s}")
        _eye(b, m([0.085, y + 0.02, 0.50]), 0.012)
    rows, cols = b.block_near(body, [0, y + 0.21, 0.0], 1, 3)
    dorsal = b.extrude(body, rows, cols, [[0, y + 0.28, -0.07], [0, y + 0.33, -0.14]],
                       [[0.07, 0.012], [0.02, 0.005]], 5, "dorsal", blend_rings=1, normal=[0, 0, 1])
    b.cap(dorsal, "end", 1, 3, 0.004, "dorsal")

    parts = {
        "body": Part("grey", ("body", "head", "tail_01", "tail_02", "tail_03", "tail_04")),
        "dorsal": Part("dark", ("dorsal", "body")),
        "eye": Part("eye", rigid="head"),
    }
    for s in "lr":
        parts[f"flipper.{s}"] = Part("dark", (f"flipper.{s}", "body"))
        parts[f"fluke.{s}"] = Part("dark", (f"fluke.{s}", "tail_04"))
    colors = {"grey": (0.50, 0.58, 0.66, 1), "dark": (0.30, 0.36, 0.44, 1), "eye": (0.05, 0.05, 0.06, 1)}
    swim = keyed_clip("swim", r, 1.2, {
        "body": axes(x=lambda p: wave(p, 4, 0.0)),
        "head": axes(x=lambda p: wave(p, -5, 0.05)),
        "tail_01": axes(x=lambda p: wave(p, 8, 0.15)), "tail_02": axes(x=lambda p: wave(p, 14, 0.25)),
        "tail_03": axes(x=lambda p: wave(p, 18, 0.35)), "tail_04": axes(x=lambda p: wave(p, 22, 0.45)),
        "flipper.l": axes(z=lambda p: wave(p, 8, 0.2)), "flipper.r": axes(z=lambda p: wave(p, -8, 0.2)),
    }, root_translation=lambda p, t: np.stack([0 * p, 0.02 * np.sin(2 * np.pi * p), 1.8 * t], 1), root="root")
    return build_model("dolphin", b, r, parts, colors, [swim])


# -- bird --------------------------------------------------------------------------------------------------
def bird() -> Model:
    r = Rig()
    r.add("root", None, [0, 0, 0])
    r.add("pelvis", "root", [0, 0.50, -0.12])
    r.add("spine", "pelvis", [0, 0.55, 0.04])
    r.add("chest", "spine", [0, 0.58, 0.17])
    r.add("neck_01", "chest", [0, 0.68, 0.26])
    r.add("neck_02", "neck_01", [0, 0.78, 0.30])
    r.add("head", "neck_02", [0, 0.85, 0.33], tip=[0, 0.83, 0.50])
    for s in "lr":
        m = lambda v: _mirror(s, v)
        r.add(f"wing_01.{s}", "chest", m([0.11, 0.63, 0.06]))
        r.add(f"wing_02.{s}", f"wing_01.{s}", m([0.45, 0.65, 0.05]))
        r.add(f"wing_03.{s}", f"wing_02.{s}", m([0.80, 0.66, 0.02]))
        r.add(f"wing_04.{s}", f"wing_03.{s}", m([1.05, 0.66, -0.03]), tip=m([1.25, 0.66, -0.12]))
    for s in "lr":
        m = lambda v: _mirror(s, v)
        r.add(f"thigh.{s}", "pelvis", m([0.07, 0.44, -0.04]))
        r.add(f"shin.{s}", f"thigh.{s}", m([0.075, 0.27, 0.0]))
        r.add(f"foot.{s}", f"shin.{s}", m([0.075, 0.05, -0.02]), tip=m([0.075, 0.015, 0.10]))
    r.add("tail", "pelvis", [0, 0.52, -0.30], tip=[0, 0.47, -0.56])

    b = Builder()
    body = b.tube([[0, 0.52, -0.32], [0, 0.52, -0.12], [0, 0.56, 0.10], [0, 0.61, 0.26]],
                  [[0.06, 0.06], [0.12, 0.12], [0.13, 0.14], [0.09, 0.10]], 14, 24, "body")
    rear = b.cap(body, "start", 6, 6, 0.03, "body", offset=-3)
    front = b.cap(body, "end", 6, 6, 0.03, "body", offset=-3)
    rows, cols = b.block_near(front, [0, 0.66, 0.28], 3, 3)
    head = b.extrude(front, rows, cols, [[0, 0.72, 0.29], [0, 0.80, 0.31], [0, 0.86, 0.34], [0, 0.86, 0.40]],
                     [[0.055, 0.055], [0.05, 0.05], [0.065, 0.07], [0.04, 0.035]], 10, "body", normal=[1, 0, 0])
    end = b.cap(head, "end", 3, 3, 0.01, "body", offset=-1)
    rows, cols = b.block_near(end, [0, 0.855, 0.42], 2, 2)
    beak = b.extrude(end, rows, cols, [[0, 0.85, 0.46], [0, 0.835, 0.50]], [[0.018, 0.015], [0.004, 0.004]], 4,
                     "beak", blend_rings=1, normal=[1, 0, 0])
    b.cap(beak, "end", 2, 2, 0.003, "beak", offset=-1)
    rows, cols = b.block_near(rear, [0, 0.52, -0.33], 2, 2)
    tail = b.extrude(rear, rows, cols, [[0, 0.50, -0.44], [0, 0.47, -0.56]], [[0.10, 0.015], [0.12, 0.008]], 6,
                     "tail", blend_rings=2, normal=[1, 0, 0])
    b.cap(tail, "end", 2, 2, 0.004, "tail", offset=-1)
    for s in "lr":
        m = lambda v: _mirror(s, v)
        rows, cols = b.block_near(body, m([0.10, 0.63, 0.04]), 3, 2)
        wing = b.extrude(body, rows, cols,
                         [m([0.20, 0.64, 0.055]), m([0.45, 0.65, 0.05]), m([0.80, 0.66, 0.02]), m([1.05, 0.66, -0.03]),
                          m([1.25, 0.66, -0.12])],
                         [[0.12, 0.035], [0.16, 0.026], [0.15, 0.02], [0.11, 0.013], [0.05, 0.006]], 20, f"wing.{s}",
                         normal=[0, 0, 1])
        b.cap(wing, "end", 2, 3, 0.01, f"wing.{s}", offset=-1)
        rows, cols = b.block_near(body, m([0.07, 0.43, -0.04]), 2, 2)
        leg = b.extrude(body, rows, cols, [m([0.075, 0.30, 0.0]), m([0.075, 0.06, -0.02])],
                        [[0.03, 0.03], [0.016, 0.016]], 10, f"leg.{s}")
        b.cap(leg, "end", 2, 2, 0.006, f"leg.{s}", offset=-1)
        rows, cols = b.block_near(leg, m([0.075, 0.05, 0.0]), 1, 2)
        toe = b.extrude(leg, rows, cols, [m([0.075, 0.02, 0.06]), m([0.075, 0.012, 0.10])],
                        [[0.014, 0.008], [0.006, 0.004]], 3, f"leg.{s}", blend_rings=1)
        b.cap(toe, "end", 1, 2, 0.003, f"leg.{s}")
        _eye(b, m([0.045, 0.875, 0.36]), 0.01)

    parts = {
        "body": Part("feathers", ("pelvis", "spine", "chest", "neck_01", "neck_02", "head", "wing_01.l", "wing_01.r",
                                  "thigh.l", "thigh.r", "tail")),
        "beak": Part("beak", ("head",)),
        "tail": Part("dark", ("tail", "pelvis")),
        "eye": Part("eye", rigid="head"),
    }
    for s in "lr":
        parts[f"wing.{s}"] = Part("dark", (f"wing_01.{s}", f"wing_02.{s}", f"wing_03.{s}", f"wing_04.{s}"))
        parts[f"leg.{s}"] = Part("beak", (f"thigh.{s}", f"shin.{s}", f"foot.{s}"))
    colors = {"feathers": (0.55, 0.40, 0.25, 1), "dark": (0.30, 0.20, 0.12, 1), "beak": (0.90, 0.70, 0.15, 1),
              "eye": (0.05, 0.05, 0.06, 1)}
    fold = {"wing_01.l": -35, "wing_02.l": 60, "wing_03.l": -90}
    idle_keys = {"head": axes(y=lambda p: wave(p, 25, 0, 2)), "neck_02": axes(x=lambda p: wave(p, 4)),
                 "spine": axes(x=lambda p: wave(p, 1.5)), "tail": axes(x=lambda p: wave(p, 5, 0.2))}
    for s, sign in (("l", 1), ("r", -1)):
        idle_keys[f"wing_01.{s}"] = axes(y=sign * 20, z=lambda p, g=sign: g * wave(p, 2, 0, 1, fold["wing_01.l"]))
        idle_keys[f"wing_02.{s}"] = axes(y=sign * fold["wing_02.l"])
        idle_keys[f"wing_03.{s}"] = axes(y=sign * -fold["wing_03.l"] * -1)
    idle = keyed_clip("idle", r, 2.0, idle_keys)
    flap_keys = {"chest": axes(x=lambda p: wave(p, -4, 0.1)), "neck_01": axes(x=lambda p: wave(p, 5, 0.3)),
                 "tail": axes(x=lambda p: wave(p, -6, 0.2))}
    for s, sign in (("l", 1), ("r", -1)):
        flap_keys[f"wing_01.{s}"] = axes(z=lambda p, g=sign: g * wave(p, 40, 0.0, 1, 5))
        flap_keys[f"wing_02.{s}"] = axes(z=lambda p, g=sign: g * wave(p, 15, 0.1))
        flap_keys[f"wing_03.{s}"] = axes(z=lambda p, g=sign: g * wave(p, 20, 0.2))
        flap_keys[f"wing_04.{s}"] = axes(z=lambda p, g=sign: g * wave(p, 15, 0.3))
        flap_keys[f"thigh.{s}"] = axes(x=30)
        flap_keys[f"shin.{s}"] = axes(x=40)
    flap = keyed_clip("flap", r, 0.8, flap_keys,
                      root_translation=lambda p, t: np.stack([0 * p, 0.5 + 0.05 * np.sin(2 * np.pi * (p - 0.25)), 0 * p], 1),
                      root="root")
    return build_model("bird", b, r, parts, colors, [idle, flap])


CREATURES = {"humanoid": humanoid, "quadruped": quadruped, "dolphin": dolphin, "bird": bird}
