"""A labelled set for bone maps across studios (issue 15): for each mix, the donor joints whose
place on the receiver is obvious to a rigger, and the receiver joint(s) each should map to.
Plain data (paths relative to the assets folder), shared by tests/test_plan.py and
benchmarks/bone_maps.py. Left / right are the characters' own (checked on their rest poses).
"""

Q = "quaternius/"


def _labels(pairs: dict) -> dict:
    """{donor joint: set of acceptable receiver joints} from {donor joint: one name or a set}."""
    return {a: set(b) if isinstance(b, (set, list, tuple)) else {b} for a, b in pairs.items()}


LABELS = {
    # mannequiny (Godot demo) receives a Cesium arm: where do Cesium's other joints go?
    "cesium_on_mannequiny": (
        {"human": {"path": "mannequiny.glb"}, "man": {"path": "cesium_man.glb"}},
        [{"op": "replace", "target": "human:upperarm.l", "source": "man:Skeleton_arm_joint_L__4_"}],
        "man",
        _labels({"Skeleton_torso_joint_1": "pelvis", "Skeleton_neck_joint_1": "neck_01", "Skeleton_neck_joint_2": "head",
                "Skeleton_arm_joint_R": "upperarm.r", "Skeleton_arm_joint_R__2_": "lowerarm.r",
                "Skeleton_arm_joint_R__3_": "hand.r",
                "leg_joint_L_1": "thigh.l", "leg_joint_L_2": "calf.l", "leg_joint_L_3": "foot.l", "leg_joint_L_5": "ball.l",
                "leg_joint_R_1": "thigh.r", "leg_joint_R_2": "calf.r", "leg_joint_R_3": "foot.r", "leg_joint_R_5": "ball.r"})),
    # mannequiny receives the fox's head: the fox's front legs are its arms, its hind legs its legs.
    "fox_on_mannequiny": (
        {"human": {"path": "mannequiny.glb"}, "fox": {"path": "fox.glb", "scale": 0.01}},
        [{"op": "replace", "target": "human:neck_01", "source": "fox:b_Neck_04"}],
        "fox",
        _labels({"b_Hip_01": "pelvis", "b_Spine01_02": {"spine_01", "spine_02"}, "b_Spine02_03": {"spine_02", "spine_01"},
                "b_LeftUpperArm_09": "upperarm.l", "b_LeftForeArm_010": "lowerarm.l", "b_LeftHand_011": "hand.l",
                "b_RightUpperArm_06": "upperarm.r", "b_RightForeArm_07": "lowerarm.r", "b_RightHand_08": "hand.r",
                "b_LeftLeg01_015": "thigh.l", "b_LeftLeg02_016": "calf.l", "b_LeftFoot01_017": "foot.l",
                "b_RightLeg01_019": "thigh.r", "b_RightLeg02_020": "calf.r", "b_RightFoot01_021": "foot.r"})),
    # The fox receives mannequiny's torso (the centaur): the human's legs are the fox's hind legs.
    "mannequiny_on_fox": (
        {"fox": {"path": "fox.glb", "scale": 0.01}, "human": {"path": "mannequiny.glb"}},
        [{"op": "replace", "target": "fox:b_Neck_04", "source": "human:spine_01"}],
        "human",
        _labels({"pelvis": "b_Hip_01",
                "thigh.l": "b_LeftLeg01_015", "calf.l": "b_LeftLeg02_016", "foot.l": "b_LeftFoot01_017",
                "thigh.r": "b_RightLeg01_019", "calf.r": "b_RightLeg02_020", "foot.r": "b_RightFoot01_021"})),
    # mannequiny receives a Quaternius robot arm.
    "robot_on_mannequiny": (
        {"human": {"path": "mannequiny.glb"}, "robot": {"path": "robot_expressive.glb", "scale": "auto"}},
        [{"op": "replace", "target": "human:upperarm.r", "source": "robot:UpperArm.R"}],
        "robot",
        _labels({"Hips": "pelvis", "Neck": "neck_01", "Head": "head", "Shoulder.L": "clavicle.l",
                "UpperArm.L": "upperarm.l", "LowerArm.L": "lowerarm.l", "UpperLeg.L": "thigh.l", "LowerLeg.L": "calf.l",
                "UpperLeg.R": "thigh.r", "LowerLeg.R": "calf.r", "Shoulder.R": "clavicle.r"})),
    # A Quaternius humanoid receives the fox's tail.
    "fox_on_cyberpunk": (
        {"hum": {"path": Q + "cyberpunk_Character.glb"}, "fox": {"path": "fox.glb", "scale": "auto"}},
        [{"op": "attach", "target": "hum:Hips", "source": "fox:b_Tail01_012"}],
        "fox",
        _labels({"b_Hip_01": "Hips", "b_Neck_04": "Neck", "b_Head_05": "Head",
                "b_LeftUpperArm_09": "UpperArm.L", "b_LeftForeArm_010": "LowerArm.L", "b_LeftHand_011": "Hand.L",
                "b_RightUpperArm_06": "UpperArm.R", "b_RightForeArm_07": "LowerArm.R", "b_RightHand_08": "Hand.R",
                "b_LeftLeg01_015": "UpperLeg.L", "b_LeftLeg02_016": "LowerLeg.L", "b_LeftFoot01_017": "Foot.L",
                "b_RightLeg01_019": "UpperLeg.R", "b_RightLeg02_020": "LowerLeg.R", "b_RightFoot01_021": "Foot.R"})),
    # A Quaternius wolf receives the fox's tail: quadruped onto quadruped across studios.
    "fox_on_wolf": (
        {"wolf": {"path": Q + "Wolf.glb"}, "fox": {"path": "fox.glb", "scale": "auto"}},
        [{"op": "attach", "target": "wolf:Body", "source": "fox:b_Tail01_012"}],
        "fox",
        _labels({"b_Neck_04": {"Neck1", "Neck2"}, "b_Head_05": "Head",
                "b_LeftUpperArm_09": {"FrontShoulder.L", "FrontUpperLeg.L"}, "b_LeftForeArm_010": "FrontLowerLeg.L",
                "b_RightUpperArm_06": {"FrontShoulder.R", "FrontUpperLeg.R"}, "b_RightForeArm_07": "FrontLowerLeg.R",
                "b_LeftLeg01_015": {"BackShoulder.L", "BackLeg.L"}, "b_LeftLeg02_016": {"BackLeg.L", "BackUpperLeg.L"},
                "b_RightLeg01_019": {"BackShoulder.R", "BackLeg.R"}, "b_RightLeg02_020": {"BackLeg.R", "BackUpperLeg.R"}})),
    # A Quaternius platformer receives a Cesium arm.
    "cesium_on_platformer": (
        {"hum": {"path": Q + "platformer_Character.glb"}, "man": {"path": "cesium_man.glb", "scale": "auto"}},
        [{"op": "replace", "target": "hum:UpperArm.L", "source": "man:Skeleton_arm_joint_L__4_"}],
        "man",
        _labels({"Skeleton_torso_joint_1": "Hips", "Skeleton_neck_joint_1": "Neck", "Skeleton_neck_joint_2": "Head",
                "Skeleton_arm_joint_R": "UpperArm.R", "Skeleton_arm_joint_R__2_": "LowerArm.R",
                "Skeleton_arm_joint_R__3_": "Fist.R",
                "leg_joint_L_1": "UpperLeg.L", "leg_joint_L_2": "LowerLeg.L", "leg_joint_L_3": "Foot.L",
                "leg_joint_R_1": "UpperLeg.R", "leg_joint_R_2": "LowerLeg.R", "leg_joint_R_3": "Foot.R"})),
}
