"""OpenGL contexts: headless EGL first, OSMesa as the fallback (toolchain notes section 5)."""

from __future__ import annotations

import ctypes


def _osmesa():
    import moderngl

    osm = ctypes.CDLL("libOSMesa.so.8")
    osm.OSMesaCreateContextAttribs.restype = ctypes.c_void_p
    osm.OSMesaCreateContextAttribs.argtypes = [ctypes.POINTER(ctypes.c_int), ctypes.c_void_p]
    osm.OSMesaMakeCurrent.argtypes = [ctypes.c_void_p, ctypes.c_void_p, ctypes.c_uint, ctypes.c_int, ctypes.c_int]
    osm.OSMesaGetProcAddress.restype = ctypes.c_void_p
    osm.OSMesaGetProcAddress.argtypes = [ctypes.c_char_p]
    attrs = (ctypes.c_int * 11)(0x22, 0x1908, 0x30, 24, 0x33, 0x34, 0x36, 3, 0x37, 3, 0)   # RGBA, depth 24, core 3.3
    ctx = osm.OSMesaCreateContextAttribs(attrs, None)
    buf = (ctypes.c_ubyte * 16)()
    osm.OSMesaMakeCurrent(ctx, buf, 0x1401, 2, 2)

    class Loader:
        def load_opengl_function(self, name):
            return osm.OSMesaGetProcAddress(name.encode()) or 0

        def release(self):
            pass

    moderngl.init_context(loader=Loader())
    c = moderngl.get_context()
    c._keep = (osm, ctx, buf)      # the buffer and library must outlive the context
    return c


def headless():
    """A moderngl context without a display: EGL (llvmpipe on CPU-only machines), else OSMesa.

    The first of the two silent traps is handled by the renderer (it always draws into its
    own framebuffer); transform feedback likewise runs with a framebuffer bound.
    """
    import moderngl

    try:
        return moderngl.create_standalone_context(require=330, backend="egl")
    except Exception as egl_error:
        try:
            return _osmesa()
        except Exception:
            raise RuntimeError(f"no headless OpenGL: EGL failed ({egl_error}) and OSMesa is not available") from None
