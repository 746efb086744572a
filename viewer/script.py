"""Scripted input for the window (tests and the docs' recording): steps run one after the
other, each frame, through the same handlers the mouse and keyboard use.

Steps (dicts): ``{"wait": "result"}`` until a mix is on screen, ``{"wait": "full",
"count": k}`` until the k-th full mix is; ``{"frames": n}`` n frames; ``{"rest": true}`` the
rest pose from the start camera, playback stopped; ``{"inputs": true}`` the inputs side by
side; ``{"cursor": [x, y]}`` the real cursor put there (glfw warps the X pointer and drops
the motion event of its own warp, so the position is read back from the X server, as a
mouse move would deliver it); ``{"glide": [x, y], "frames": n}`` the cursor moved there
over n frames; ``{"click": true}``; ``{"key": "period"}`` a key press (glfw's KEY_ names);
``{"camera": [yaw, pitch]}`` the view angles in degrees; ``{"clipboard": true}`` prints
what the clipboard holds; ``{"exit": true}``.
"""

from __future__ import annotations


class Script:
    def __init__(self, steps: list[dict]):
        self.steps = list(steps)
        self.k = 0
        self.waited = 0
        self.start = None
        self.done = False

    def step(self, app) -> None:
        """Advance by one frame of ``app`` (an :class:`~skinmixer_viewer.app.App`)."""
        import glfw
        if self.k >= len(self.steps):
            return
        s = self.steps[self.k]
        st = app.st
        if "wait" in s:
            if s["wait"] == "result" and not (app.session is None or app.result is not None):
                return
            if s["wait"] == "full" and app.full_results < s.get("count", 1):
                return
        elif "frames" in s and "glide" not in s:
            self.waited += 1
            if self.waited < s["frames"]:
                return
            self.waited = 0
        elif s.get("rest"):
            st.play, st.t, app.clip_name = False, 0.0, None
            st.reset_camera()
        elif s.get("inputs"):
            if not st.inputs:
                app.on_key(glfw.KEY_TAB, glfw.PRESS)
        elif "cursor" in s:
            glfw.set_cursor_pos(app.win, *s["cursor"])
            self.steps.insert(self.k + 1, {"read_cursor": True})
        elif s.get("read_cursor"):
            app.on_move(*glfw.get_cursor_pos(app.win))
        elif "glide" in s:
            if self.start is None:
                self.start = st.cursor if st.cursor[0] > -1e8 else tuple(s["glide"])
            self.waited += 1
            f = min(1.0, self.waited / max(1, s.get("frames", 1)))
            x = self.start[0] + f * (s["glide"][0] - self.start[0])
            y = self.start[1] + f * (s["glide"][1] - self.start[1])
            glfw.set_cursor_pos(app.win, x, y)
            app.on_move(*glfw.get_cursor_pos(app.win))
            if f < 1.0:
                return
            self.start, self.waited = None, 0
        elif s.get("click"):
            app.on_button(glfw.MOUSE_BUTTON_LEFT, glfw.PRESS)
            app.on_button(glfw.MOUSE_BUTTON_LEFT, glfw.RELEASE)
        elif "key" in s:
            app.on_key(getattr(glfw, f"KEY_{s['key'].upper()}"), glfw.PRESS)
        elif s.get("clipboard"):
            print(f"clipboard: {glfw.get_clipboard_string(app.win).decode()}", flush=True)
        elif "camera" in s:
            st.yaw, st.pitch = (float(v) for v in s["camera"])
        elif s.get("exit"):
            self.done = True
        self.k += 1
