"""A headless camera on the machine for ``render_mode="rgb_array"``, whatever was imported first.

MuJoCo's Python package picks its OpenGL backend once, when ``mujoco`` is first imported (it reads
``MUJOCO_GL`` then), and ``mujoco.Renderer`` uses that choice: a process that imported mujoco before
anyone set ``MUJOCO_GL=egl`` on a machine without a display gets GLFW, which cannot open a window, and the
renderer fails ("an OpenGL platform library has not been loaded") or aborts the process. So the camera
makes its own context with the backend chosen here, at the moment it is needed — ``MUJOCO_GL`` if set,
else GLFW where there is a display and EGL where there is none — and draws through MuJoCo's C renderer
itself (``MjrContext``, ``mjv_updateScene``, ``mjr_render``, ``mjr_readPixels``), never through
``mujoco.Renderer``'s import-time choice. The scene is ``models/scene.xml`` (the floor, the lights, the
cameras) with the run's lever arms; the view is the scene's ``front`` camera.
"""

from __future__ import annotations

import ctypes.util
import os
from importlib.resources import as_file

import numpy as np

from ..errors import InputError

BACKENDS = ("egl", "osmesa", "glfw")


def backend() -> str:
    """The OpenGL backend the camera will use (module docstring)."""
    from ..sinks import display_available

    chosen = os.environ.get("MUJOCO_GL", "").strip().lower()
    if chosen in ("", "enable", "enabled", "on", "true", "1"):
        return "glfw" if display_available() else "egl"
    return chosen


def _context(name: str, width: int, height: int):
    """An OpenGL context of backend ``name`` made current, or an InputError saying what is missing."""
    if name not in BACKENDS:
        raise InputError("MUJOCO_GL", f"the camera renders with one of {', '.join(BACKENDS)}; got {name!r}")
    if name == "osmesa" and os.environ.get("PYOPENGL_PLATFORM", "osmesa") != "osmesa":
        raise InputError(
            "PYOPENGL_PLATFORM",
            f"must be unset or 'osmesa' with MUJOCO_GL=osmesa; got {os.environ['PYOPENGL_PLATFORM']!r}",
        )
    library = {"egl": "EGL", "osmesa": "OSMesa"}.get(name)
    if library is not None and ctypes.util.find_library(library) is None:  # before MuJoCo's own attempt
        raise InputError(
            "render_mode",
            f"'rgb_array' needs an OpenGL context: MUJOCO_GL={name} needs lib{library}, which this machine does not "
            "have; install EGL (libegl1 and a GPU or Mesa driver) or OSMesa (libosmesa6) and set MUJOCO_GL=egl or "
            "osmesa — or use render_mode='rerun'",
        )
    try:
        if name == "egl":
            from mujoco.egl import GLContext
        elif name == "osmesa":
            from mujoco.osmesa import GLContext
        else:
            from mujoco.glfw import GLContext
        ctx = GLContext(width, height)
        ctx.make_current()
    except Exception as exc:  # noqa: BLE001 - any failure to make a context: say which backend and why
        raise InputError(
            "render_mode",
            f"'rgb_array' needs an OpenGL context and none could be made with {name} ({type(exc).__name__}: "
            f"{exc}); headless, install EGL (libegl1 and a GPU or Mesa driver) or OSMesa (libosmesa6) and set "
            "MUJOCO_GL=egl or osmesa — or use render_mode='rerun'",
        ) from None
    return ctx


class Camera:
    """Frames of the machine at given angles: ``camera(yaw, pitch)`` -> (height, width, 3) uint8."""

    def __init__(self, params, width: int, height: int):
        import mujoco

        from ..model import place_rotors
        from ..resources import model_file
        from ..trms import MODELS

        with as_file(model_file("scene.xml")) as scene:  # a file beside trms.xml, which it includes
            spec = mujoco.MjSpec.from_file(str(scene))
        model_of = next(m for m in MODELS.values() if isinstance(params, m.params_class))
        place_rotors(spec, *model_of.lever_arms(params))
        spec.visual.global_.offwidth = max(width, spec.visual.global_.offwidth)
        spec.visual.global_.offheight = max(height, spec.visual.global_.offheight)
        self.model = m = spec.compile()
        self.data = mujoco.MjData(m)
        self._yaw = int(m.joint("yaw").qposadr[0])
        self._pitch = int(m.joint("pitch").qposadr[0])
        self._gl = _context(backend(), width, height)
        try:
            self._mjr = mujoco.MjrContext(m, mujoco.mjtFontScale.mjFONTSCALE_150)
            mujoco.mjr_setBuffer(mujoco.mjtFramebuffer.mjFB_OFFSCREEN, self._mjr)
        except Exception as exc:  # noqa: BLE001 - the context exists but cannot draw
            self._gl.free()
            raise InputError("render_mode", f"'rgb_array': MuJoCo cannot draw in this OpenGL context ({exc})") from None
        self._scene = mujoco.MjvScene(m, maxgeom=1000)
        self._option = mujoco.MjvOption()
        self._camera = mujoco.MjvCamera()
        self._camera.type = mujoco.mjtCamera.mjCAMERA_FIXED
        self._camera.fixedcamid = m.camera("front").id
        self._rect = mujoco.MjrRect(0, 0, width, height)
        self._pixels = np.empty((height, width, 3), dtype=np.uint8)

    def __call__(self, yaw: float, pitch: float) -> np.ndarray:
        import mujoco

        m, d = self.model, self.data
        d.qpos[self._yaw], d.qpos[self._pitch] = yaw, pitch
        mujoco.mj_forward(m, d)
        self._gl.make_current()
        mujoco.mjv_updateScene(m, d, self._option, None, self._camera, mujoco.mjtCatBit.mjCAT_ALL, self._scene)
        mujoco.mjr_render(self._rect, self._scene, self._mjr)
        mujoco.mjr_readPixels(self._pixels, None, self._rect, self._mjr)
        return np.flipud(self._pixels).copy()  # OpenGL's rows start at the bottom

    def close(self) -> None:
        """Free MuJoCo's GL objects in this camera's own context (freed in another one, they would be that
        context's objects: a later camera's frames turn to noise), then the context."""
        gl, self._gl = getattr(self, "_gl", None), None
        if gl is not None:
            gl.make_current()
            self._mjr.free()
            gl.free()

    def __del__(self):
        try:
            self.close()
        except (AttributeError, TypeError):  # interpreter shutdown: EGL's module is gone, the process frees all
            pass
