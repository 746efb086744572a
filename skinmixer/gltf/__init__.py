"""glTF 2.0 input and output, kept apart from the algorithms."""

from .read import read
from .write import write, to_glb_bytes

__all__ = ["read", "write", "to_glb_bytes"]
