"""Exception and warning types.

Every failure caused by bad input raises a :class:`SkinmixerError` subclass whose
message is one line, names the file and, for glTF, the JSON location (for example
``fox.glb: accessors[3].count: ...``). The command line turns these into a one-line
message and exit code 2; anything else is an internal failure (exit code 1).
"""

from __future__ import annotations


class SkinmixerError(Exception):
    """Base class of every error that bad input or bad usage can cause."""

    def __reduce__(self):
        # Rebuilt from the constructor's own arguments, so the error crosses a process
        # boundary (a pool of mixes) as itself, not as a failure to unpickle it.
        return self.__class__, getattr(self, "_args", self.args)


class GltfError(SkinmixerError):
    """A glTF / glb file is malformed, unsupported, or not a rigged model.

    Parameters
    ----------
    path : str
        File the problem is in (shown as given by the user).
    pointer : str
        JSON location, e.g. ``"accessors[3].count"``; empty for container problems.
    message : str
        What is wrong, one line.
    """

    def __init__(self, path: str, pointer: str, message: str):
        self._args = (path, pointer, message)
        self.path = str(path)
        self.pointer = pointer
        self.detail = message
        where = f"{self.path}: {pointer}: " if pointer else f"{self.path}: "
        super().__init__(where + message)


class UnsupportedError(GltfError):
    """Valid glTF that uses something this tool cannot process (Draco, points...)."""
