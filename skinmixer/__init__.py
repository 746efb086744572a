"""skinmixer: build new rigged, skinned, animated characters by mixing parts of existing ones.

An implementation of *SkinMixer: Blending 3D Animated Models* (Nuvoli et al., SIGGRAPH Asia 2022)
as a glb-in, glb-out tool.
"""

__version__ = "0.1.0"

from .errors import GltfError, SkinmixerError  # noqa: E402

# The rest loads on first use (PEP 562): the command line starts without numpy, scipy and
# libigl, so a Ctrl-C while they load is the command's to handle, not a traceback.
_LAZY = {"load": ("gltf", "read"), "save": ("gltf", "write"), "mix": ("pipeline", "mix"),
         "Result": ("pipeline", "Result"), "Recipe": ("recipe", "Recipe"), "RecipeError": ("recipe", "RecipeError"),
         "load_recipe": ("recipe", "load_recipe"),
         **{n: ("model", n) for n in ("Clip", "Materials", "Mesh", "Model", "Skeleton", "Skin", "Track")}}


def __getattr__(name):
    if name in _LAZY:
        import importlib
        module, attr = _LAZY[name]
        value = getattr(importlib.import_module(f".{module}", __name__), attr)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'skinmixer' has no attribute {name!r}")


__all__ = ["mix", "Result", "Recipe", "RecipeError", "load_recipe", "load", "save", "Model", "Mesh", "Skeleton",
           "Skin", "Clip", "Track", "Materials", "SkinmixerError", "GltfError", "__version__"]
