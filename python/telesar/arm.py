"""The arm interface: what every backend (the MuJoCo plant, CanArm on CAN drives, the C++
host) gives the tick runner, :class:`telesar.sim.ClosedLoop`.

A backend reads a timestamped :class:`ArmReading` (encoders, wrist F/T, measured torques,
the faults its bus reported and the age of its data), takes torques for the next control
period with ``write``, and has two states: ``enable()`` (drives on, brakes released) and
``brake()`` (drives out of operation, every brake gripping: the stop that holds the arm;
the period still passes and the arm is still read).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Protocol, runtime_checkable

import numpy as np

if TYPE_CHECKING:
    from telesar._core import WristSensor
    from telesar.model import ArmModel


@dataclass(frozen=True)
class ArmReading:
    """What the controller receives in one tick (the state of the arm interface)."""

    t: float  # [s] time the reading was taken
    q: np.ndarray  # (dof,) [rad] joint encoders
    qd: np.ndarray  # (dof,) [rad/s] joint velocities
    wrench_S: np.ndarray  # (6,) [N; N m] wrist F/T reading, sensor frame
    tau: np.ndarray | None = None  # (dof,) [N m] measured joint torques
    faults: frozenset[str] = frozenset()  # names from telesar.FAULTS reported by the arm
    feedback_age: int = 0  # ticks since the oldest value in this reading was fresh
    sensor_age: int = 0  # ticks since the F/T sensor's frames were fresh; -1: no sensor


@runtime_checkable
class Arm(Protocol):
    """A backend of the tick runner (see the module docstring)."""

    arm: ArmModel  # the controller's model of the arm
    dt: float  # [s] control period
    wrist_sensor: WristSensor | None

    def read(self) -> ArmReading: ...

    def write(self, tau: np.ndarray) -> None:
        """Torques (dof,) [N m] for the next period; ValueError if not finite or beyond the
        torque limits."""

    def enable(self) -> None: ...

    def brake(self) -> None: ...
