"""glTF 2.0 input and output, kept apart from the algorithms."""

from .reader import read
from .writer import to_glb_bytes, write

__all__ = ["read", "write", "to_glb_bytes"]
