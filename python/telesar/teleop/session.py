"""Unilateral master-slave teleoperation in simulation: operator -> master + elbow sensor -> slave.

Each slave tick (the plant's control rate): the operator's joints at t, the
master's reading of the hand (slave world frame), the elbow sensor's swivel
estimate and its mapping to the shoulder-yaw target at the sensor's rate, and
the impedance controller with x0 = the master's hand pose. The target's
velocity and acceleration (xd0, xdd0) come from a critically damped tracking
filter on the master's position (feed-forward; the impedance about the moving
target stays Md, Bd, Kd). At engagement the target moves from the slave's
own pose to the master's along a minimum-jerk blend, so the torque does not jump.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from telesar._core import rotation_vector
from telesar.control import ImpedanceController
from telesar.hw.rig import hil_backend
from telesar.models import keyframe
from telesar.sim import ClosedLoop, MujocoArm
from telesar.teleop.elbow_sensor import ElbowAccelerometer, SwivelEstimator
from telesar.teleop.mapping import PaperMapping, SwivelMapping, slave_geometry
from telesar.teleop.master import MasterArm
from telesar.teleop.operator import OperatorMotion, minimum_jerk, operator_geometry

ENGAGE_TIME = 1.0  # [s] blend from the slave's pose to the master's
FEEDFORWARD_HZ = 15.0  # [Hz] bandwidth of the target's velocity/acceleration filter
YAW_FILTER_HZ = 10.0  # [Hz] bandwidth of the shoulder-yaw target filter
MD, KD = 1.5, 300.0  # [kg], [N/m] the slave's target impedance
BD = 30.0  # [N s/m] chosen: damping ratio 0.71, no visible overshoot (Fig. 5)


def _slerp_blend(X_a: np.ndarray, X_b: np.ndarray, s: float) -> np.ndarray:
    """Pose s of the way from X_a to X_b (position linear, rotation geodesic)."""
    X = np.eye(4)
    X[:3, 3] = (1 - s) * X_a[:3, 3] + s * X_b[:3, 3]
    w = s * rotation_vector(X_b[:3, :3] @ X_a[:3, :3].T)
    angle = np.linalg.norm(w)
    K = np.array([[0, -w[2], w[1]], [w[2], 0, -w[0]], [-w[1], w[0], 0]]) / max(angle, 1e-300)
    R = np.eye(3) + np.sin(angle) * K + (1 - np.cos(angle)) * K @ K if angle > 0 else np.eye(3)
    X[:3, :3] = R @ X_a[:3, :3]
    return X


class TrackingFilter:
    """Critically damped second-order filter: a smooth copy of a signal with its rate and
    acceleration (bandwidth ``hz``), integrated at ``dt`` [s]."""

    def __init__(self, value, hz: float, dt: float) -> None:
        self.value = np.array(value, dtype=float)
        self.rate = np.zeros_like(self.value)
        self.acceleration = np.zeros_like(self.value)
        self.w, self.dt = 2 * np.pi * hz, dt

    def update(self, target) -> None:
        self.acceleration = self.w**2 * (np.asarray(target) - self.value) - 2 * self.w * self.rate
        self.rate = self.rate + self.acceleration * self.dt
        self.value = self.value + self.rate * self.dt


@dataclass
class TeleopLog:
    """Time series of one run, one row per slave tick."""

    t: list = field(default_factory=list)  # [s]
    master: list = field(default_factory=list)  # (3,) [m] master's hand position, slave frame
    target: list = field(default_factory=list)  # (3,) [m] x0 given to the controller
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


def run(
    motion: OperatorMotion,
    profile: str = "ideal",
    strategy: str = "shoulder_yaw_pd",
    mapping: str | None = "swivel",
    Bd: float = BD,
    observer_gain: float | None = None,
    control_rate: float = 1000.0,
    duration: float | None = None,
    robot_config=None,
) -> tuple[TeleopLog, ClosedLoop]:
    """Runs the motion (or its first ``duration`` s); mapping "paper", "swivel" or None
    (pseudo-inverse: no yaw); observer_gain [1/s] switches on the momentum observer; with
    ``robot_config`` the slave is driven through CanArm and simulated CAN drives."""
    if strategy != "pseudo_inverse" and mapping not in ("paper", "swivel"):
        raise ValueError(f"unknown mapping '{mapping}'; choose 'paper' or 'swivel'")
    plant = MujocoArm(profile, control_rate)
    controller = ImpedanceController(plant.arm, strategy)
    controller.set_impedance(Md=MD, Bd=Bd, Kd=KD)
    if observer_gain:
        controller.set_disturbance_observer(observer_gain, plant.dt, plant.profile.delay_ticks)
    q0 = keyframe("fig4")
    plant.reset(q0)
    # The operator side is built before the (possibly CAN) arm is enabled: once it is,
    # the drives' watchdogs expect a SYNC every cycle.
    geometry = slave_geometry()
    master = MasterArm(1.0 / plant.dt, seed=plant.profile.seed)
    sensor = ElbowAccelerometer(motion, seed=plant.profile.seed)
    estimator = SwivelEstimator(operator_geometry())
    if strategy == "pseudo_inverse":
        mapper = None
    elif mapping == "paper":
        mapper = PaperMapping(geometry, q0)
    else:
        mapper = SwivelMapping(geometry)
    if mapper is not None:
        mapper(geometry.swivel(q0), plant.arm.tool_pose(q0), q0)  # warm start, before enabling
    with hil_backend(plant, robot_config) as arm:
        loop = ClosedLoop(arm, controller)
        return _run(motion, plant, loop, geometry, master, sensor, estimator, mapper, duration, q0)


def _run(motion, plant, loop, geometry, master, sensor, estimator, mapper, duration, q0):
    """The tick loop of :func:`run`."""
    X_start = plant.arm.tool_pose(q0)
    yaw_index = plant.arm.joint_names.index("shoulder_yaw")
    yaw_start = yaw_wish = float(q0[yaw_index])
    yaw = TrackingFilter(yaw_start, YAW_FILTER_HZ, plant.dt)
    target = TrackingFilter(X_start[:3, 3], FEEDFORWARD_HZ, plant.dt)
    next_sensor, q_measured = 0.0, q0
    log = TeleopLog()
    end = motion.t[-1] if duration is None else min(duration, motion.t[-1])
    ticks, max_ticks = 0, int(2 * end / plant.dt) + 100
    while plant.time < end:
        ticks += 1
        if ticks > max_ticks:  # e.g. CAN drives that faulted: the plant no longer advances
            raise RuntimeError(f"the arm stopped advancing at t = {plant.time:.3f} s")
        t = plant.time
        X_op = operator_geometry().hand.tool_pose(motion.at(t))
        X_M = master.sample(t, X_op)
        s = float(minimum_jerk(np.array(t / ENGAGE_TIME)))
        X0 = _slerp_blend(X_start, X_M, s)
        # Feed-forward: the target's velocity and acceleration, filtered.
        target.update(X0[:3, 3])
        xd0 = np.concatenate([target.rate, np.zeros(3)])
        xdd0 = np.concatenate([target.acceleration, np.zeros(3)])
        # Elbow sensor -> swivel estimate -> yaw target, at the sensor's rate.
        if t >= next_sensor - 1e-9:
            X_hand_master = np.linalg.inv(master.calibration) @ X_M
            X_hand_master[:3, 3] /= master.scale
            estimate = estimator.update(X_hand_master, sensor.sample(t), sensor.period)
            if mapper is not None:
                wish = mapper(estimate.psi, X0, q_measured)
                yaw_wish = (1 - s) * yaw_start + s * wish
            next_sensor = t + sensor.period
        yaw.update(yaw_wish)
        step = loop.tick(X0, xd0, xdd0, float(yaw.value), float(yaw.rate))
        q_measured = loop.last_reading.q
        q_true = plant.data.qpos
        log.t.append(t)
        log.master.append(X_M[:3, 3].copy())
        log.target.append(X0[:3, 3].copy())
        log.slave.append(plant.tool_position())
        log.slave_R.append(plant.tool_rotation())
        log.operator_swivel.append(float(np.interp(t, motion.t, motion.swivel)))
        log.estimated_swivel.append(estimate.psi)
        log.slave_swivel.append(geometry.swivel(q_true))
        log.yaw_target.append(float(yaw.value))
        log.tau.append(step.tau)
        log.q.append(q_true.copy())
    return log, loop
