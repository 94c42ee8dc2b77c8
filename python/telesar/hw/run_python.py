"""``telesar hw gravity|impedance|teleop --host python``: the python-can host.

Each tick is :meth:`telesar.sim.ClosedLoop.tick` (read -> controller -> safety
supervisor -> write, or brake once the supervisor has disabled the arm), the
runner the simulation uses, at the configuration's control rate
(:class:`telesar.hw.rate.RateLoop`); in teleop the C++ teleop tick
(``telesar._core.TeleopTick``, as the C++ host runs it) maps the master's
stream to the target first. For interfaces SocketCAN does not reach and for
scripts, at rates a Python loop holds (see the README's host benchmark).
"""

from __future__ import annotations

import signal
import time

import numpy as np

import telesar._core as _core
from telesar._core import FAULTS
from telesar.hw.cpp_host import STATES, teleop_defaults
from telesar.hw.rate import RateLoop
from telesar.hw.report import print_fault, print_master
from telesar.models.robots import robot
from telesar.sim.loop import ClosedLoop


def control_python(args, arm, rig, controller, receiver, sender, teleop, log, drill) -> int:
    """Runs the command for ``args.duration`` on the enabled CanArm; returns the exit code.
    ``teleop``: {X_world_master, sensor_period, grace, estimator, mapping} or None;
    ``drill(k, arm, rig, loop)``, if given, runs before tick k and may return fault names."""
    config, model = arm.config, arm.arm
    supervisor = _core.SafetySupervisor(model, arm.dt, config.safety_limits(model))
    reading = arm.read()
    supervisor.set_reference(model.gravity_torques(reading.q))  # what the brakes hold now
    loop = ClosedLoop(arm, controller, supervisor)
    X_WT0 = model.tool_pose(reading.q)
    yaw = float(reading.q[model.joint_names.index(robot(config.robot).redundant_joint)])
    target = _Target(X_WT0, yaw)  # the impedance target: the pose held, or the master's
    follow = _Follow(arm, target, teleop, receiver, sender) if teleop is not None else None
    lockstep = rig is not None and rig.mode == "lockstep"
    rate = RateLoop(config.control_rate, clock=lambda: rig.time, sleep=lambda s: None) if (
        lockstep) else RateLoop(config.control_rate)  # fmt: skip
    stop = {"asked": 0}
    previous = signal.signal(signal.SIGINT, lambda *_: stop.update(asked=stop["asked"] + 1))
    reported = 0
    try:
        for k in rate.ticks(config.ticks(args.duration)):
            external = {"overrun"} if rate.lateness > supervisor.limits.overrun_time else set()
            if stop["asked"]:
                external.add("stop_requested")
            if drill is not None:
                external |= set(drill(k, arm, rig, loop) or ())
            if follow is not None:
                external |= follow.step(k, (loop.last_reading or reading).q)
            start = time.perf_counter()
            loop.tick(*target.args(), external=tuple(sorted(external)))
            work = time.perf_counter() - start
            reported = _report(supervisor, arm, reported)
            if log is not None:
                link = () if follow is None else follow.link()
                _log_row(log, loop, model, target.X_WT0, rate, supervisor, work, link)
            if stop["asked"] > 1 or (stop["asked"] and supervisor.state == "disabled"):
                break
    finally:
        signal.signal(signal.SIGINT, previous)
        if log is not None:
            log.close()
    return _summary(args, rate, supervisor, receiver if follow is not None else None)


class _Target:
    """The impedance target of each tick: pose X_WT0 (4, 4), twist and acceleration (6,), the
    redundant joint's q and rate [rad, rad/s]."""

    def __init__(self, X_WT0: np.ndarray, yaw: float) -> None:
        self.X_WT0, self.V_WT0, self.A_WT0 = X_WT0, np.zeros(6), np.zeros(6)
        self.yaw, self.yaw_rate = yaw, 0.0

    def args(self) -> tuple:
        return self.X_WT0, self.V_WT0, self.A_WT0, self.yaw, self.yaw_rate


class _Follow:
    """Teleop on the Python host: each tick the master stream's latest sample through the C++
    teleop tick into ``target``; the master's hand in the world for the log."""

    def __init__(self, arm, target: _Target, teleop: dict, receiver, sender) -> None:
        self.arm, self.target, self.teleop = arm, target, teleop
        self.receiver, self.sender = receiver, sender
        self.tick = _teleop_tick(arm, target.X_WT0, target.yaw, teleop)
        self.grace = arm.config.ticks(teleop["grace"])
        self.p_master = np.full(3, np.nan)  # [m] NaN before a sample

    def step(self, k: int, q: np.ndarray) -> set[str]:
        """Tick k with the measured joints q (dof,) [rad]; the faults it saw (master_stale)."""
        if self.sender is not None:
            self.sender(k * self.arm.dt)
        sample = self.receiver.poll()
        faults = {"master_stale"} if self.receiver.stale and k > self.grace else set()
        if sample is None:
            return faults
        X_M = self.teleop["X_world_master"] @ _pose(sample)
        self.p_master = X_M[:3, 3]
        if np.all(np.isfinite(q)):
            t = self.target
            t.X_WT0, t.V_WT0, t.A_WT0, t.yaw, t.yaw_rate, _, _ = self.tick.tick(
                k * self.arm.dt, X_M, sample.elbow_accel, q
            )
        return faults

    def link(self) -> tuple:
        """The log's teleop channels (report.TELEOP_COLUMNS)."""
        r = self.receiver
        return (*self.p_master, r.accepted, sum(r.rejected.values()))


def _teleop_tick(arm, X_start: np.ndarray, yaw_start: float, teleop: dict) -> _core.TeleopTick:
    """The C++ slave side of a teleop tick, built as the C++ host builds its own."""
    ENGAGE_TIME, FEEDFORWARD_HZ, YAW_FILTER_HZ = teleop_defaults()

    mapping = teleop["mapping"]
    return _core.TeleopTick(
        arm.dt, ENGAGE_TIME, FEEDFORWARD_HZ, YAW_FILTER_HZ, teleop["sensor_period"], X_start,
        yaw_start, np.linalg.inv(teleop["X_world_master"]), 1.0, teleop["estimator"].core,
        None if mapping is None else mapping.core,
    )  # fmt: skip


def _pose(sample) -> np.ndarray:
    """(4, 4) the master's hand pose of a stream sample, master frame."""
    import mujoco

    X, R = np.eye(4), np.zeros(9)
    mujoco.mju_quat2Mat(R, sample.quaternion)
    X[:3, :3], X[:3, 3] = R.reshape(3, 3), sample.position
    return X


def _report(supervisor, arm, reported: int) -> int:
    """Prints the faults that latched since the last call; returns how many are printed."""
    events = supervisor.events
    for e in events[reported if reported <= len(events) else 0 :]:
        joint = "" if e["joint"] is None else f" joint {arm.joints[e['joint']].name}"
        measured = f" value {e['value']:.4g} limit {e['limit']:.4g}" if e["limit"] else ""
        lines = [detail for name, detail in arm.faults() if name == e["fault"]]
        print_fault(e["tick"], e["time"], e["fault"], joint + measured, lines)
    return len(events)


def _log_row(log, loop, model, X_WT0, rate, supervisor, work: float, link=()) -> None:
    """One tick as a row of the run log; ``link``: its teleop channels (report.TELEOP_COLUMNS)."""
    r = loop.last_reading
    sent = np.zeros(model.dof) if loop.last_command is None else loop.last_command
    bits = lambda names: sum(FAULTS[f] for f in names)  # noqa: E731
    log.append(
        r.t, rate.starts[-1] - rate.starts[0], rate.lateness, work, np.nan,
        *model.tool_pose(r.q)[:3, 3], *X_WT0[:3, 3], *r.q, *r.qd, *sent,
        *(r.tau if r.tau is not None else np.zeros(model.dof)),
        *loop.controller.last.F_ext_WT, STATES.index(supervisor.state), bits(supervisor.active),
        bits(supervisor.latched), r.feedback_age, r.sensor_age, *link,
    )  # fmt: skip


def _summary(args, rate: RateLoop, supervisor, receiver) -> int:
    stats = rate.stats()
    args.result = {
        "ticks": stats["ticks"], "overruns": stats["overruns"], "drops": 0,
        "state": supervisor.state, "latched": supervisor.latched, "realtime": None,
    }  # fmt: skip
    print(
        f"{args.hw_command}: {stats['ticks']} ticks, "
        f"period {stats['period_mean_s'] * 1e3:.3f} ms, "
        f"jitter std {stats['jitter_std_s'] * 1e6:.0f} us, "
        f"max {stats['jitter_max_s'] * 1e6:.0f} us, overruns {stats['overruns']}; "
        f"supervisor {supervisor.state}, faults {supervisor.latched or 'none'}"
    )
    if receiver is not None:
        print_master({"accepted": receiver.accepted, "resyncs": receiver.resyncs,
                      "rejected": receiver.rejected})  # fmt: skip
    return 0 if supervisor.state == "running" else 1
