"""A simulated human hand that pushes the tool, holds it, and lets go (Fig. 4)."""

from __future__ import annotations

import numpy as np


class PushingHand:
    """Pushes the tool along ``axis`` until it is ``distance`` from x0, holds, then lets go.

    The hand is a stiff spring-damper whose end moves at ``speed`` while the tool is
    short of ``distance``, then stops; after ``hold`` seconds it lets go. It only
    pushes (force along +axis, never pulling) and only along the axis.

    Args:
        axis: (3,) push direction, world frame (normalised here).
        x0: (3,) [m] the tool's rest position the displacement is measured from.
    """

    STIFFNESS = 2000.0  # [N/m] of the human hand
    DAMPING = 40.0  # [N s/m]

    def __init__(
        self,
        axis: np.ndarray,
        x0: np.ndarray,
        distance: float = 0.03,
        speed: float = 0.05,
        hold: float = 1.0,
    ) -> None:
        axis = np.asarray(axis, dtype=float)
        if axis.shape != (3,) or not np.all(np.isfinite(axis)) or np.linalg.norm(axis) == 0:
            raise ValueError("axis must be a finite non-zero (3,) vector")
        if not (distance > 0 and speed > 0 and hold >= 0):
            raise ValueError("distance and speed must be > 0, hold >= 0")
        self.axis = axis / np.linalg.norm(axis)
        self.x0 = np.asarray(x0, dtype=float)
        self.distance, self.speed, self.hold = distance, speed, hold
        self.phase = "pushing"  # -> "holding" -> "released"
        self.release_time: float | None = None
        self._end = None  # [m] position of the hand's spring end along the axis
        self._t_prev = None
        self._t_reached = None

    def force(self, t: float, p_tool: np.ndarray, v_tool: np.ndarray) -> np.ndarray:
        """(3,) [N] force on the tool at time t [s], tool position (3,) [m], velocity (3,) [m/s]."""
        s = float(self.axis @ (p_tool - self.x0))
        s_dot = float(self.axis @ v_tool)
        if self._end is None:
            self._end, self._t_prev = s, t
        dt, self._t_prev = t - self._t_prev, t
        if self.phase == "pushing":
            self._end += self.speed * dt
            if s >= self.distance:
                self.phase, self._t_reached = "holding", t
        elif self.phase == "holding" and t - self._t_reached >= self.hold:
            self.phase, self.release_time = "released", t
        if self.phase == "released":
            return np.zeros(3)
        push = self.STIFFNESS * (self._end - s) - self.DAMPING * s_dot
        return max(push, 0.0) * self.axis
