"""The GL backend choice made before mujoco's import (tools/headless_gl.py), in fresh interpreters."""

import os
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]


def _run(code: str, tmp_path: Path, broken_egl: bool, **env: str) -> str:
    """Runs code in a fresh interpreter; broken_egl: a PyOpenGL whose EGL platform is missing (as on a host
    without libEGL: `from OpenGL import EGL` raises AttributeError)."""
    paths = [str(REPO)]
    if broken_egl:
        fake = tmp_path / "fake_opengl" / "OpenGL"
        fake.mkdir(parents=True)
        (fake / "__init__.py").write_text("")
        (fake / "platform").mkdir()
        (fake / "platform" / "__init__.py").write_text("")
        (fake / "platform" / "ctypesloader.py").write_text("def loadLibrary(*args, **kwargs):\n    raise OSError\n")
        (fake / "EGL.py").write_text("raise AttributeError(\"'NoneType' object has no attribute 'eglQueryString'\")\n")
        paths.insert(0, str(fake.parent))
    clean = {k: v for k, v in os.environ.items() if k not in ("MUJOCO_GL", "PYOPENGL_PLATFORM")}
    clean.update(env, PYTHONPATH=os.pathsep.join(paths))
    result = subprocess.run(
        [sys.executable, "-c", textwrap.dedent(code)], env=clean, capture_output=True, text=True, timeout=300
    )
    assert result.returncode == 0, result.stderr[-3000:]
    return result.stdout.strip()


def test_without_a_usable_egl_mujoco_gl_stays_unset_and_mujoco_imports(tmp_path):
    out = _run(
        """
        import os
        from leggedrl.tools.headless_gl import prefer_egl
        print(prefer_egl(), os.environ.get("MUJOCO_GL"), os.environ.get("PYOPENGL_PLATFORM"))
        import mujoco  # what failed: MUJOCO_GL=egl with no libEGL broke mujoco's (and torchrl's) import
        """,
        tmp_path,
        broken_egl=True,
    )
    assert out == "None None None"


def test_the_stand_in_for_a_host_without_egl_breaks_mujoco_under_mujoco_gl_egl(tmp_path):
    """The failure the tests above guard against, reproduced: so they do not pass for want of it."""
    out = _run(
        """
        try:
            import mujoco
            print("imported")
        except AttributeError as error:
            print("AttributeError", error)
        """,
        tmp_path,
        broken_egl=True,
        MUJOCO_GL="egl",
    )
    assert out.startswith("AttributeError")


def test_a_given_mujoco_gl_is_kept(tmp_path):
    out = _run(
        "from leggedrl.tools.headless_gl import prefer_egl; print(prefer_egl())",
        tmp_path,
        broken_egl=True,
        MUJOCO_GL="osmesa",
    )
    assert out == "osmesa"


def test_another_pyopengl_platform_is_not_overridden(tmp_path):
    out = _run(
        """
        import os
        from leggedrl.tools.headless_gl import prefer_egl
        print(prefer_egl(), os.environ["PYOPENGL_PLATFORM"])
        """,
        tmp_path,
        broken_egl=False,
        PYOPENGL_PLATFORM="osmesa",
    )
    assert out == "None osmesa"


@pytest.mark.slow
def test_training_imports_on_a_host_without_egl(tmp_path):
    """leggedrl.train imports torchrl, which imports mujoco: the whole entry point must load without EGL."""
    out = _run("import os, leggedrl.train; print(os.environ.get('MUJOCO_GL'))", tmp_path, broken_egl=True)
    assert out == "None"
