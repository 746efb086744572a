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
