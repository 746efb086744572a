"""What joint names say (skinmixer.joint_names): sides and roles across naming habits."""

import numpy as np

from skinmixer.joint_names import name_similarities, name_similarity, role, side, tokens


def test_tokens_side_and_role_across_studios():
    cases = {"thigh.l": (1, "thigh"), "UpperLeg.L": (1, "thigh"), "mixamorig:LeftUpLeg": (1, "thigh"),
             "b_LeftUpperArm_09": (1, "upperarm"), "LowerArm.R": (-1, "forearm"), "Fist.R": (-1, "hand"),
             "calf.r": (-1, "shin"), "clavicle.l": (1, "shoulder"), "b_Hip_01": (0, "hips"),
             "Skeleton_arm_joint_L__4_": (1, "arm"), "leg_joint_R_2": (-1, "leg"), "PoleTarget.L": (1, "helper"),
             "IKBackLeg.R": (-1, "helper"), "_rootJoint": (0, "root"), "ring_01.l": (1, "finger"),
             "b_Tail01_012": (0, "tail"), "Weapon": (0, "")}
    for name, (s, r) in cases.items():
        assert (side(name), role(name)) == (s, r), name
    assert tokens("b_LeftLeg01_015") == ["b", "left", "leg", "01", "015"]


def test_similarities():
    assert name_similarity("thigh.l", "UpperLeg.R") == 1.0          # the role, not the side
    assert name_similarity("thigh.l", "leg_joint_L_1") == 0.5       # a leg may be a thigh
    assert name_similarity("thigh.l", "head") == 0.0
    assert name_similarity("thigh.l", "Weapon") == 0.5              # a name that says nothing
    a, b = ["thigh.l", "head", "x"], ["UpperLeg.L", "Head", "PoleTarget.L", "Neck"]
    expected = np.array([[name_similarity(x, y) for y in b] for x in a])
    assert (name_similarities(a, b) == expected).all()
