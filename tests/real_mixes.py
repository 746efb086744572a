"""The real-asset mixes the tests and the benchmarks share: name -> (models, actions), paths
relative to the assets folder. Plain data, so the benchmarks can use it without pytest."""

REAL_MIXES = {
    "centaur": ({"fox": {"path": "fox.glb", "scale": 0.01}, "human": {"path": "mannequiny.glb"}},
                [{"op": "replace", "target": "fox:b_Neck_04", "source": "human:spine_01"}]),
    "tail": ({"man": {"path": "cesium_man.glb"}, "fox": {"path": "fox.glb", "scale": 0.01}},
             [{"op": "attach", "target": "man:Skeleton_torso_joint_1", "source": "fox:b_Tail01_012"}]),
    "arm_swap": ({"human": {"path": "mannequiny.glb"}, "man": {"path": "cesium_man.glb"}},
                 [{"op": "replace", "target": "human:upperarm.l", "source": "man:Skeleton_arm_joint_L__4_"}]),
    "composite": ({"fox": {"path": "fox.glb", "scale": 0.01}, "human": {"path": "mannequiny.glb"},
                   "man": {"path": "cesium_man.glb"}},
                  [{"op": "replace", "target": "fox:b_Neck_04", "source": "human:spine_01"},
                   {"op": "replace", "target": "human:upperarm.l", "source": "man:Skeleton_arm_joint_L__4_"}]),
    "robot_arm": ({"human": {"path": "mannequiny.glb"}, "robot": {"path": "robot_expressive.glb", "scale": "auto"}},
                  [{"op": "replace", "target": "human:upperarm.r", "source": "robot:UpperArm.R"}]),
}

# Surface-only mixes of the tests (no end-to-end checks): a remove, more of the assets
# README's suggestions (a head swap, a leg swap, a robot leg).
SURFACE_MIXES = {
    "remove": ({"man": {"path": "cesium_man.glb"}}, [{"op": "remove", "target": "man:leg_joint_L_1"}]),
    "anthro_fox": ({"human": {"path": "mannequiny.glb"}, "fox": {"path": "fox.glb", "scale": 0.01}},
                   [{"op": "replace", "target": "human:neck_01", "source": "fox:b_Neck_04"}]),
    "leg_swap": ({"human": {"path": "mannequiny.glb"}, "man": {"path": "cesium_man.glb"}},
                 [{"op": "replace", "target": "human:thigh.l", "source": "man:leg_joint_L_1"}]),
    "robot_leg": ({"man": {"path": "cesium_man.glb"}, "robot": {"path": "robot_expressive.glb", "scale": "auto"}},
                  [{"op": "replace", "target": "man:leg_joint_R_1", "source": "robot:UpperLeg.R"}]),
}

# Hard mixes: a human torso on the quadruped robot, a rigid robot arm hanging along a torso,
# a 2-bone cylinder coarser than itself. Fan caps may be needed (and reported), but the seam
# must be closed, manifold and add no hole.
HARD_MIXES = {
    "robot_centaur": ({"bot": {"path": "quadruped_robot.glb"}, "man": {"path": "cesium_man.glb"}},
                      [{"op": "replace", "target": "bot:eyes", "source": "man:Skeleton_torso_joint_2"}]),
    "robot_arm_on_cesium": ({"man": {"path": "cesium_man.glb"},
                             "robot": {"path": "robot_expressive.glb", "scale": "auto"}},
                            [{"op": "replace", "target": "man:Skeleton_arm_joint_L__4_", "source": "robot:UpperArm.L"}]),
    "coarse_cylinder": ({"s": {"path": "rigged_simple.glb"}}, [{"op": "detach", "target": "s:Bone.001"}]),
}

ALL_MIXES = {**REAL_MIXES, **SURFACE_MIXES, **HARD_MIXES}

# Removes on rigidly weighted, segmented robots: no face is fuzzy and nothing is fused, so
# nothing blends; the pieces go or stay whole.
RIGID_REMOVES = {
    "beetle_thumb": ({"bot": {"path": "beetle_bot.glb"}}, [{"op": "remove", "target": "bot:rear_thumb_2.L"}]),
    "beetle_leg": ({"bot": {"path": "beetle_bot.glb"}}, [{"op": "remove", "target": "bot:middle_upper_leg.L"}]),
    "quadruped_robot_leg": ({"bot": {"path": "quadruped_robot.glb"}}, [{"op": "remove", "target": "bot:r-frontleg"}]),
    "robot_head": ({"bot": {"path": "robot_expressive.glb"}}, [{"op": "remove", "target": "bot:Head"}]),
}
