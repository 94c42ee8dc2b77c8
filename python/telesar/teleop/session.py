"""Unilateral master-slave teleoperation in simulation: operator -> master + elbow sensor -> slave.

Each slave tick (the plant's control rate): the operator's joints at t, the
master's reading of the hand (slave world frame), then the slave side in C++
(:class:`telesar._core.TeleopTick`, telesar/teleop.hpp): the engagement blend,
the feed-forward filter, the elbow sensor's swivel estimate and its mapping to
the shoulder-yaw target at the sensor's rate, the yaw filter; and the impedance
controller with X_WT0 = the blended master's hand pose. The target's velocity and
acceleration (V_WT0, A_WT0) come from a critically damped tracking filter on the
master's position (feed-forward; the impedance about the moving target stays Md,
Bd, Kd). At engagement the target moves from the slave's own pose to the
master's along a minimum-jerk blend, so the torque does not jump.

``engine="cpp"`` runs the slave's ticks in C++ (:func:`telesar.sim.rollout.teleop`)
with the master side computed beforehand (:mod:`telesar.teleop.master_side`);
``"python"`` ticks from Python through :class:`telesar.sim.ClosedLoop`; both run
the same C++ pieces in the same order. With a robot configuration, ``host="cpp"`` runs the
slave through the C++ real-time host on lockstep simulated drives, the master's samples
sent to it as UDP datagrams (:mod:`telesar.teleop.host_run`).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

import telesar._core as _core
from telesar.control import DEFAULT_GAINS, ImpedanceController
from telesar.hw.rig import hil_backend
from telesar.models.robots import Robot
from telesar.models.robots import robot as robot_named
from telesar.sim import ClosedLoop, rollout
from telesar.sim.robot import robot_plant
from telesar.teleop.elbow_sensor import ElbowAccelerometer, SwivelEstimator
from telesar.teleop.mapping import PaperMapping, SwivelMapping
from telesar.teleop.master import MasterArm, master_calibration
from telesar.teleop.master_side import master_side
from telesar.teleop.operator import OperatorMotion, operator_geometry
from telesar.teleop.records import TeleopLog
from telesar.teleop.swivel import plant_geometry

if TYPE_CHECKING:
    from telesar.hw.cpp_host import LockstepLoop

# The C++ TeleopTick's defaults (one source: telesar/teleop.hpp's TeleopSettings).
ENGAGE_TIME = _core.TELEOP_DEFAULTS["engage_time"]  # [s] the slave's pose blended to the master's
FEEDFORWARD_HZ = _core.TELEOP_DEFAULTS["feedforward_hz"]  # [Hz] the target's feed-forward filter
YAW_FILTER_HZ = _core.TELEOP_DEFAULTS["yaw_filter_hz"]  # [Hz] the shoulder-yaw target filter
MD, KD = DEFAULT_GAINS["Md"], DEFAULT_GAINS["Kd"]  # [kg], [N/m] the slave's (the paper's)
BD = DEFAULT_GAINS["Bd"]  # [N s/m] damping ratio 0.71, no visible overshoot (Fig. 5)


def _slerp_blend(X_a: np.ndarray, X_b: np.ndarray, s: float) -> np.ndarray:
    """Pose (4, 4) s of the way from X_a to X_b (position linear, rotation geodesic)."""
    return _core.slerp_blend(X_a, X_b, s)


class TrackingFilter:
    """Critically damped second-order filter: a smooth copy of a signal (a scalar or up to six
    channels) with its rate and acceleration (bandwidth ``hz``), integrated at ``dt`` [s].
    A wrapper of the C++ filter (telesar/teleop_filter.hpp); values keep the signal's shape."""

    def __init__(self, value, hz: float, dt: float) -> None:
        value = np.array(value, dtype=float)
        self._shape = value.shape
        self._core = _core.TrackingFilter(value.ravel(), hz, dt)
        self.w, self.dt = self._core.w, dt

    def update(self, target) -> None:
        self._core.update(np.asarray(target, dtype=float).ravel())

    @property
    def value(self) -> np.ndarray:
        return self._core.value.reshape(self._shape)

    @property
    def rate(self) -> np.ndarray:
        return self._core.rate.reshape(self._shape)

    @property
    def acceleration(self) -> np.ndarray:
        return self._core.acceleration.reshape(self._shape)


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
    engine: str = "auto",
    host: str = "python",
    robot: Robot | str = "telesar",
) -> tuple[TeleopLog, ClosedLoop | LockstepLoop]:
    """Runs the motion (or its first ``duration`` s); mapping "paper", "swivel" or None
    (pseudo-inverse: no yaw); observer_gain [1/s] switches on the momentum observer; with
    ``robot_config`` the slave is driven through simulated CAN drives.

    ``engine``: "python" ticks through :class:`telesar.sim.ClosedLoop`; "cpp" runs the slave's
    ticks in C++ (the same numbers); "auto" takes "cpp" where it can (the MuJoCo plant without
    hardware in the loop). The returned loop's ticks, saturated_ticks and wall_time (hence
    real_time_factor) are those of the ticks, whichever engine ran them. ``host`` (with
    ``robot_config``): "python" (CanArm + ClosedLoop) or "cpp" (the C++ host reading the
    master's stream over loopback UDP, lockstep, over socketpairs:
    :mod:`telesar.teleop.host_run`; the loop returned is a LockstepLoop). ``robot``: the
    slave (:mod:`telesar.models.robots`, a name or a Robot), from its Fig. 4 posture, its
    redundant joint the mapping's; the master's frame in its world by the robot's rule."""
    if engine not in ("auto", "python", "cpp"):
        raise ValueError(f"unknown engine '{engine}'; choose auto, python or cpp")
    if host not in ("python", "cpp"):
        raise ValueError(f"unknown host '{host}'; choose python or cpp")
    if host == "cpp" and robot_config is None:
        raise ValueError("the C++ host drives CAN: host='cpp' needs a robot_config")
    if strategy != "pseudo_inverse" and mapping not in ("paper", "swivel"):
        raise ValueError(f"unknown mapping '{mapping}'; choose 'paper' or 'swivel'")
    if engine == "cpp" and robot_config is not None:
        raise ValueError("the C++ loop needs the MuJoCo plant directly (no robot_config)")
    slave = robot if isinstance(robot, Robot) else robot_named(robot)
    if motion.side != slave.side:
        raise ValueError(
            f"{slave.name} is a {slave.side} arm and the operator's motion is a {motion.side} "
            f"arm's: give the {slave.side} arm's (scripted(..., side='{slave.side}'), "
            "motion.mirrored())"
        )
    plant = robot_plant(slave, profile, control_rate)
    controller = ImpedanceController(plant.arm, strategy, slave.redundant_joint)
    controller.set_impedance(Md=MD, Bd=Bd, Kd=KD)
    if observer_gain:
        controller.set_disturbance_observer(observer_gain, plant.dt, plant.profile.delay_ticks)
    q0 = slave.q0(plant)
    # The operator side is built before the (possibly CAN) arm is enabled: once it is,
    # the drives' watchdogs expect a SYNC every cycle.
    geometry = plant_geometry(plant)
    estimator = SwivelEstimator(operator_geometry(motion.side))
    if strategy == "pseudo_inverse":
        mapper = None
    elif mapping == "paper":
        mapper = PaperMapping(geometry, q0, joint=slave.redundant_joint)
    else:
        mapper = SwivelMapping(geometry, slave.redundant_joint)
    if mapper is not None:
        mapper(geometry.swivel(q0), plant.arm.tool_pose(q0), q0)  # warm start, before enabling
    calibration = master_calibration(slave, plant)
    master = MasterArm(1.0 / plant.dt, seed=plant.profile.seed, calibration=calibration,
                       side=slave.side)  # fmt: skip
    end = motion.t[-1] if duration is None else min(duration, motion.t[-1])
    if host == "cpp":
        from telesar.teleop.host_run import run_cpp_host

        args = (motion, plant, controller, geometry, master, estimator, mapper, end, q0)
        return run_cpp_host(*args, robot_config, slave.redundant_joint)
    sensor = ElbowAccelerometer(motion, seed=plant.profile.seed)
    tick = _teleop_tick(plant, master, sensor, estimator, mapper, q0, slave.redundant_joint)
    with hil_backend(plant, robot_config) as arm:
        # The supervisor's limits: the configuration's [safety] where one is given.
        limits = None if robot_config is None else robot_config.safety_limits(plant.arm)
        loop = ClosedLoop(arm, controller, limits=limits)
        direct = arm is plant and rollout.supports(plant) and engine != "python"
        if engine == "cpp" and not direct:
            raise ValueError("the C++ loop needs one motor per joint and the drives enabled")
        if direct:
            return _run_cpp(motion, plant, loop, geometry, tick, end, q0, calibration), loop
        return _run(motion, plant, loop, geometry, master, sensor, tick, end, q0), loop


def _teleop_tick(plant, master, sensor, estimator, mapper, q0, joint) -> _core.TeleopTick:
    """The C++ slave side of a tick for this run's plant, master, sensor and redundant joint."""
    X_start = plant.arm.tool_pose(q0)
    yaw_start = float(q0[plant.arm.joint_names.index(joint)])
    return _core.TeleopTick(
        plant.dt,
        ENGAGE_TIME,
        FEEDFORWARD_HZ,
        YAW_FILTER_HZ,
        sensor.period,
        X_start,
        yaw_start,
        np.linalg.inv(master.calibration),
        master.scale,
        estimator.core,
        None if mapper is None else mapper.core,
    )


def _run(motion, plant, loop, geometry, master, sensor, tick, end, q0) -> TeleopLog:
    """The tick loop of :func:`run` from Python (any arm interface)."""
    q_measured = q0
    hand = operator_geometry(motion.side).hand
    log = TeleopLog()
    ticks, max_ticks = 0, int(2 * end / plant.dt) + 100
    while plant.time < end:
        ticks += 1
        if ticks > max_ticks:  # e.g. CAN drives that faulted: the plant no longer advances
            raise RuntimeError(f"the arm stopped advancing at t = {plant.time:.3f} s")
        t = plant.time
        X_M = master.sample(t, hand.tool_pose(motion.at(t)))
        f_S = sensor.sample(t) if tick.sensor_due(t) else None
        X_WT0, V_WT0, A_WT0, yaw, yaw_rate, psi, _ = tick.tick(t, X_M, f_S, q_measured)
        loop.tick(X_WT0, V_WT0, A_WT0, yaw, yaw_rate)
        q_measured = loop.last_reading.q
        q_true = plant.data.qpos
        log.t.append(t)
        log.master.append(X_M[:3, 3].copy())
        log.target.append(X_WT0[:3, 3].copy())
        log.slave.append(plant.tool_position())
        log.slave_R.append(plant.tool_rotation())
        log.operator_swivel.append(float(np.interp(t, motion.t, motion.swivel)))
        log.estimated_swivel.append(psi)
        log.slave_swivel.append(geometry.swivel(q_true))
        log.yaw_target.append(yaw)
        log.tau.append(np.zeros(plant.arm.dof) if loop.last_command is None else loop.last_command)
        log.q.append(q_true.copy())
    return log


def _run_cpp(motion, plant, loop, geometry, tick, end, q0, calibration) -> TeleopLog:
    """The ticks of :func:`run` in C++ on the MuJoCo plant, the master side computed first."""
    step, seed = plant.model.opt.timestep, plant.profile.seed
    side = master_side(motion, end, step, plant.substeps, seed, calibration)
    rows, result = rollout.teleop(
        plant, loop.controller, tick, geometry.core, end, q0, side.X_M, side.f_S, loop
    )
    loop.wall_time += result["wall_time"]
    loop.ticks += result["ticks"]
    loop.saturated_ticks += result["saturated_ticks"]
    t = rows["t"]
    return TeleopLog(
        t=t,
        master=side.X_M[: len(t), :3, 3].copy(),
        target=rows["target"],
        slave=rows["slave"],
        slave_R=rows["slave_R"],
        operator_swivel=np.interp(t, motion.t, motion.swivel),
        estimated_swivel=rows["estimated_swivel"],
        slave_swivel=rows["slave_swivel"],
        yaw_target=rows["yaw_target"],
        tau=rows["tau"],
        q=rows["q"],
    )
