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

# Free game characters (quaternius/, CC0: low-poly, weights blended over whole regions, some
# of 4 meshes with 4 skins, segmented robots) with the older assets: issue 14's corpus. Every
# one must close, keep its far faces verbatim and leave nothing floating; GAME_WARNINGS says
# which warnings each may give (and no other).
Q = "quaternius/"
GAME_MIXES = {
    "deer_taur": ({"deer": {"path": Q + "Deer.glb"}, "hum": {"path": Q + "cyberpunk_Character.glb", "scale": "auto"}},
                  [{"op": "replace", "target": "deer:Neck1", "source": "hum:Abdomen"}]),
    "wolf_taur": ({"wolf": {"path": Q + "Wolf.glb"}, "mech": {"path": Q + "George.glb", "scale": "auto"}},
                  [{"op": "replace", "target": "wolf:Neck1", "source": "mech:Chest"}]),
    "trex_head": ({"hum": {"path": Q + "cyberpunk_Character.glb"}, "rex": {"path": Q + "Trex.glb", "scale": "auto"}},
                  [{"op": "replace", "target": "hum:Head", "source": "rex:Head"}]),
    "raptor_tail": ({"hum": {"path": Q + "platformer_Character.glb"},
                     "rex": {"path": Q + "Velociraptor.glb", "scale": "auto"}},
                    [{"op": "attach", "target": "hum:Hips", "source": "rex:Tail1"}]),
    "mermaid": ({"hum": {"path": Q + "cyberpunk_Character.glb"},
                 "fish": {"path": Q + "Dolphin.glb", "scale": 0.15, "pose": {"Root": [-90, 0, 0]}}},
                [{"op": "remove", "target": "hum:UpperLeg.L"}, {"op": "remove", "target": "hum:UpperLeg.R"},
                 {"op": "attach", "target": "hum:Hips", "source": "fish:Spine2"}]),
    "game_arm_swap": ({"cyber": {"path": Q + "cyberpunk_Character.glb"},
                       "plat": {"path": Q + "platformer_Character.glb", "scale": "auto"}},
                      [{"op": "replace", "target": "cyber:UpperArm.L", "source": "plat:UpperArm.L"}]),
    "three_legs": ({"deer": {"path": Q + "Deer.glb"}}, [{"op": "remove", "target": "deer:FrontShoulder.L"}]),
    "mech_deer_head": ({"mech": {"path": Q + "George.glb"}, "deer": {"path": Q + "Deer.glb", "scale": "auto"}},
                       [{"op": "replace", "target": "mech:Head", "source": "deer:Head"}]),
    "beetle_tail": ({"bot": {"path": "beetle_bot.glb"}, "wolf": {"path": Q + "Wolf.glb", "scale": "auto"}},
                    [{"op": "attach", "target": "bot:body", "source": "wolf:Tail1"},
                     {"op": "remove", "target": "bot:rear_thumb_2.L"}]),
}
GAME_WARNINGS = {
    "deer_taur": {"auto_contact", "fallback_cap"},        # the torso slid onto the deer's chest
    "wolf_taur": {"auto_contact", "fallback_cap"},
    "trex_head": {"auto_contact", "fallback_cap", "part_mostly_lost"},
    "raptor_tail": set(),
    "mermaid": set(),
    "game_arm_swap": {"fallback_cap"},
    "three_legs": set(),
    "mech_deer_head": {"fallback_cap"},
    "beetle_tail": {"buried_junction"},                    # the tail's root sits inside the shell
}

ALL_MIXES = {**REAL_MIXES, **SURFACE_MIXES, **HARD_MIXES, **GAME_MIXES}

# Removes on rigidly weighted, segmented robots: no face is fuzzy and nothing is fused, so
# nothing blends; the pieces go or stay whole.
RIGID_REMOVES = {
    "beetle_thumb": ({"bot": {"path": "beetle_bot.glb"}}, [{"op": "remove", "target": "bot:rear_thumb_2.L"}]),
    "beetle_leg": ({"bot": {"path": "beetle_bot.glb"}}, [{"op": "remove", "target": "bot:middle_upper_leg.L"}]),
    "quadruped_robot_leg": ({"bot": {"path": "quadruped_robot.glb"}}, [{"op": "remove", "target": "bot:r-frontleg"}]),
    "robot_head": ({"bot": {"path": "robot_expressive.glb"}}, [{"op": "remove", "target": "bot:Head"}]),
}
