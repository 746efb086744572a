"""skinmixer: build new rigged, skinned, animated characters by mixing parts of existing ones.

An implementation of *SkinMixer: Blending 3D Animated Models* (Nuvoli et al., SIGGRAPH Asia 2022)
as a glb-in, glb-out tool.
"""

__version__ = "0.1.0"

from .errors import GltfError, SkinmixerError  # noqa: E402
from .gltf import read as load  # noqa: E402
from .gltf import write as save  # noqa: E402
from .model import Clip, Materials, Mesh, Model, Skeleton, Skin, Track  # noqa: E402
from .pipeline import Result, mix  # noqa: E402
from .recipe import Recipe, RecipeError, load_recipe  # noqa: E402

__all__ = ["mix", "Result", "Recipe", "RecipeError", "load_recipe", "load", "save", "Model", "Mesh", "Skeleton",
           "Skin", "Clip", "Track", "Materials", "SkinmixerError", "GltfError", "__version__"]
