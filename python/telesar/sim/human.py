"""A simulated human hand that pushes the tool, holds it, and lets go (Fig. 4)."""

from __future__ import annotations

import numpy.typing as npt

import telesar._core as _core
from telesar.in_use import LoopHeld


class PushingHand(LoopHeld, _core.PushingHand):
    """Pushes the tool along ``axis`` until it is ``distance`` [m] from p_rest, holds, then lets go.

    The hand is a stiff spring-damper (``STIFFNESS`` [N/m], ``DAMPING`` [N s/m]) whose end
    moves at ``speed`` [m/s] while the tool is short of ``distance``, then stops; after
    ``hold`` [s] it lets go. It only pushes (along +axis, never pulling), only along the axis.
    The same C++ hand drives the C++ closed loop (:mod:`telesar.sim.rollout`).

    Args:
        axis: (3,) push direction, world frame (normalised here).
        p_rest: (3,) [m] the tool's rest position the displacement is measured from, world frame.

    ``force(t, p_tool, v_tool)`` -> (3,) [N]; ``phase`` is "pushing", "holding" or
    "released"; ``release_time`` [s] is None until the release.
    """

    def __init__(
        self,
        axis: npt.ArrayLike,
        p_rest: npt.ArrayLike,
        distance: float = 0.03,
        speed: float = 0.05,
        hold: float = 1.0,
    ) -> None:
        super().__init__(axis, p_rest, distance, speed, hold)
