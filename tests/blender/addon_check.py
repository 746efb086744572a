"""Run inside Blender: install and enable the SkinMixer add-on as a user would, import a recipe
with it, try a broken recipe, export the imported armature as a glb input; print JSON.

blender -b --factory-startup --python-exit-code 1 --python addon_check.py -- ADDON.py EXE RECIPE BAD OUTDIR OUT.json
"""
import json
import sys

import numpy

numpy.bool = numpy.bool_   # Debian's Blender 3.4 glTF add-on uses numpy.bool (gone in numpy 1.24)
import bpy  # noqa: E402

addon, exe, recipe, bad, outdir, out = sys.argv[sys.argv.index("--") + 1:][:6]
bpy.ops.wm.read_factory_settings(use_empty=True)
bpy.ops.preferences.addon_install(filepath=addon)
bpy.ops.preferences.addon_enable(module="skinmixer_addon")
bpy.context.preferences.addons["skinmixer_addon"].preferences.executable = exe
info = {
    "menus": {
        "import": any(getattr(f, "__name__", "") == "_menu_import" for f in bpy.types.TOPBAR_MT_file_import._dyn_ui_initialize()),
        "export": any(getattr(f, "__name__", "") == "_menu_export" for f in bpy.types.TOPBAR_MT_file_export._dyn_ui_initialize()),
    },
}
info["import"] = list(bpy.ops.import_scene.skinmixer_recipe(filepath=recipe))
arm = next(o for o in bpy.context.scene.objects if o.type == "ARMATURE")
info["bones"] = [b.name for b in arm.data.bones]
info["actions"] = sorted(a.name for a in bpy.data.actions)
info["meshes"] = sum(o.type == "MESH" for o in bpy.context.scene.objects)
try:
    bpy.ops.import_scene.skinmixer_recipe(filepath=bad)
    info["bad"] = "no error"
except RuntimeError as e:
    info["bad"] = str(e)
bpy.ops.object.select_all(action="DESELECT")
arm.select_set(True)
bpy.context.view_layer.objects.active = arm
info["export"] = list(bpy.ops.export_scene.skinmixer_inputs(directory=outdir))
with open(out, "w") as f:
    json.dump(info, f)
