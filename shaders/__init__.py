"""GLSL sources of the viewer, installed as ``skinmixer_shaders`` (the folder is ``shaders/``)."""

from importlib import resources


def source(name: str, defines: dict | None = None) -> str:
    """Text of shader file ``name``: ``#include "file"`` lines expanded (GLSL has none),
    ``#define`` lines inserted after ``#version``."""
    text = resources.files(__name__).joinpath(name).read_text()
    lines = []
    for line in text.splitlines():
        if line.startswith("#include"):
            lines.append(resources.files(__name__).joinpath(line.split('"')[1]).read_text())
        else:
            lines.append(line)
    text = "\n".join(lines)
    if defines:
        head, _, rest = text.partition("\n")
        text = head + "\n" + "".join(f"#define {k} {v}\n" for k, v in defines.items()) + rest
    return text
