"""``--viewer``: watch an experiment (fig5, fig7, elbow) or a ``telesar hw ... --sim`` run as it
goes, in MuJoCo's viewer.

:class:`Watch` attaches to every :class:`telesar.sim.MujocoArm` made while it is open (the
newest is shown), paces its runs (``pace`` simulated seconds per wall second, the C++ loop's
and the Python steps') and draws its true state from ``plant.snapshot()`` in a thread of its
own, ``FRAME_RATE`` times a second. Closing the window lets the runs go on unpaced.
"""

from __future__ import annotations

import contextlib
import threading
import time
from collections.abc import Iterator

from telesar.sim import plant as plant_module
from telesar.sim.plant import MujocoArm
from telesar.viewer.scene import ArmScene
from telesar.viewer.window import open_view

FRAME_RATE = 30.0  # [Hz] frames shown
CLOSE_TIMEOUT = 15.0  # [s] for the view to close at the end


class Watch:
    """``with Watch("fig5"):`` the experiment run in the block, shown as it runs.

    headless: as :func:`telesar.viewer.window.open_view` (None: a window if a display opens,
    else offscreen frames). A view that fails to open is reported in ``error`` and the runs
    go on unwatched and unpaced."""

    def __init__(self, title: str, pace: float = 1.0, headless: bool | None = None) -> None:
        if not pace > 0:
            raise ValueError(f"pace must be > 0, got {pace}")
        self.title, self.pace, self.headless = title, pace, headless
        self.frames, self.plants, self.error = 0, 0, None
        self.kind = ""  # the view's: "window" or "offscreen"
        self._plant: MujocoArm | None = None
        self._stop = threading.Event()
        self._watching = True
        self._thread = threading.Thread(target=self._run, name="telesar-watch", daemon=True)

    def _attach(self, plant: MujocoArm) -> None:
        """The plant-creation hook: the newest plant is shown and paced."""
        self.plants += 1
        if self._watching:
            plant.pace = self.pace
        self._plant = plant

    def _run(self) -> None:
        scene = view = None
        try:
            while scene is None and not self._stop.is_set():  # the first plant's model
                if self._plant is not None:
                    scene = ArmScene(self._plant.xml, lite=True)
                self._stop.wait(0.01)
            if scene is None:
                return
            view = open_view(scene, headless=self.headless)
            self.kind = view.kind
            while not self._stop.is_set() and view.is_running():
                start = time.monotonic()
                s = self._plant.snapshot()
                scene.set_state(s.q, s.qd)
                view.show(p_WT=s.X_WT[:3, 3], texts=[(self.title, f"t {s.t:.2f} s")])
                self.frames += 1
                self._stop.wait(max(0.0, 1.0 / FRAME_RATE - (time.monotonic() - start)))
        except Exception as error:  # the view's: the experiment goes on without it
            self.error = error
        finally:
            self._unpace()
            if view is not None:
                view.close()

    def _unpace(self) -> None:
        """Closed (or failed): the runs go on as fast as they can."""
        self._watching = False
        if self._plant is not None:
            self._plant.pace = 0.0

    def __enter__(self) -> Watch:
        plant_module.PLANT_CREATED.append(self._attach)
        self._thread.start()
        return self

    def __exit__(self, *exc: object) -> None:
        plant_module.PLANT_CREATED.remove(self._attach)
        self._stop.set()
        self._thread.join(CLOSE_TIMEOUT)


@contextlib.contextmanager
def watching(args, title: str) -> Iterator[Watch | None]:
    """The Watch of a command's ``--viewer`` (nothing without it); says afterwards what was
    shown, or why nothing was."""
    if not getattr(args, "viewer", False):
        yield None
        return
    if getattr(args, "jobs", 1) > 1 or getattr(args, "scheduler", None):
        raise ValueError("--viewer watches one run at a time in this process: drop --jobs "
                         "and --scheduler")  # fmt: skip
    with Watch(title, args.pace) as watch:
        yield watch
    if watch.error is not None:
        print(f"viewer: {watch.error}; the run went on unwatched")
    else:
        print(f"viewer: {watch.frames} frames of {watch.plants} run(s) in a {watch.kind}")
