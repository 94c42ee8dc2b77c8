"""MuJoCo's rendering back end, settled before anything imports MuJoCo (telesar/__init__.py
imports this first).

Offscreen pictures on a Linux machine without a display: EGL (MuJoCo reads MUJOCO_GL when it is
first imported; a choice made before, by the user or the environment, stands). A MUJOCO_GL that
MuJoCo refuses is said in one line: the command line exits with status 2, a program gets an
ImportError (never the interpreter).
"""

import os
import sys

if sys.platform.startswith("linux") and not os.environ.get("DISPLAY"):
    if "mujoco" not in sys.modules:
        os.environ.setdefault("MUJOCO_GL", "egl")

try:
    import mujoco  # noqa: F401
except RuntimeError as error:
    reason = f"{error} (set MUJOCO_GL to egl, glfw or osmesa, or unset it)"
    if os.path.basename(sys.argv[0] if sys.argv else "") == "telesar":
        print(f"telesar: MuJoCo could not be imported: {reason}", file=sys.stderr)
        raise SystemExit(2) from None
    raise ImportError(f"telesar needs MuJoCo, which could not be imported: {reason}") from None
