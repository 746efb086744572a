"""Run inside Blender: import a glb and print what a real client sees, as JSON.

blender -b --factory-startup --python-exit-code 1 --python inspect_glb.py -- IN.glb OUT.json CLIP TIME
"""
import json
import sys

import numpy

numpy.bool = numpy.bool_   # Debian's Blender 3.4 glTF add-on uses numpy.bool (gone in numpy 1.24)
import bpy  # noqa: E402

src, out, clip, time = sys.argv[sys.argv.index("--") + 1:][:4]
time = float(time)
bpy.ops.wm.read_factory_settings(use_empty=True)
bpy.ops.import_scene.gltf(filepath=src)
scene = bpy.context.scene
arm = next(o for o in scene.objects if o.type == "ARMATURE")
meshes = [o for o in scene.objects if o.type == "MESH" and any(m.type == "ARMATURE" for m in o.modifiers)]
actions = sorted(a.name for a in bpy.data.actions)
info = {
    "bones": {b.name: (b.parent.name if b.parent else None) for b in arm.data.bones},
    "vertex_groups": sorted({g.name for o in meshes for g in o.vertex_groups}),
    "actions": actions,
    "fps": scene.render.fps / scene.render.fps_base,
}
# Pose with the action of the requested clip and read the evaluated, deformed mesh.
action = next(a for a in bpy.data.actions if a.name.startswith(clip))
arm.animation_data_create()
arm.animation_data.action = action
scene.frame_set(0)
frame = time * info["fps"]
scene.frame_set(int(frame), subframe=frame - int(frame))
deps = bpy.context.evaluated_depsgraph_get()
pts = []
for o in meshes:
    ev = o.evaluated_get(deps)
    me = ev.to_mesh()
    mw = numpy.array(ev.matrix_world)
    co = numpy.empty(len(me.vertices) * 3)
    me.vertices.foreach_get("co", co)
    co = co.reshape(-1, 3) @ mw[:3, :3].T + mw[:3, 3]
    pts.append(co)
    ev.to_mesh_clear()
p = numpy.vstack(pts)
info["posed"] = numpy.stack([p[:, 0], p[:, 2], -p[:, 1]], axis=1).tolist()   # Blender Z-up -> glTF Y-up
with open(out, "w") as f:
    json.dump(info, f)
