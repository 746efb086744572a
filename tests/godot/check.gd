# Run by Godot 3 (godot3-server --path PROJECT -s check.gd): load every imported glb of the
# project and print what a real engine sees, as JSON, to the file named by SKINMIXER_GODOT_OUT.
# For each glb: the skeleton's bone names and parents (in index order), every animation with
# its length, and for each animation the world transform of every bone at 0.3 and 0.7 of its
# length. A marker line ends the run: Godot exits 0 even when a script fails.
extends SceneTree

const FRACTIONS = [0.3, 0.7]


func _find(node, cls):
	if node.is_class(cls):
		return node
	for c in node.get_children():
		var found = _find(c, cls)
		if found != null:
			return found
	return null


func _flat(t):
	# A Transform as 12 numbers: the basis columns x, y, z, then the origin.
	return [t.basis.x.x, t.basis.x.y, t.basis.x.z, t.basis.y.x, t.basis.y.y, t.basis.y.z,
			t.basis.z.x, t.basis.z.y, t.basis.z.z, t.origin.x, t.origin.y, t.origin.z]


func _inspect(path):
	var out = {"file": path}
	var packed = load(path)
	if packed == null:
		out["error"] = "not imported"
		return out
	var scene = packed.instance()
	get_root().add_child(scene)
	var sk = _find(scene, "Skeleton")
	var ap = _find(scene, "AnimationPlayer")
	if sk == null:
		out["error"] = "no Skeleton node"
		scene.free()
		return out
	var bones = []
	for i in range(sk.get_bone_count()):
		bones.append([sk.get_bone_name(i), sk.get_bone_parent(i)])
	out["bones"] = bones
	var anims = []
	if ap != null:
		for a in ap.get_animation_list():
			var length = ap.get_animation(a).length
			var samples = []
			for f in FRACTIONS:
				var t = f * length
				for i in range(sk.get_bone_count()):
					sk.set_bone_pose(i, Transform())
				ap.play(a)
				ap.seek(t, true)
				var world = []
				for i in range(sk.get_bone_count()):
					world.append(_flat(sk.global_transform * sk.get_bone_global_pose(i)))
				samples.append({"time": t, "world": world})
			ap.stop()
			anims.append({"name": a, "length": length, "samples": samples})
	out["animations"] = anims
	scene.free()
	return out


func _init():
	var f = File.new()
	var results = []
	for path in OS.get_environment("SKINMIXER_GODOT_FILES").split(";"):
		results.append(_inspect(path))
	f.open(OS.get_environment("SKINMIXER_GODOT_OUT"), File.WRITE)
	f.store_string(to_json(results))
	f.close()
	print("SKINMIXER_GODOT_CHECK_DONE")
	quit(0)
