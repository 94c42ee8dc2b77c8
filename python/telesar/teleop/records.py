"""What a teleoperation run records: :class:`TeleopLog`, one row per slave tick, from either
loop (:mod:`telesar.teleop.session`'s Python loop, :mod:`telesar.teleop.host_run`'s C++ host)."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


@dataclass
class TeleopLog:
    """Time series of one run, one row per slave tick (lists from the Python loop, arrays
    from the C++ loop)."""

    t: list = field(default_factory=list)  # [s]
    master: list = field(default_factory=list)  # (3,) [m] master's hand position, slave frame
    target: list = field(default_factory=list)  # (3,) [m] p_WT0 given to the controller
    slave: list = field(default_factory=list)  # (3,) [m] slave's true tool position
    slave_R: list = field(default_factory=list)  # (3, 3) slave's true tool orientation
    operator_swivel: list = field(default_factory=list)  # [rad]
    estimated_swivel: list = field(default_factory=list)  # [rad]
    slave_swivel: list = field(default_factory=list)  # [rad]
    yaw_target: list = field(default_factory=list)  # [rad]
    tau: list = field(default_factory=list)  # (7,) [N m]
    q: list = field(default_factory=list)  # (7,) [rad] slave's true joints

    def arrays(self) -> dict[str, np.ndarray]:
        return {k: np.asarray(v) for k, v in self.__dict__.items()}
