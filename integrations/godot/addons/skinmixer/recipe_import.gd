# The *.mix.json importer for Godot 4.4+ (the first to match an importer by a multi-dot
# extension, godotengine/godot#100086): runs `skinmixer mix` on the recipe and imports the glb
# it writes with Godot's own glTF importer, as the recipe's scene.
#
# What differs from the Godot 3 version (../../godot3/addons/skinmixer): the virtual methods
# start with "_"; "@tool"; FileAccess, JSON.parse_string / JSON.stringify; OS.execute's
# arguments (no "blocking"); ResourceSaver.save(resource, path); GLTFDocument instead of
# EditorSceneImporter.import_scene_from_other_importer; Godot 3 must claim every *.json.
@tool
extends EditorImportPlugin

const EXE_SETTING = "skinmixer/executable"
const STAMPS = "res://.godot/skinmixer-inputs.json"
# Godot's own defaults bake clips at 30 fps; 120 keeps joints close to the glTF curves.
const BAKE_FPS = 120


func _get_importer_name():
	return "skinmixer.recipe"


func _get_visible_name():
	return "SkinMixer recipe"


func _get_recognized_extensions():
	return ["mix.json"]


func _get_save_extension():
	return "scn"


func _get_resource_type():
	return "PackedScene"


func _get_priority():
	return 2.0


func _get_import_order():
	return 0


func _get_preset_count():
	return 1


func _get_preset_name(preset_index):
	return "Default"


func _get_import_options(path, preset_index):
	return []


func _get_option_visibility(path, option_name, options):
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


func _import(source_file, save_path, options, platform_variants, gen_files):
	var recipe = ProjectSettings.globalize_path(source_file)
	var glb = ProjectSettings.globalize_path(save_path + ".glb")
	var report = ProjectSettings.globalize_path(save_path + ".report.json")
	var recipe_sha = FileAccess.get_sha256(source_file)
	var output = []
	var code = OS.execute(executable(), ["--quiet", "mix", recipe, "-o", glb, "--report", report], output, true)
	if code != 0:
		push_error("skinmixer failed on %s (exit %d): %s" % [source_file, code, _one_line(output)])
		_stamp_failure(source_file, recipe_sha)
		return ERR_COMPILATION_FAILED
	_print_warnings(source_file, report)
	var doc = GLTFDocument.new()
	var state = GLTFState.new()
	var err = doc.append_from_file(glb, state)
	if err != OK:
		push_error("%s: Godot could not import the mixed glb %s" % [source_file, glb])
		return err
	var root = doc.generate_scene(state, BAKE_FPS, false, false)
	root.name = source_file.get_file().get_basename().get_basename()
	var scene = PackedScene.new()
	err = scene.pack(root)
	root.free()
	if err != OK:
		return err
	_stamp(source_file, recipe_sha, report)
	return ResourceSaver.save(scene, "%s.%s" % [save_path, _get_save_extension()])


static func _read_json(path):
	if not FileAccess.file_exists(path):
		return null
	return JSON.parse_string(FileAccess.get_file_as_string(path))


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
	var f = FileAccess.open(STAMPS, FileAccess.WRITE)
	if f != null:
		f.store_string(JSON.stringify(stamps))


static func _stamp_failure(source_file, recipe_sha):
	# A failed mix is not retried until the recipe or an input changes again: the files of
	# its last stamp are stamped as they are now.
	var stamps = _read_json(STAMPS)
	if typeof(stamps) != TYPE_DICTIONARY or not stamps.has(source_file):
		return
	for path in stamps[source_file]:
		stamps[source_file][path] = FileAccess.get_sha256(path)
	stamps[source_file][source_file] = recipe_sha
	var f = FileAccess.open(STAMPS, FileAccess.WRITE)
	if f != null:
		f.store_string(JSON.stringify(stamps))


static func stale_recipes():
	# Recipes imported before whose file or input files changed (or vanished) since.
	var stamps = _read_json(STAMPS)
	var stale = []
	if typeof(stamps) != TYPE_DICTIONARY:
		return stale
	for recipe in stamps:
		if not FileAccess.file_exists(recipe):
			continue
		for path in stamps[recipe]:
			if FileAccess.get_sha256(path) != stamps[recipe][path]:
				stale.append(recipe)
				break
	return stale
