"""MuJoCo's offscreen GL backend, chosen before `mujoco` is first imported (it reads MUJOCO_GL only then).

EGL where it works on this host. Where it does not, MUJOCO_GL stays unset: with MUJOCO_GL=egl and no
usable libEGL, `import mujoco` itself fails (PyOpenGL's EGL platform is None: an AttributeError that
mujoco does not catch), and with it every import of torchrl, so training would not start on a machine
that never renders. Nothing here imports mujoco.
"""

from __future__ import annotations

import os


def prefer_egl() -> str | None:
    """Sets MUJOCO_GL=egl if unset and EGL loads; returns the MUJOCO_GL in effect (None: mujoco's default)."""
    if "MUJOCO_GL" in os.environ:
        return os.environ["MUJOCO_GL"]
    platform = os.environ.get("PYOPENGL_PLATFORM")
    if platform not in (None, "", "egl"):
        return None  # another PyOpenGL platform was asked for; mujoco's EGL backend would refuse it
    os.environ["PYOPENGL_PLATFORM"] = "egl"  # as mujoco.egl sets it, before PyOpenGL's first import
    try:
        from OpenGL import EGL

        EGL.eglQueryString  # noqa: B018  (None's attribute where PyOpenGL found no libEGL)
    except Exception:  # ImportError (no PyOpenGL), AttributeError (no libEGL), OSError (a broken one)
        if platform is None:
            del os.environ["PYOPENGL_PLATFORM"]
        return None
    os.environ["MUJOCO_GL"] = "egl"
    return "egl"
