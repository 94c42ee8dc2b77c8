"""The Cartesian impedance controller (C++ core) with redundancy strategies chosen by name.

One ``step`` is one control tick of the paper's cycle: measured q, qd and
F_ext -> x = FK(q), xd = J qd -> xdd* from the target impedance (eq. 2) ->
qdd* = J^-1 (xdd* - Jdot qd) -> Newton-Euler torques with F_ext (eq. 1) ->
torque limits. Orientation error: the rotation vector (log map of SO(3)) of
R_WT R_WT0^T in world axes.
"""

from __future__ import annotations

import telesar._core as _core
from telesar.data import REDUNDANT_JOINT
from telesar.in_use import LoopHeld
from telesar.model import ArmModel

DEFAULT_GAINS = dict(_core.IMPEDANCE_DEFAULTS)  # the C++ ImpedanceGains' defaults (units there)
OBSERVER_GAIN = 50.0  # [1/s] default bandwidth of the friction/model-error momentum observer

# name -> core strategy
STRATEGIES = {
    "shoulder_yaw_pd": _core.Redundancy.JOINT_PD,  # the paper's: 6-DOF impedance + 1-DOF PD
    "pseudo_inverse": _core.Redundancy.PSEUDO_INVERSE,  # eq. (3), the baseline
}


class ImpedanceController(LoopHeld, _core.ImpedanceController):
    """Impedance control of the tool of ``arm``.

    Args:
        arm: the controller's model of the arm (copied).
        strategy: ``"shoulder_yaw_pd"`` (the paper's: joint ``pd_joint`` leaves J,
            which becomes 6x6, and is PD-controlled to ``q_joint0``; its motion is
            fed to the impedance part so the hand's impedance holds while it moves)
            or ``"pseudo_inverse"`` (eq. 3, minimum-norm qdd*).
        pd_joint: name of the PD-controlled joint for ``"shoulder_yaw_pd"``.
        singular_threshold: smallest singular value of J below which the inverse
            is damped (Nakamura-Hanafusa); ``max_damping`` is lambda at sigma = 0.
        wrist_sensor: a :class:`telesar.WristSensor` for :meth:`step_from_sensor`.

    Gains default to :data:`DEFAULT_GAINS` (the C++ core's: Md = 1.5 kg, Bd = 30 N s/m,
    Kd = 300 N/m in translation; 0.02 kg m^2, 1 N m s/rad, 10 N m/rad in rotation); PD
    joint kp = 400 1/s^2, kd = 40 1/s (acceleration gains: 20 rad/s, critically damped).

    ``set_disturbance_observer(OBSERVER_GAIN, dt, delay)`` adds a momentum observer
    that compensates joint friction and model errors (bounded per joint), keeping
    the measured wrench in the law so the hand's impedance is unchanged.
    """

    def __init__(
        self,
        arm: ArmModel,
        strategy: str = "shoulder_yaw_pd",
        pd_joint: str = REDUNDANT_JOINT,
        singular_threshold: float = 0.02,
        max_damping: float = 0.05,
        wrist_sensor: _core.WristSensor | None = None,
    ) -> None:
        if strategy not in STRATEGIES:
            raise ValueError(f"unknown strategy '{strategy}'; choose one of {list(STRATEGIES)}")
        if STRATEGIES[strategy] == _core.Redundancy.JOINT_PD and pd_joint not in arm.joint_names:
            raise ValueError(f"unknown pd_joint '{pd_joint}'; the arm has {arm.joint_names}")
        # The PD joint is kept whenever the arm has it, so that set_strategy can switch to it.
        joint = arm.joint_names.index(pd_joint) if pd_joint in arm.joint_names else -1
        super().__init__(arm, STRATEGIES[strategy], joint, singular_threshold, max_damping)
        if wrist_sensor is not None:
            self.set_wrist_sensor(wrist_sensor)

    @property
    def strategy(self) -> str:
        """The redundancy strategy in force (a key of :data:`STRATEGIES`)."""
        return next(name for name, r in STRATEGIES.items() if r == self.redundancy)

    def set_strategy(self, strategy: str) -> None:
        """Switches the redundancy strategy (``"shoulder_yaw_pd"`` needs the PD joint given at
        construction); ValueError, unchanged, otherwise."""
        if strategy not in STRATEGIES:
            raise ValueError(f"unknown strategy '{strategy}'; choose one of {list(STRATEGIES)}")
        self.set_redundancy(STRATEGIES[strategy])

    def __repr__(self) -> str:
        return f"ImpedanceController(strategy='{self.strategy}')"


class GravityCompensation(LoopHeld, _core.GravityCompensation):
    """Hand guiding (C++ core): gravity torques less joint damping ``damping`` [N m s/rad],
    clamped to the torque limits, and the wrist sensor's external wrench (the hand's weight
    and inertia removed) for the supervisor. A controller of :class:`telesar.sim.ClosedLoop`
    and of the C++ host's gravity mode."""

    def __init__(
        self, arm: ArmModel, damping: float, wrist_sensor: _core.WristSensor | None = None
    ) -> None:
        super().__init__(arm, damping)
        if wrist_sensor is not None:
            self.set_wrist_sensor(wrist_sensor)

    def __repr__(self) -> str:
        return f"GravityCompensation(damping={self.damping})"
