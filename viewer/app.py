"""``skinmixer view``: an interactive window (glfw) around the same renderer, on a glb or on a
recipe (issue 21).

Mouse: left drag orbits, right drag pans, wheel zooms; hovering shows the joint under the
cursor (``model:joint``, its weights as a heat map), a click copies that reference to the
clipboard and prints it. Keys: space play / pause, N / P next / previous clip, D toggles
LBS / DQS, K the skeleton, J the junction highlight, W the weight heat map ([ and ] pick the
joint), R resets the camera, H the overlay, Esc quits.

On a recipe: Tab shows the inputs side by side or the result; A selects the next graft;
, and . scale its donor down / up, 1 2 3 turn it about x y z (Shift: the other way), the
arrows and Page Up / Down move its offset along x, y, z. Each edit is written to the recipe
and mixed again: first the fast preview, then the full mix, in a child process (the window
keeps drawing); a failed mix keeps the last good result and shows the error.
"""

from __future__ import annotations

import dataclasses
import json
import sys
import time
from pathlib import Path

import numpy as np

from skinmixer.gltf import read
from skinmixer.model import Clip, Model
from skinmixer.skinning import global_transforms, lbs, local_poses

from . import recipe_edit
from .overlay import GREEN, ORANGE, RED, WHITE, draw_lines
from .picking import pick_joint
from .renderer import Renderer, _view

_YAW, _PITCH = 35.0, 12.0        # the camera's start, and where R puts it back


@dataclasses.dataclass
class _ViewState:
    """What the window shows and the mouse drags in progress; the callbacks change it, each frame reads it."""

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
    press: tuple[float, float] = (0.0, 0.0)      # cursor where the left button went down
    cursor: tuple[float, float] = (-1e9, -1e9)
    hover: tuple[int, int] = (-1, -1)            # (view, joint) under the cursor
    picked: str = ""
    inputs: bool = False                         # recipe: the inputs side by side instead of the result
    action: int = 0                              # recipe: the selected graft (index into the editable ones)
    overlay: bool = True
    note: str = ""                               # the last edit, shown in the overlay

    def reset_camera(self) -> None:
        self.yaw, self.pitch, self.zoom, self.offset = _YAW, _PITCH, 1.0, np.zeros(3)


class _View:
    """One model drawn in a part of the window: its renderer, the box the camera frames
    (its rest pose's, kept when a new mix swaps in so that the camera stays), the model
    names of its joints for picking."""

    def __init__(self, model: Model, size, ctx, label: str, names: list[str], box=None):
        self.model, self.label, self.names = model, label, names
        self.r = Renderer(model, size, ctx=ctx)
        if box is None:
            rest = lbs(model.mesh.positions, model.skin, self.r.matrices(None, 0.0)[0])
            box = (rest.min(0), rest.max(0))
        self.box = box

    def bounds(self, st: _ViewState):
        lo0, hi0 = self.box
        centre, half = (lo0 + hi0) / 2 + st.offset, (hi0 - lo0) / 2 * st.zoom
        return centre - half, centre + half

    def clip(self, name: str | None) -> Clip | None:
        return next((c for c in self.model.clips if c.name == name), None)

    def joints_on_screen(self, st: _ViewState, clip: Clip | None, t: float) -> np.ndarray:
        sk = self.model.skeleton
        G = global_transforms(sk, *local_poses(sk, clip, [t]))[0]
        return self.r.project(G[:, :3, 3], self.bounds(st), st.yaw, st.pitch)


class App:
    """The window on a model (``recipe`` None) or on a recipe's mixes."""

    def __init__(self, model: Model | None = None, recipe=None, watch: bool = False, size=(1024, 768),
                 hooks: dict | None = None):
        self.size = tuple(size)
        self.recipe = Path(recipe) if recipe else None
        self.hooks = hooks or {}
        self.session = None
        self.result = None
        self.views: list[_View] = []
        self.input_views: list[_View] = []
        self.frames = 0
        self.full_results = 0
        self.log = open(self.hooks["frame_log"], "w") if self.hooks.get("frame_log") else None
        self.win, self.ctx = _open_window(self.recipe.name if self.recipe else model.name, self.size)
        if self.recipe:
            from .session import MixSession
            self.session = MixSession(self.recipe, watch=watch)
        else:
            self.views = [_View(model, self.size, self.ctx, model.name, [model.name] * model.skeleton.n_joints)]
        self.st = _ViewState()
        # The clip shown, by name (None: the rest pose): a new mix keeps it where it has it.
        self.clip_name = model.clips[0].name if model is not None and model.clips else None
        self.screen_fbo = None
        self._bind_controls()

    # --- events ------------------------------------------------------------------------------
    def _event(self, **kw) -> None:
        if self.log:
            self.log.write(json.dumps({"frame": self.frames, **kw}) + "\n")
            self.log.flush()

    def _shown(self) -> list[_View]:
        return self.input_views if self.st.inputs and self.input_views else self.views

    def _bind_controls(self) -> None:
        import glfw
        win, st = self.win, self.st
        glfw.set_key_callback(win, lambda w, key, sc, action, mods: self.on_key(key, action, mods))
        glfw.set_mouse_button_callback(win, lambda w, b, action, mods: self.on_button(b, action))
        glfw.set_cursor_pos_callback(win, lambda w, x, y: self.on_move(x, y))
        glfw.set_scroll_callback(win, lambda w, dx, dy: setattr(st, "zoom", float(np.clip(st.zoom * 0.9 ** dy,
                                                                                             0.1, 10))))

    def on_key(self, key, action, mods=0) -> None:
        import glfw
        if action not in (glfw.PRESS, glfw.REPEAT):
            return
        st = self.st
        views = self._shown()
        model = views[0].model if views else None
        shift = -1 if mods & glfw.MOD_SHIFT else 1
        if key == glfw.KEY_ESCAPE:
            glfw.set_window_should_close(self.win, True)
        elif key == glfw.KEY_SPACE:
            st.play = not st.play
        elif key in (glfw.KEY_N, glfw.KEY_P) and model is not None and model.clips:
            names = [c.name for c in model.clips]
            k = names.index(self.clip_name) if self.clip_name in names else 0
            self.clip_name = names[(k + (1 if key == glfw.KEY_N else -1)) % len(names)]
            st.t = 0.0
        elif key == glfw.KEY_D:
            st.skinning = "dqs" if st.skinning == "lbs" else "lbs"
        elif key == glfw.KEY_K:
            st.skeleton = not st.skeleton
        elif key == glfw.KEY_J:
            st.mode = "junction" if st.mode != "junction" else "shaded"
            for v in self.views:
                v.r.set_mode(st.mode)
        elif key == glfw.KEY_W:
            st.heat = 0 if st.heat < 0 else -1
        elif key in (glfw.KEY_LEFT_BRACKET, glfw.KEY_RIGHT_BRACKET) and st.heat >= 0 and model is not None:
            st.heat = (st.heat + (1 if key == glfw.KEY_RIGHT_BRACKET else -1)) % model.skeleton.n_joints
        elif key == glfw.KEY_R:
            st.reset_camera()
        elif key == glfw.KEY_H:
            st.overlay = not st.overlay
        elif self.session is not None:
            self._recipe_key(key, shift)

    def _recipe_key(self, key, sign: int) -> None:
        import glfw
        st = self.st
        edits = {glfw.KEY_COMMA: ("scale", 0, -1), glfw.KEY_PERIOD: ("scale", 0, 1),
                 glfw.KEY_1: ("pose", 0, sign), glfw.KEY_2: ("pose", 1, sign), glfw.KEY_3: ("pose", 2, sign),
                 glfw.KEY_LEFT: ("offset", 0, -1), glfw.KEY_RIGHT: ("offset", 0, 1),
                 glfw.KEY_DOWN: ("offset", 1, -1), glfw.KEY_UP: ("offset", 1, 1),
                 glfw.KEY_PAGE_DOWN: ("offset", 2, -1), glfw.KEY_PAGE_UP: ("offset", 2, 1)}
        if key == glfw.KEY_TAB:
            st.inputs = not st.inputs
            st.hover = (-1, -1)
        elif key == glfw.KEY_A:
            n = len(recipe_edit.editable_actions(self._recipe_data() or {}))
            st.action = (st.action + 1) % n if n else 0
        elif key in edits:
            self.edit(*edits[key])

    def _recipe_data(self) -> dict | None:
        try:
            return json.loads(self.recipe.read_text())
        except (OSError, ValueError):
            return None

    def edit(self, what: str, axis: int, sign: int) -> None:
        """One nudge of the selected graft's donor, written to the recipe (which re-mixes)."""
        data = self._recipe_data()
        grafts = recipe_edit.editable_actions(data) if isinstance(data, dict) else []
        if not grafts:
            self.st.note = "no graft to edit (attach / replace)"
            return
        _, model, joint = grafts[self.st.action % len(grafts)]
        diag = float(np.linalg.norm(self.views[0].box[1] - self.views[0].box[0])) if self.views else 1.0
        auto = self.result.auto_scales.get(model) if self.result else None
        new = recipe_edit.nudge(data, model, what, axis, sign, joint, current_scale=auto, diagonal=diag)
        recipe_edit.write_recipe(self.recipe, new)
        spec = new["models"][model]
        value = {"scale": spec.get("scale"), "pose": spec.get("pose", {}).get(joint), "offset": spec.get("offset")}[what]
        self.st.note = f"{model} {what}: {value}"
        print(f"{self.recipe.name}: {model} {what} = {json.dumps(value)}", flush=True)
        self._event(event="edit", model=model, what=what, value=value)
        self.session.start()

    def on_button(self, button, action) -> None:
        import glfw
        st = self.st
        if button == glfw.MOUSE_BUTTON_LEFT:
            if action == glfw.PRESS:
                st.drag = st.cursor
                st.press = st.cursor
            else:
                moved = np.hypot(*np.subtract(st.cursor, st.press))
                st.drag = None
                if moved < 3:
                    self.click()
        elif button == glfw.MOUSE_BUTTON_RIGHT:
            st.pan = st.cursor if action == glfw.PRESS else None

    def click(self) -> None:
        """Copy the hovered joint's reference to the clipboard and print it."""
        import glfw
        v, j = self.st.hover
        if j < 0:
            return
        ref = self._reference(self._shown()[v], j)
        self.st.picked = ref
        glfw.set_clipboard_string(self.win, ref)
        print(ref, flush=True)
        self._event(event="pick", reference=ref)

    def _reference(self, view: _View, j: int) -> str:
        name = view.model.skeleton.names[j]
        if view in self.views and self.session is not None:
            return self.session.origins.get(name, f"{view.label}:{name}")
        return f"{view.names[j]}:{name}"

    def on_move(self, x, y) -> None:
        st = self.st
        st.cursor = (x, y)
        if st.drag is not None:
            x0, y0 = st.drag
            st.yaw += 0.4 * (x - x0)
            st.pitch = float(np.clip(st.pitch + 0.4 * (y - y0), -89, 89))
            st.drag = (x, y)
        if st.pan is not None and self._shown():
            x0, y0 = st.pan
            lo0, hi0 = self._shown()[0].box
            scale = float(np.abs(hi0 - lo0).max()) * st.zoom / self.size[1]
            st.offset = st.offset - _view(st.yaw, st.pitch).T @ np.array([(x - x0) * scale, -(y - y0) * scale, 0.0])
            st.pan = (x, y)

    # --- mixes -------------------------------------------------------------------------------
    def _take(self, res) -> None:
        """Swap a finished mix in, keeping the camera, the clip and its time."""
        old_box = self.views[0].box if self.views else None
        names = [res.model.name] * res.model.skeleton.n_joints
        self.views = [_View(res.model, self.size, self.ctx, "result", names, box=old_box)]
        if self.st.mode != "shaded":
            self.views[0].r.set_mode(self.st.mode)
        self.result = res
        if self.clip_name not in [c.name for c in res.model.clips]:
            self.clip_name = res.model.clips[0].name if res.model.clips else None
        if not self.input_views:
            self._load_inputs()
        self._event(event="result", kind=res.kind, mixes=self.session.mixes)

    def _load_inputs(self) -> None:
        """The recipe's input models side by side (for picking their joints)."""
        from skinmixer.recipe import load_recipe
        try:
            rec = load_recipe(self.recipe)
        except Exception:        # the error is the mix's to show
            return
        n = max(1, len(rec.models))
        size = (self.size[0] // n, self.size[1])
        self.input_views = []
        for name, spec in rec.models.items():
            m = read(spec.path)
            self.input_views.append(_View(m, size, self.ctx, name, [name] * m.skeleton.n_joints))

    # --- the loop ----------------------------------------------------------------------------
    def _hover(self, clip_time) -> None:
        st = self.st
        views = self._shown()
        st.hover = (-1, -1)
        if not views:
            return
        w = self.size[0] // len(views)
        v = int(np.clip(st.cursor[0] // max(w, 1), 0, len(views) - 1))
        view = views[v]
        clip = view.clip(self.clip_name)
        screen = view.joints_on_screen(st, clip, clip_time(clip))
        j = pick_joint(screen, view.model.skeleton.parents, (st.cursor[0] - v * w, st.cursor[1]))
        st.hover = (v, j)

    def _frame(self, clip_time) -> np.ndarray:
        st = self.st
        views = self._shown()
        if not views:
            img = np.full((self.size[1], self.size[0], 3), (237, 240, 245), dtype=np.uint8)
        else:
            parts = []
            for k, view in enumerate(views):
                clip = view.clip(self.clip_name)
                heat = st.hover[1] if st.hover[0] == k and st.hover[1] >= 0 else st.heat
                parts.append(view.r.render(clip, clip_time(clip), st.skinning, st.yaw, st.pitch,
                                           bounds=view.bounds(st), heat_joint=heat, skeleton=st.skeleton))
            img = np.hstack(parts)
            if img.shape[1] < self.size[0]:
                img = np.pad(img, ((0, 0), (0, self.size[0] - img.shape[1]), (0, 0)), constant_values=237)
        if st.overlay:
            img = draw_lines(img, self._overlay_lines(views))
        return img

    def _overlay_lines(self, views) -> list:
        st = self.st
        lines = []
        s = self.session
        if s is not None:
            what = "inputs (Tab: result)" if st.inputs else f"result: {self.result.kind if self.result else 'none yet'}"
            busy = {"preview": "  | mixing: preview...", "full": "  | mixing: full mix..."}.get(s.state, "")
            lines.append((f"{self.recipe.name} | {what}{busy}", WHITE))
        clip = views[0].clip(self.clip_name) if views else None
        lines.append((f"clip: {clip.name if clip else 'rest'}  t={st.t:.2f}  {st.skinning.upper()}", WHITE))
        v, j = st.hover
        if j >= 0:
            lines.append((f"joint: {self._reference(views[v], j)}  (click copies)", GREEN))
        if st.picked:
            lines.append((f"picked: {st.picked}", GREEN))
        if s is not None:
            grafts = recipe_edit.editable_actions(self._recipe_data() or {})
            if grafts:
                i, model, joint = grafts[st.action % len(grafts)]
                lines.append((f"edit actions[{i}] {model}:{joint}  (A next, , . scale, 1 2 3 turn, arrows move)",
                              WHITE))
            if st.note:
                lines.append((st.note, WHITE))
            if self.result is not None and self.result.kind == "preview":
                lines.append(("preview: the inputs' kept faces, seams open", WHITE))
            elif self.result is not None and self.result.report.get("mesh"):
                m = self.result.report["mesh"]
                lines.append((f"faces {m.get('faces')}, junction {m.get('junction_faces')}, open seam edges "
                              f"{m.get('open_seam_edges')}, warnings {len(self.result.warnings)}", WHITE))
            if s.error:
                lines.append((s.error[:160], RED))
            for w in (self.result.warnings if self.result else [])[:4]:
                lines.append((w[:160], ORANGE))
        return lines

    def _blit(self, img: np.ndarray) -> None:
        if self.screen_fbo is None:
            self.screen_tex = self.ctx.texture(self.size, 3)
            self.screen_fbo = self.ctx.framebuffer(color_attachments=[self.screen_tex])
        self.screen_tex.write(np.ascontiguousarray(img[::-1]).tobytes())
        self.ctx.copy_framebuffer(self.ctx.screen, self.screen_fbo)

    def loop(self, max_frames: int | None = None, screenshot: str | None = None) -> None:
        import glfw
        st, hooks = self.st, self.hooks
        last = time.perf_counter()
        shots = Path(hooks["shots"]) if hooks.get("shots") else None
        record = Path(hooks["record"]) if hooks.get("record") else None
        script = None
        if hooks.get("script"):
            from .script import Script
            script = Script(hooks["script"])
        while not glfw.window_should_close(self.win):
            now = time.perf_counter()
            dt, last = now - last, now
            if self.session is not None:
                error, changes = self.session.error, self.session.changes
                res = self.session.poll()
                if self.session.changes != changes:
                    self._event(event="changed")
                if self.session.error and self.session.error != error:
                    self._event(event="error", error=self.session.error, mixes=self.session.mixes)
                if res is not None:
                    self._take(res)
                    self.full_results += res.kind == "full"
                    if res.kind == "full" and shots:
                        self._pending_shot = shots / f"mix-{self.session.mixes}.png"
            views = self._shown()
            clip = views[0].clip(self.clip_name) if views else None
            if st.play and clip is not None and clip.duration > 0:
                st.t = (st.t + dt) % clip.duration

            def clip_time(c):
                return (c.start + min(st.t, c.duration)) if c is not None else 0.0

            self._hover(clip_time)
            img = self._frame(clip_time)
            self._blit(img)
            glfw.swap_buffers(self.win)
            glfw.poll_events()
            self.frames += 1
            self._event(dt=round(dt, 4), state=self.session.state if self.session else "idle")
            if getattr(self, "_pending_shot", None):
                from PIL import Image
                Image.fromarray(img).save(self._pending_shot)
                self._event(event="shot", path=str(self._pending_shot))
                self._pending_shot = None
            if record:
                from PIL import Image
                Image.fromarray(img).save(record / f"frame-{self.frames:05d}.png")
            if script:
                script.step(self)
            mixes = self.session.mixes if self.session else 0
            done = hooks.get("exit_after_mixes") and mixes >= hooks["exit_after_mixes"] and self.session.state == "idle"
            if done or (script and script.done) or max_frames is not None and self.frames >= max_frames:
                if screenshot:
                    from PIL import Image
                    Image.fromarray(img).save(screenshot)
                break

    def close(self) -> None:
        import glfw
        if self.session is not None:
            self.session.close()
        if self.log:
            self.log.close()
        glfw.destroy_window(self.win)


def run(model: Model | None = None, recipe=None, watch: bool = False, size=(1024, 768), max_frames: int | None = None,
        screenshot: str | None = None, hooks: dict | None = None) -> None:
    """Open a window on ``model`` or on ``recipe``'s mixes and loop until it is closed (or
    ``max_frames`` are drawn)."""
    import warnings

    import glfw

    warnings.filterwarnings("ignore", category=glfw.GLFWError)     # the RuntimeError below says it once
    if not glfw.init():
        raise RuntimeError("cannot open a window (no display?); use `skinmixer render` for headless images")
    try:
        app = App(model, recipe, watch, size, hooks)
        try:
            app.loop(max_frames, screenshot)
        finally:
            app.close()
    finally:
        glfw.terminate()
        sys.stdout.flush()


def _open_window(title: str, size):
    """A current OpenGL 3.3 core window of ``size`` (width, height) pixels and its moderngl context."""
    import glfw
    import moderngl

    glfw.window_hint(glfw.CONTEXT_VERSION_MAJOR, 3)
    glfw.window_hint(glfw.CONTEXT_VERSION_MINOR, 3)
    glfw.window_hint(glfw.OPENGL_PROFILE, glfw.OPENGL_CORE_PROFILE)
    glfw.window_hint(glfw.RESIZABLE, False)
    win = glfw.create_window(size[0], size[1], f"skinmixer view: {title}", None, None)
    if not win:
        raise RuntimeError("cannot create an OpenGL 3.3 window")
    glfw.make_context_current(win)
    return win, moderngl.create_context()
