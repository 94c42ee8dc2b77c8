"""The plant's guard and its state snapshot: one thread at a time in a MujocoArm's methods, none
while the C++ loop (:mod:`telesar.sim.rollout`) runs on it; :class:`Snapshot` is what may be read
meanwhile (a copy, from any thread)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np


class Guarded(Protocol):
    """What a :class:`Turn` needs of its plant (a MujocoArm): the lock of its methods, the C++
    loop running on it (None: none) and why its simulation diverged (None: it did not)."""

    _lock: Any
    _loop: Any
    _diverged: str | None


def diverged_message(t: float, warning: str) -> str:
    """The error of a diverged simulation at time t [s] with MuJoCo's warning text (the C++
    loop words it the same)."""
    return f"the simulation diverged at t = {t:.6f} s: MuJoCo warning: {warning}"


@dataclass(frozen=True)
class Snapshot:
    """The plant's true state at one instant, copied (safe to keep and to read from any thread).

    ``t`` [s], ``ticks``: control ticks the C++ loop had run at this state (0 without one),
    ``q`` (nv,) [rad], ``qd`` (nv,) [rad/s], ``X_WT`` (4, 4) the tool's pose in the world."""

    t: float
    ticks: int
    q: np.ndarray
    qd: np.ndarray
    X_WT: np.ndarray


class Turn:
    """``with Turn(plant, "read"):`` the plant to this thread (others wait), or RuntimeError if
    the C++ loop runs on it, or (``read``, ``step``) since the simulation diverged."""

    __slots__ = ("plant", "what")

    def __init__(self, plant: Guarded, what: str) -> None:
        self.plant, self.what = plant, what

    def __enter__(self) -> None:
        plant = self.plant
        plant._lock.acquire()
        if plant._loop is not None:
            plant._lock.release()
            raise RuntimeError(
                f"MujocoArm.{self.what}: the plant is in use by the C++ loop "
                f"(rollout {plant._loop.running}); read plant.snapshot() while it runs"
            )
        if plant._diverged is not None and self.what in ("read", "step"):
            plant._lock.release()
            raise RuntimeError(f"MujocoArm.{self.what}: {plant._diverged}; reset() the plant")

    def __exit__(self, *exc: object) -> None:
        self.plant._lock.release()
