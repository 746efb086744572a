"""The import direction of the package: core -> gltf / geometry -> stages -> metrics and the
report -> pipeline -> command line. A module imports only from layers below its own (or, in a
subpackage, its siblings); the viewer imports public skinmixer names only."""

import ast
from pathlib import Path

from conftest import ROOT

# Layer of every module, lowest first; a subpackage's modules share its layer.
LAYERS = [
    {"errors", "model", "transforms", "options", "outputs", "memory"},    # core: data, math, atomic writes, heap
    {"keyframes", "limits", "joint_names"},                                # core: track sampling, budgets, names
    {"gltf", "geometry"},                                                  # file format, pure geometry
    {"skinning", "textures"},                                              # evaluation of a model
    {"normalize", "recipe"},
    {"posing", "contact", "planting", "secondary", "burial"},
    {"plan"},                                                              # the stages
    {"fusion", "animation"},
    {"transfer", "placement"},
    {"metrics"},
    {"limb_clearance"},                                                    # measured as the report measures
    {"report", "samples", "info", "clearance"},
    {"pipeline"},                                                          # the API
    {"executors"},                                                         # where build mixes
    {"build"},
    {"cli", "__init__"},                                                   # the command line, the API names
    {"__main__"},                                                          # entry points (python -m ...)
]
RANK = {name: k for k, names in enumerate(LAYERS) for name in names}
# Within the geometry and gltf layer, gltf may use geometry (the reader's normals), not back.
SAME_LAYER = {("gltf", "geometry")}


def _imports(path: Path) -> set[str]:
    """Top-level skinmixer modules (or subpackages) imported by one file."""
    tree = ast.parse(path.read_text())
    rel = path.relative_to(ROOT / "skinmixer").with_suffix("").parts
    out = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom):
            if node.level:
                base = list(rel[:-1])[: len(rel) - node.level] if node.level <= len(rel) else []
                parts = base + (node.module.split(".") if node.module else [])
                if not parts:
                    out |= {a.name for a in node.names}
                    continue
            elif node.module and node.module.split(".")[0] == "skinmixer":
                parts = node.module.split(".")[1:]
            else:
                continue
            if parts:
                out.add(parts[0])
            else:
                out |= {a.name for a in node.names}
        elif isinstance(node, ast.Import):
            for a in node.names:
                if a.name.startswith("skinmixer."):
                    out.add(a.name.split(".")[1])
    own = rel[0] if len(rel) > 1 and rel[-1] != "__main__" else None
    return {m for m in out if m != own}


def test_every_module_imports_downwards_only():
    bad = []
    for path in sorted((ROOT / "skinmixer").rglob("*.py")):
        rel = path.relative_to(ROOT / "skinmixer").with_suffix("").parts
        me = "__main__" if rel[-1] == "__main__" else rel[0]
        assert me in RANK, f"{path}: add {me!r} to a layer of tests/test_layers.py"
        for other in _imports(path):
            if other not in RANK or other == "__version__":
                continue
            if RANK[other] < RANK[me] or (me, other) in SAME_LAYER:
                continue
            bad.append(f"{path.relative_to(ROOT)} imports {other} (layer {RANK[other]} >= {RANK[me]})")
    assert not bad, "\n".join(bad)


def test_the_viewer_uses_public_names_only():
    bad = []
    for path in sorted((ROOT / "viewer").glob("*.py")):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.ImportFrom) and node.module and node.module.startswith("skinmixer"):
                bad += [f"{path.name}: {node.module}.{a.name}" for a in node.names if a.name.startswith("_")]
    assert not bad, bad
