# The *.mix.json importer for Godot 3: runs `skinmixer mix` on the recipe and imports the
# glb it writes with Godot's own glTF importer, as the recipe's scene.
#
# Godot 3 matches an importer by the last extension only (godotengine/godot#32253), so this
# importer is offered every *.json file and refuses those that are not *.mix.json (Godot then
# logs one import error for each). Godot 4.4+ (../../addons/skinmixer) claims *.mix.json only.
tool
extends EditorImportPlugin

const EXE_SETTING = "skinmixer/executable"
const STAMPS = "res://.import/skinmixer-inputs.json"
# Godot's own defaults bake clips at 15 fps; 120 keeps joints within ~1e-5 of the glTF curves.
const BAKE_FPS = 120


class GltfLoader:
	extends EditorSceneImporter
	func load_glb(path, fps):
		return import_scene_from_other_importer(path, 0, fps)


func get_importer_name():
	return "skinmixer.recipe"


func get_visible_name():
	return "SkinMixer recipe"


func get_recognized_extensions():
	return ["json"]


func get_save_extension():
	return "scn"


func get_resource_type():
	return "PackedScene"


func get_preset_count():
	return 1


func get_preset_name(i):
	return "Default"


func get_import_options(preset):
	return []


func get_option_visibility(option, options):
	return true


static func executable():
	var exe = OS.get_environment("SKINMIXER_EXECUTABLE")
	if exe == "" and ProjectSettings.has_setting(EXE_SETTING):
		exe = ProjectSettings.get_setting(EXE_SETTING)
	return exe if exe != "" else "skinmixer"


static func _one_line(lines):
	# The tool's own one-line error ("skinmixer: error: FILE: problem"), else the last line.
	var last = ""
	for text in lines:
		for line in text.split("\n"):
			if line.begins_with("skinmixer: error:"):
				return line
			if line.strip_edges() != "":
				last = line.strip_edges()
	return last


func import(source_file, save_path, options, platform_variants, gen_files):
	if not source_file.ends_with(".mix.json"):
		push_error("%s: not a SkinMixer recipe (*.mix.json); Godot 3 offers every .json to the recipe importer" % source_file)
		return ERR_FILE_UNRECOGNIZED
	var recipe = ProjectSettings.globalize_path(source_file)
	var glb = ProjectSettings.globalize_path(save_path + ".glb")
	var report = ProjectSettings.globalize_path(save_path + ".report.json")
	var recipe_sha = File.new().get_sha256(source_file)
	var args = ["--quiet", "mix", recipe, "-o", glb, "--report", report]
	var output = []
	var code = OS.execute(executable(), args, true, output, true)
	if code != 0:
		push_error("skinmixer failed on %s (exit %d): %s" % [source_file, code, _one_line(output)])
		_stamp_failure(source_file, recipe_sha)
		return ERR_COMPILATION_FAILED
	_print_warnings(source_file, report)
	var root = GltfLoader.new().load_glb(glb, BAKE_FPS)
	if root == null:
		push_error("%s: Godot could not import the mixed glb %s" % [source_file, glb])
		return ERR_CANT_CREATE
	root.name = source_file.get_file().get_basename().get_basename()
	var scene = PackedScene.new()
	var err = scene.pack(root)
	root.free()
	if err != OK:
		return err
	_stamp(source_file, recipe_sha, report)
	return ResourceSaver.save("%s.%s" % [save_path, get_save_extension()], scene)


static func _read_json(path):
	var f = File.new()
	if f.open(path, File.READ) != OK:
		return null
	var parsed = JSON.parse(f.get_as_text())
	f.close()
	return parsed.result if parsed.error == OK else null


static func _write_json(path, data):
	var f = File.new()
	if f.open(path, File.WRITE) == OK:
		f.store_string(to_json(data))
		f.close()


func _print_warnings(source_file, report):
	var rep = _read_json(report)
	if typeof(rep) == TYPE_DICTIONARY:
		for w in rep.get("warnings", []):
			push_warning("%s: %s" % [source_file, w.get("message", w.get("code", ""))])


static func _stamp(source_file, recipe_sha, report):
	# The sha256 of the recipe (before the mix) and of every input file as the mix read it
	# (the report's): the plugin re-imports the recipe when any of them changes.
	var rep = _read_json(report)
	var files = {source_file: recipe_sha}
	if typeof(rep) == TYPE_DICTIONARY:
		for name in rep.get("inputs", {}):
			var entry = rep["inputs"][name]
			files[entry.get("path", "")] = entry.get("sha256", "")
	var stamps = _read_json(STAMPS)
	if typeof(stamps) != TYPE_DICTIONARY:
		stamps = {}
	stamps[source_file] = files
	_write_json(STAMPS, stamps)


static func _stamp_failure(source_file, recipe_sha):
	# A failed mix is not retried until the recipe or an input changes again: the files of
	# its last stamp are stamped as they are now.
	var stamps = _read_json(STAMPS)
	if typeof(stamps) != TYPE_DICTIONARY or not stamps.has(source_file):
		return
	for path in stamps[source_file]:
		stamps[source_file][path] = File.new().get_sha256(path)
	stamps[source_file][source_file] = recipe_sha
	_write_json(STAMPS, stamps)


static func stale_recipes():
	# Recipes imported before whose file or input files changed (or vanished) since.
	var stamps = _read_json(STAMPS)
	var stale = []
	if typeof(stamps) != TYPE_DICTIONARY:
		return stale
	for recipe in stamps:
		if not File.new().file_exists(recipe):
			continue
		for path in stamps[recipe]:
			if File.new().get_sha256(path) != stamps[recipe][path]:
				stale.append(recipe)
				break
	return stale


static func touch(recipe):
	# Godot 3.2's scan re-imports a source whose modification time changed and whose content
	# differs from its record of the last import (the .md5 file beside the imported scene):
	# the record is removed and the recipe rewritten with the bytes it has.
	var f = File.new()
	if f.open(recipe + ".import", File.READ) == OK:
		for line in f.get_as_text().split("\n"):
			if line.begins_with("path=\""):
				Directory.new().remove(line.substr(6, line.length() - 7).get_basename() + ".md5")
		f.close()
	if f.open(recipe, File.READ) != OK:
		return
	var data = f.get_buffer(f.get_len())
	f.close()
	if f.open(recipe, File.WRITE) == OK:
		f.store_buffer(data)
		f.close()
