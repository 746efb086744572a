"""skinmixer: build new rigged, skinned, animated characters by mixing parts of existing ones.

An implementation of *SkinMixer: Blending 3D Animated Models* (Nuvoli et al., SIGGRAPH Asia 2022)
as a glb-in, glb-out tool.
"""

from .errors import GltfError, SkinmixerError
from .gltf import read as load
from .gltf import write as save
from .model import Clip, Materials, Mesh, Model, Skeleton, Skin, Track

__version__ = "0.1.0"

__all__ = ["load", "save", "Model", "Mesh", "Skeleton", "Skin", "Clip", "Track", "Materials",
           "SkinmixerError", "GltfError", "__version__"]
