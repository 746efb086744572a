"""SkinMixer for Blender (3.4+): File > Import > SkinMixer recipe (.mix.json) runs
``skinmixer mix`` on the recipe and imports the glb it writes, with its actions; File > Export >
SkinMixer inputs writes each selected armature, with its meshes and actions, as a glb that a
recipe can name.

Install: Edit > Preferences > Add-ons > Install... and pick this file; set the path of the
``skinmixer`` executable in the add-on's preferences when it is not on PATH.
"""

import json
import os
import subprocess
import tempfile

import bpy
from bpy.props import BoolProperty, StringProperty
from bpy_extras.io_utils import ImportHelper

bl_info = {
    "name": "SkinMixer",
    "author": "skinmixer",
    "version": (0, 1, 0),
    "blender": (3, 4, 0),
    "location": "File > Import > SkinMixer recipe; File > Export > SkinMixer inputs",
    "description": "Mix rigged, skinned, animated characters from a *.mix.json recipe",
    "category": "Import-Export",
}


class SkinMixerPreferences(bpy.types.AddonPreferences):
    bl_idname = __name__

    executable: StringProperty(name="skinmixer executable", subtype="FILE_PATH", default="skinmixer",
                               description="Path of the skinmixer command (or its name on PATH)")

    def draw(self, context):
        self.layout.prop(self, "executable")


def _executable(context) -> str:
    prefs = context.preferences.addons.get(__name__)
    exe = os.environ.get("SKINMIXER_EXECUTABLE") or (prefs.preferences.executable if prefs else "")
    return bpy.path.abspath(exe) if exe else "skinmixer"


def one_line(text: str) -> str:
    """The tool's own one-line error ("skinmixer: error: FILE: problem"), else the last line."""
    lines = [ln.strip() for ln in text.splitlines() if ln.strip()]
    return next((ln for ln in lines if ln.startswith("skinmixer: error:")), lines[-1] if lines else "")


class IMPORT_SCENE_OT_skinmixer_recipe(bpy.types.Operator, ImportHelper):
    """Mix the recipe's characters with skinmixer and import the result"""
    bl_idname = "import_scene.skinmixer_recipe"
    bl_label = "Import SkinMixer recipe"
    bl_options = {"REGISTER", "UNDO"}

    filename_ext = ".json"
    filter_glob: StringProperty(default="*.mix.json", options={"HIDDEN"})
    keep_glb: BoolProperty(name="Keep the glb beside the recipe", default=False,
                           description="Write <recipe>.glb and its report next to the recipe instead of a "
                                       "temporary folder")

    def execute(self, context):
        recipe = bpy.path.abspath(self.filepath)
        if not recipe.endswith(".mix.json"):
            self.report({"ERROR"}, f"{recipe}: not a SkinMixer recipe (*.mix.json)")
            return {"CANCELLED"}
        with tempfile.TemporaryDirectory(prefix="skinmixer-") as tmp:
            folder = os.path.dirname(recipe) if self.keep_glb else tmp
            stem = os.path.basename(recipe)[:-len(".mix.json")]
            glb = os.path.join(folder, f"{stem}.glb")
            report = os.path.join(folder, f"{stem}.report.json")
            try:
                r = subprocess.run([_executable(context), "--quiet", "mix", recipe, "-o", glb, "--report", report],
                                   capture_output=True, text=True)
            except OSError as e:
                self.report({"ERROR"}, f"cannot run skinmixer ({e.strerror}): set its path in the add-on's "
                                       "preferences")
                return {"CANCELLED"}
            if r.returncode != 0:
                self.report({"ERROR"}, f"skinmixer failed on {recipe} (exit {r.returncode}): "
                                       f"{one_line(r.stderr + r.stdout)}")
                return {"CANCELLED"}
            with open(report) as f:
                warnings = json.load(f).get("warnings", [])
            # Images of a glb are packed on import, so the temporary folder can go afterwards.
            result = bpy.ops.import_scene.gltf(filepath=glb)
            if "FINISHED" not in result:
                self.report({"ERROR"}, f"{recipe}: Blender could not import the mixed glb")
                return {"CANCELLED"}
        for w in warnings:
            self.report({"WARNING"}, f"{os.path.basename(recipe)}: {w.get('message', w.get('code'))}")
        return {"FINISHED"}


class EXPORT_SCENE_OT_skinmixer_inputs(bpy.types.Operator):
    """Export each selected armature, with the meshes it deforms and its actions, as
    <folder>/<armature>.glb: the inputs of a recipe"""
    bl_idname = "export_scene.skinmixer_inputs"
    bl_label = "Export SkinMixer inputs"

    directory: StringProperty(name="Folder", subtype="DIR_PATH")

    @classmethod
    def poll(cls, context):
        return any(o.type == "ARMATURE" for o in context.selected_objects)

    def invoke(self, context, event):
        context.window_manager.fileselect_add(self)
        return {"RUNNING_MODAL"}

    def execute(self, context):
        folder = bpy.path.abspath(self.directory)
        os.makedirs(folder, exist_ok=True)
        armatures = sorted((o for o in context.selected_objects if o.type == "ARMATURE"), key=lambda o: o.name)
        selected = list(context.selected_objects)
        active = context.view_layer.objects.active
        written = []
        try:
            for arm in armatures:
                meshes = [o for o in context.scene.objects if o.type == "MESH"
                          and (o.parent == arm or any(m.type == "ARMATURE" and m.object == arm for m in o.modifiers))]
                bpy.ops.object.select_all(action="DESELECT")
                for o in [arm, *meshes]:
                    o.select_set(True)
                context.view_layer.objects.active = arm
                path = os.path.join(folder, f"{bpy.path.clean_name(arm.name)}.glb")
                bpy.ops.export_scene.gltf(filepath=path, export_format="GLB", use_selection=True,
                                          export_animations=True, export_skins=True, export_def_bones=False)
                written.append(path)
        finally:
            bpy.ops.object.select_all(action="DESELECT")
            for o in selected:
                o.select_set(True)
            context.view_layer.objects.active = active
        self.report({"INFO"}, f"wrote {len(written)} glb: " + ", ".join(os.path.basename(p) for p in written))
        return {"FINISHED"}


def _menu_import(self, context):
    self.layout.operator(IMPORT_SCENE_OT_skinmixer_recipe.bl_idname, text="SkinMixer recipe (.mix.json)")


def _menu_export(self, context):
    self.layout.operator(EXPORT_SCENE_OT_skinmixer_inputs.bl_idname, text="SkinMixer inputs (.glb per armature)")


CLASSES = (SkinMixerPreferences, IMPORT_SCENE_OT_skinmixer_recipe, EXPORT_SCENE_OT_skinmixer_inputs)


def register():
    for cls in CLASSES:
        bpy.utils.register_class(cls)
    bpy.types.TOPBAR_MT_file_import.append(_menu_import)
    bpy.types.TOPBAR_MT_file_export.append(_menu_export)


def unregister():
    bpy.types.TOPBAR_MT_file_export.remove(_menu_export)
    bpy.types.TOPBAR_MT_file_import.remove(_menu_import)
    for cls in reversed(CLASSES):
        bpy.utils.unregister_class(cls)
