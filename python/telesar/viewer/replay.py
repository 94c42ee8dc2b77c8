"""A run log of ``telesar hw ... --log`` played back in the viewer (``telesar replay RUN``).

Each displayed frame shows the row of the log at the wall-clock time times ``speed``: the
measured joints, the target as the marker (the log keeps the target's position only: the
marker takes the tool's orientation; a log without a target, all zeros as ``hw gravity``
writes, hides it), the external force as an arrow, and t, the supervisor's state and the
latched faults as text. The first and the last row are always shown.
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from telesar._core import FAULTS
from telesar.logs import STATES, open_log
from telesar.viewer.scene import ArmScene
from telesar.viewer.window import open_view

FPS = 60.0  # [1/s] frames asked for; fewer when rendering is slower
WRENCH = ("fx", "fy", "fz", "tx", "ty", "tz")


def _columns(path: Path, dof: int) -> dict[str, np.ndarray]:
    """The columns replay reads: t (n,) [s], q (n, dof) [rad], p_WT, p_WT0 (n, 3) [m],
    F_ext_WT (n, 6) [N, N m], state, latched (n,); ValueError naming what the log lacks."""
    log = open_log(path)
    names = log.data.dtype.names
    needed = ["t", *(f"q{i}" for i in range(dof))]
    needed += [f"{p}_{a}" for p in ("p_WT", "p_WT0") for a in "xyz"]
    needed += [f"F_ext_WT_{c}" for c in WRENCH] + ["state", "latched"]
    missing = [c for c in needed if c not in names]
    if missing:
        listed = ", ".join(missing[:8]) + (", ..." if len(missing) > 8 else "")
        raise ValueError(
            f"'{path}' ({log.kind} CSV, columns {', '.join(names)}) cannot be replayed: it has "
            f"no {listed}; replay needs a run log of `telesar hw ... --log` of a {dof}-joint arm"
        )
    return {
        "t": log.data["t"],
        "q": log.stack("q", range(dof)),
        "p_WT": log.stack("p_WT_", "xyz"),
        "p_WT0": log.stack("p_WT0_", "xyz"),
        "F_ext_WT": log.stack("F_ext_WT_", WRENCH),
        "state": log.data["state"],
        "latched": log.data["latched"],
    }


def _texts(rows: dict, i: int, speed: float) -> list[tuple[str, str]]:
    """The text rows of row i: time, state, faults, external force, speed."""
    state, latched = int(rows["state"][i]), int(rows["latched"][i])
    faults = [name for name, bit in FAULTS.items() if latched & bit]
    force = np.linalg.norm(rows["F_ext_WT"][i, :3])
    return [
        ("t", f"{rows['t'][i]:.3f} s"),
        ("state", STATES[state] if 0 <= state < len(STATES) else str(state)),
        ("faults", ", ".join(faults) or "none"),
        ("|F_ext|", f"{force:.1f} N"),
        ("speed", f"{speed:g}x"),
    ]


def replay(
    path: Path | str,
    *,
    speed: float = 1.0,
    headless: bool | None = None,
    screenshot: Path | None = None,
    max_seconds: float | None = None,
    lite: bool = False,
) -> dict:
    """Plays the run log at path at speed (log seconds per wall second) in :func:`open_view`
    (headless as there), until its last row, the window's closing or max_seconds [s] of wall
    time; then the screenshot PNG if asked. Returns {"frames": shown, "duration_s": log time
    played [s], "wall_s": [s], "screenshot": its path or None, "view": "window" or
    "offscreen"}. ValueError for a log that is
    not a run log of this arm (:func:`telesar.logs.open_log`, fig5 / fig7 CSVs)."""
    scene = ArmScene(lite=lite)
    rows = _columns(Path(path), scene.dof)
    t, last = rows["t"], len(rows["t"]) - 1
    has_target = bool(np.any(rows["p_WT0"] != 0.0))
    frames, i, shot = 0, 0, None
    with open_view(scene, headless=headless) as view:
        start = time.monotonic()
        while view.is_running():
            # Row i: joints, target (position logged, orientation the tool's), force, text.
            scene.set_state(rows["q"][i])
            X_WT0 = scene.tool_pose()
            X_WT0[:3, 3] = rows["p_WT0"][i]
            scene.set_target(X_WT0 if has_target else None)
            view.show(
                F_ext_WT=rows["F_ext_WT"][i],
                p_WT=rows["p_WT"][i],
                X_WT0=X_WT0 if has_target else None,
                texts=_texts(rows, i, speed),
            )
            frames += 1
            wall = time.monotonic() - start
            if i == last or (max_seconds is not None and wall >= max_seconds):
                break
            # The next frame: 1/FPS later, the row at that wall time (the last at the end).
            time.sleep(max(0.0, frames / FPS - wall))
            now = t[0] + speed * (time.monotonic() - start)
            i = min(int(np.searchsorted(t, now, side="right")) - 1, last)
        if screenshot is not None and view.is_running():
            shot = view.screenshot(screenshot)
    wall = time.monotonic() - start
    return {
        "frames": frames,
        "duration_s": float(t[i] - t[0]),
        "wall_s": wall,
        "screenshot": shot,
        "view": view.kind,
    }
