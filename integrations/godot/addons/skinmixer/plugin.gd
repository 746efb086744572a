# SkinMixer for Godot 4.4+: registers the recipe importer, and re-imports a recipe when it or
# one of its input glb files changes (Godot watches only the recipe, and only when the editor
# window gets the focus back).
#
# The Godot 3 version (../../godot3/addons/skinmixer) differs in names only, except that
# Godot 3 cannot re-import a file on request: it touches the recipe instead.
@tool
extends EditorPlugin

const RecipeImport = preload("recipe_import.gd")
const CHECK_EVERY_S = 2.0

var importer
var timer


func _enter_tree():
	if not ProjectSettings.has_setting(RecipeImport.EXE_SETTING):
		ProjectSettings.set_setting(RecipeImport.EXE_SETTING, "skinmixer")
	ProjectSettings.set_initial_value(RecipeImport.EXE_SETTING, "skinmixer")
	ProjectSettings.add_property_info({"name": RecipeImport.EXE_SETTING, "type": TYPE_STRING,
			"hint": PROPERTY_HINT_GLOBAL_FILE})
	importer = RecipeImport.new()
	add_import_plugin(importer)
	timer = Timer.new()
	timer.wait_time = CHECK_EVERY_S
	timer.timeout.connect(_check_inputs)
	add_child(timer)
	timer.start()


func _exit_tree():
	remove_import_plugin(importer)
	importer = null
	timer.queue_free()


func _check_inputs():
	var stale = RecipeImport.stale_recipes()
	var fs = EditorInterface.get_resource_filesystem()
	if not stale.is_empty() and not fs.is_scanning() and not fs.is_importing():
		fs.reimport_files(PackedStringArray(stale))
