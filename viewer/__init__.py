"""A small OpenGL viewer for skinned glb models: GPU LBS / DQS skinning, headless renders.

Installed as ``skinmixer_viewer`` (the folder is ``viewer/``): ``skinmixer_viewer.context.headless()``
gives an EGL (or OSMesa) context with no display; ``skinmixer_viewer.renderer.Renderer`` draws a
Model at any clip time into an offscreen framebuffer.
"""

from .renderer import Renderer, render_frames

__all__ = ["Renderer", "render_frames"]
