"""``skinmixer view``: an interactive window (glfw) around the same renderer.

Mouse: left drag orbits, right drag pans, wheel zooms. Keys: space play / pause, N / P next / previous clip,
D toggles LBS / DQS, K the skeleton, J the junction highlight, W the weight heat map
([ and ] pick the joint), R resets the camera, Esc quits.
"""

from __future__ import annotations

import dataclasses
import time

import numpy as np

from skinmixer.model import Clip, Model
from skinmixer.skinning import lbs

from .renderer import Renderer, _view

_YAW, _PITCH = 35.0, 12.0        # the camera's start, and where R puts it back


@dataclasses.dataclass
class _ViewState:
    """What the window shows and the mouse drags in progress; the callbacks change it, each frame reads it."""

    clip: int                                    # index into model.clips, -1 for the rest pose
    t: float = 0.0                               # seconds since the clip's start
    play: bool = True
    yaw: float = _YAW
    pitch: float = _PITCH
    zoom: float = 1.0                            # half-extent of the frame over the rest pose's
    offset: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros(3))   # (3,) pan, model units
    skinning: str = "lbs"
    skeleton: bool = False
    mode: str = "shaded"
    heat: int = -1                               # joint of the weight heat map, -1 for none
    drag: tuple[float, float] | None = None      # cursor where the orbit drag was last seen
    pan: tuple[float, float] | None = None       # cursor where the pan drag was last seen

    def current_clip(self, model: Model) -> Clip | None:
        return model.clips[self.clip] if self.clip >= 0 else None

    def reset_camera(self) -> None:
        self.yaw, self.pitch, self.zoom, self.offset = _YAW, _PITCH, 1.0, np.zeros(3)


def run(model: Model, size=(1024, 768), max_frames: int | None = None, screenshot: str | None = None) -> None:
    """Open a window on ``model`` and loop until it is closed (or ``max_frames`` are drawn)."""
    import warnings

    import glfw

    warnings.filterwarnings("ignore", category=glfw.GLFWError)     # the RuntimeError below says it once
    if not glfw.init():
        raise RuntimeError("cannot open a window (no display?); use `skinmixer render` for headless images")
    try:
        win, ctx = _open_window(model, size)
        r = Renderer(model, size, ctx=ctx)
        st = _ViewState(clip=0 if model.clips else -1)
        # The camera frames the rest pose, so it stays put while a clip plays.
        rest = lbs(model.mesh.positions, model.skin, r.matrices(None, 0.0)[0])
        rest_box = (rest.min(0), rest.max(0))
        _bind_controls(win, r, st, rest_box)
        _loop(win, ctx, r, st, rest_box, max_frames, screenshot)
    finally:
        glfw.terminate()


def _open_window(model: Model, size):
    """A current OpenGL 3.3 core window of ``size`` (width, height) pixels and its moderngl context."""
    import glfw
    import moderngl

    glfw.window_hint(glfw.CONTEXT_VERSION_MAJOR, 3)
    glfw.window_hint(glfw.CONTEXT_VERSION_MINOR, 3)
    glfw.window_hint(glfw.OPENGL_PROFILE, glfw.OPENGL_CORE_PROFILE)
    win = glfw.create_window(size[0], size[1], f"skinmixer view: {model.name}", None, None)
    if not win:
        raise RuntimeError("cannot create an OpenGL 3.3 window")
    glfw.make_context_current(win)
    return win, moderngl.create_context()


def _bind_controls(win, r: Renderer, st: _ViewState, rest_box) -> None:
    """Keyboard and mouse callbacks of ``win`` that edit ``st``; ``rest_box`` ((3,), (3,)) scales the pan."""
    import glfw

    model = r.model
    lo0, hi0 = rest_box

    def on_key(w, key, sc, action, mods):
        if action != glfw.PRESS:
            return
        if key == glfw.KEY_ESCAPE:
            glfw.set_window_should_close(w, True)
        elif key == glfw.KEY_SPACE:
            st.play = not st.play
        elif key in (glfw.KEY_N, glfw.KEY_P) and model.clips:
            st.clip = (st.clip + (1 if key == glfw.KEY_N else -1)) % len(model.clips)
            st.t = 0.0
        elif key == glfw.KEY_D:
            st.skinning = "dqs" if st.skinning == "lbs" else "lbs"
        elif key == glfw.KEY_K:
            st.skeleton = not st.skeleton
        elif key == glfw.KEY_J:
            st.mode = "junction" if st.mode != "junction" else "shaded"
            r.set_mode(st.mode)
        elif key == glfw.KEY_W:
            st.heat = 0 if st.heat < 0 else -1
        elif key in (glfw.KEY_LEFT_BRACKET, glfw.KEY_RIGHT_BRACKET) and st.heat >= 0:
            st.heat = (st.heat + (1 if key == glfw.KEY_RIGHT_BRACKET else -1)) % model.skeleton.n_joints
        elif key == glfw.KEY_R:
            st.reset_camera()

    def on_button(w, button, action, mods):
        if button == glfw.MOUSE_BUTTON_LEFT:
            st.drag = glfw.get_cursor_pos(w) if action == glfw.PRESS else None
        elif button == glfw.MOUSE_BUTTON_RIGHT:
            st.pan = glfw.get_cursor_pos(w) if action == glfw.PRESS else None

    def on_move(w, x, y):
        if st.drag is not None:
            x0, y0 = st.drag
            st.yaw += 0.4 * (x - x0)
            st.pitch = float(np.clip(st.pitch + 0.4 * (y - y0), -89, 89))
            st.drag = (x, y)
        if st.pan is not None:
            x0, y0 = st.pan
            rot = _view(st.yaw, st.pitch)
            # One pixel of cursor moves the model by one pixel of the frame.
            scale = float(np.abs(hi0 - lo0).max()) * st.zoom / r.size[1]
            st.offset -= rot.T @ np.array([(x - x0) * scale, -(y - y0) * scale, 0.0])
            st.pan = (x, y)

    def on_scroll(w, dx, dy):
        st.zoom = float(np.clip(st.zoom * (0.9 ** dy), 0.1, 10))

    glfw.set_key_callback(win, on_key)
    glfw.set_mouse_button_callback(win, on_button)
    glfw.set_cursor_pos_callback(win, on_move)
    glfw.set_scroll_callback(win, on_scroll)


def _loop(win, ctx, r: Renderer, st: _ViewState, rest_box, max_frames: int | None, screenshot: str | None) -> None:
    """Draw frames until the window closes or ``max_frames`` are drawn, then save the last to ``screenshot``."""
    import glfw

    model = r.model
    lo0, hi0 = rest_box
    last, frames = time.perf_counter(), 0
    while not glfw.window_should_close(win):
        now = time.perf_counter()
        c = st.current_clip(model)
        if st.play and c is not None and c.duration > 0:
            st.t = (st.t + now - last) % c.duration
        last = now
        centre, half = (lo0 + hi0) / 2 + st.offset, (hi0 - lo0) / 2 * st.zoom
        img = r.render(c, (c.start + st.t) if c else 0.0, st.skinning, st.yaw, st.pitch,
                       bounds=(centre - half, centre + half), heat_joint=st.heat, skeleton=st.skeleton)
        ctx.copy_framebuffer(ctx.screen, r.fbo)
        glfw.set_window_title(win, f"skinmixer view: {model.name} | {c.name if c else 'rest'} "
                                   f"t={st.t:.2f} | {st.skinning.upper()}"
                                   + (f" | weights of {model.skeleton.names[st.heat]}" if st.heat >= 0 else ""))
        glfw.swap_buffers(win)
        glfw.poll_events()
        frames += 1
        if max_frames is not None and frames >= max_frames:
            if screenshot:
                from PIL import Image
                Image.fromarray(img).save(screenshot)
            break
