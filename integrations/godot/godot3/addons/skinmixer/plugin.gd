# SkinMixer for Godot 3: registers the recipe importer, and re-imports a recipe when it or one
# of its input glb files changes (Godot watches only the recipe, and only when the editor
# window gets the focus back).
tool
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
	# Before the editor's first scan, and then every few seconds.
	_check_inputs()
	timer = Timer.new()
	timer.wait_time = CHECK_EVERY_S
	timer.connect("timeout", self, "_check_inputs")
	add_child(timer)
	timer.start()


func _exit_tree():
	remove_import_plugin(importer)
	importer = null
	timer.queue_free()


func _check_inputs():
	# A recipe that changed, or whose inputs changed, since its import gets a new
	# modification time, which makes the editor's next scan re-import it.
	var stale = RecipeImport.stale_recipes()
	if stale.empty():
		return
	for recipe in stale:
		RecipeImport.touch(recipe)
	var fs = get_editor_interface().get_resource_filesystem()
	if fs != null and not fs.is_scanning():
		fs.scan_sources()
