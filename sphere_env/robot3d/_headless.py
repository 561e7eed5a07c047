"""Offscreen rendering set-up for MuJoCo, in one place.

MuJoCo reads ``MUJOCO_GL`` when it is first imported, so this module is imported by the
package before anything imports ``mujoco``: on a headless Linux machine with no backend chosen
it selects EGL.
"""

from __future__ import annotations

import os
import sys

if (
    sys.platform.startswith("linux")
    and "mujoco" not in sys.modules
    and "MUJOCO_GL" not in os.environ
    and not os.environ.get("DISPLAY")
    and not os.environ.get("WAYLAND_DISPLAY")
):
    os.environ["MUJOCO_GL"] = "egl"


def offscreen_renderer(model, height: int, width: int):
    """A ``mujoco.Renderer``, or a ``RuntimeError`` saying which libraries are missing."""
    import mujoco

    try:
        return mujoco.Renderer(model, height, width)
    except Exception as exc:  # the GL backends raise many kinds
        backend = os.environ.get("MUJOCO_GL", "(unset: glfw, needs a display)")
        raise RuntimeError(
            "render_mode='rgb_array' needs an offscreen OpenGL context, and none could "
            f"be created with MUJOCO_GL={backend}: {exc}. Install EGL (libegl1 and a "
            "GPU driver or Mesa's EGL, e.g. libegl-mesa0) and set MUJOCO_GL=egl, or "
            "install OSMesa (libosmesa6) with PyOpenGL and set MUJOCO_GL=osmesa, "
            "before mujoco is first imported."
        ) from exc
