"""Choose MuJoCo's OpenGL backend for headless rendering before ``mujoco`` is imported.

MuJoCo reads ``MUJOCO_GL`` once, when it is first imported.  With a display
nothing is set (GLFW).  Without one: ``egl`` when libEGL is installed
(Debian ``libegl1 libegl-mesa0 libgl1-mesa-dri``), else ``osmesa`` when
libOSMesa is (``libosmesa6``), else ``egl``, whose failure ``gaitzmp render``
then reports in one line.  A value the user set is kept.
"""

from __future__ import annotations

import ctypes.util
import os


def choose_backend() -> str | None:
    """Set ``MUJOCO_GL`` if it is unset and there is no display; returns the value in effect."""
    if os.environ.get("MUJOCO_GL") or os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"):
        return os.environ.get("MUJOCO_GL")
    if ctypes.util.find_library("EGL"):
        backend = "egl"
    elif ctypes.util.find_library("OSMesa"):
        backend = "osmesa"
    else:
        backend = "egl"
    os.environ["MUJOCO_GL"] = backend
    return backend
