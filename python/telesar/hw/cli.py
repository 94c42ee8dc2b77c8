"""``telesar hw``: check, gravity, impedance and teleop on the real arm or simulated drives.

Every command runs :class:`telesar.sim.ClosedLoop` (read -> controller ->
safety supervisor -> write, or brake once the supervisor has disabled the
arm) at the configuration's control rate, prints each fault when it latches
(tick, fault, joint, value, limit, and what the bus reported), keeps reading
and logging the held arm after a stop until ``--duration`` ends, and ends
with a summary; Ctrl-C asks for a controlled stop (a second one ends at
once, braked). ``--log`` writes a crash-safe CSV with the run's
configuration in its comment lines.
"""

from __future__ import annotations

import argparse
import contextlib
import os
import signal
import time

import numpy as np

import telesar
from telesar._core import FAULTS, SafetySupervisor
from telesar.control import GravityCompensation, ImpedanceController
from telesar.hw import cia402 as co
from telesar.hw.config import ROBOT_TOML
from telesar.hw.rate import RateLoop
from telesar.hw.rig import open_arm
from telesar.hw.runlog import RunLog
from telesar.sim.loop import ClosedLoop

DEFAULT_CONFIG = ROBOT_TOML
HAND_GUIDING_DAMPING = 0.5  # [N m s/rad] per joint in `telesar hw gravity`
ELBOW_PERIOD = 0.01  # [s] the elbow sensor's period in `telesar hw teleop`
MASTER_GRACE = 0.1  # [s] after the start before a silent master stream is a fault
STATES = {"running": 0, "controlled_stop": 1, "disabled": 2}


def add_parser(commands) -> None:
    hw = commands.add_parser("hw", help="the real arm over CAN (or --sim drives)")
    sub = hw.add_subparsers(dest="hw_command", required=True)
    for name, help_text in (
        ("check", "bring the buses up, read every drive, report"),
        ("gravity", "gravity compensation: hand guiding"),
        ("impedance", "hold the current pose with Md, Bd, Kd"),
        ("teleop", "master-slave from the UDP master stream"),
    ):
        p = sub.add_parser(name, help=help_text)
        p.add_argument("--config", default=str(DEFAULT_CONFIG), help="robot configuration TOML")
        p.add_argument("--interface", help="python-can interface for every bus")
        p.add_argument("--channel", help="python-can channel for every bus")
        p.add_argument("--duration", type=float, default=2.0, help="[s]")
        p.add_argument(
            "--sim",
            nargs="?",
            const="lockstep",
            choices=("lockstep", "wallclock"),
            help="simulated drives: lockstep (simulated time, repeatable; the default) or "
            "wallclock (a thread on virtual buses, for timing work)",
        )
        p.add_argument(
            "--host",
            choices=("cpp", "python"),
            default="cpp",
            help="the control loop: cpp (the C++ host: SocketCAN or --sim; the default) or "
            "python (python-can: any interface, at the rates a Python loop holds)",
        )
        p.add_argument("--priority", type=int, default=0, help="SCHED_FIFO priority (C++ host)")
        p.add_argument("--cpu", type=int, default=-1, help="CPU to pin the C++ loop to")
        p.add_argument("--lock-memory", action="store_true", help="mlockall (C++ host)")
        p.add_argument("--log", help="CSV run log to write")
        p.add_argument("--overwrite", action="store_true", help="let --log replace a file")
        if name == "impedance":
            p.add_argument("--Md", type=float, default=1.5, help="[kg]")
            p.add_argument("--Bd", type=float, default=30.0, help="[N s/m]")
            p.add_argument("--Kd", type=float, default=300.0, help="[N/m]")
        if name == "teleop":
            p.add_argument("--port", type=int, default=47000, help="UDP port of the master stream")
            p.add_argument("--bind", default="127.0.0.1", help="address to receive it on")
        p.set_defaults(func=run)
    from telesar.hw.bench import add_parser as add_bench

    add_bench(sub)


def run(args: argparse.Namespace, drill=None) -> int:
    """Runs ``args.hw_command``. ``drill(k, arm, rig, loop)``, if given, is called before
    each tick k (fault drills: inject a fault, record the arm) and may return fault names
    to report to the supervisor."""
    # Everything slow happens before the drives are enabled: once they are, their watchdogs
    # quick-stop them if the host's RPDOs or heartbeat stop for more than a few cycles.
    teleop = args.hw_command == "teleop"
    stream = _master_stream(args) if teleop else (None, None)
    pieces = _teleop_pieces() if teleop else None
    with contextlib.ExitStack() as stack:
        if stream[0] is not None:
            stack.callback(stream[0].close)
        host = "python" if args.hw_command == "check" else args.host
        arm, _plant, rig, fds = stack.enter_context(
            open_arm(
                args.config,
                args.sim,
                args.interface,
                args.channel,
                host=host,
                enable=host != "cpp",
                drives_cpu=_other_cpu(args),
            )  # fmt: skip
        )
        if host == "cpp":
            return _control_cpp(args, arm, rig, fds, stream, pieces, drill)
        reading = arm.read()
        if args.hw_command == "check":
            return _check(arm, reading)
        return _control(args, arm, rig, stream, pieces, drill)


def _teleop_pieces() -> dict:
    """The elbow swivel estimator and the swivel mapping (slow to build: before enabling)."""
    from telesar.teleop.elbow_sensor import SwivelEstimator
    from telesar.teleop.mapping import SwivelMapping, slave_geometry
    from telesar.teleop.operator import operator_geometry

    return {
        "estimator": SwivelEstimator(operator_geometry()),
        "mapping": SwivelMapping(slave_geometry()),
    }


def _world_master(model) -> np.ndarray:
    """(4, 4) the master frame in the slave's world: its origin at the slave's shoulder (the
    MasterArm's default calibration)."""
    X = np.eye(4)
    X[:3, 3] = model.link_poses(np.zeros(model.dof))[0, :3, 3]
    return X


def _check(arm, reading) -> int:
    print(f"{'joint':<16}{'node':>5}{'bus':>6}{'q [rad]':>10}{'tau [N m]':>11}  status")
    for i, j in enumerate(arm.joints):
        print(
            f"{j.name:<16}{j.node_id:>5}{j.bus:>6}{reading.q[i]:>10.4f}"
            f"{reading.tau[i]:>11.3f}  0x{arm.status[i]:04X} ({co.state(int(arm.status[i]))})"
        )
    for b in arm.config.buses.values():
        print(f"bus {b.name}: {b.interface}/{b.channel} {b.bitrate} bit/s, load {b.load:.0%}")
    print(
        f"F/T wrench_S {np.round(reading.wrench_S, 3)}; faults {sorted(reading.faults) or 'none'}"
    )
    return 0 if not reading.faults else 1


def _controller(args, arm):
    model = arm.arm
    if args.hw_command == "gravity":
        return GravityCompensation(model, HAND_GUIDING_DAMPING, arm.wrist_sensor), ""
    controller = ImpedanceController(model, wrist_sensor=arm.wrist_sensor)
    gains = {k: getattr(args, k, d) for k, d in (("Md", 1.5), ("Bd", 30.0), ("Kd", 300.0))}
    controller.set_impedance(**gains)
    return controller, " ".join(f"{k}={v:g}" for k, v in gains.items())


def _other_cpu(args) -> int:
    """With --sim wallclock and the C++ loop pinned (--cpu), the simulated drives get another."""
    if args.sim != "wallclock" or getattr(args, "cpu", -1) < 0 or os.cpu_count() < 2:
        return -1
    return 0 if args.cpu != 0 else 1


def _control_cpp(args, arm, rig, fds, stream, pieces, drill) -> int:
    from telesar.hw.run_cpp import control_cpp, lock_memory, unlock_memory

    controller, gains = _controller(args, arm)
    log = _open_log(args, arm.arm, arm.config, gains)
    receiver, sender = stream
    teleop = None
    if receiver is not None:
        teleop = {"X_world_master": _world_master(arm.arm), "sensor_period": ELBOW_PERIOD,
                  "grace": MASTER_GRACE, **pieces}  # fmt: skip
    if args.lock_memory:  # before enabling: locking a process's pages takes a while
        print(f"real time: lock_memory {lock_memory()}")
    # Enabled last: from the first cycle the drives' watchdogs expect the host every tick.
    arm.enable()
    arm.read()
    try:
        return control_cpp(args, arm, rig, fds, controller, receiver, sender, teleop, log, drill)
    finally:
        if args.lock_memory:
            unlock_memory()


def _control(args, arm, rig, stream, pieces, drill) -> int:
    config, model = arm.config, arm.arm
    controller, gains = _controller(args, arm)
    supervisor = SafetySupervisor(model, arm.dt, config.safety_limits(model))
    reading = arm.read()
    supervisor.set_reference(model.gravity_torques(reading.q))  # what the brakes hold now
    loop = ClosedLoop(arm, controller, supervisor)
    X0 = model.tool_pose(reading.q)
    receiver, sender = stream
    yaw = float(reading.q[model.joint_names.index("shoulder_yaw")])
    xd0 = xdd0 = np.zeros(6)
    yaw_rate = 0.0
    teleop = _teleop_tick(arm, X0, yaw, pieces) if receiver is not None else None
    clock = (lambda: rig.time) if rig is not None and rig.mode == "lockstep" else None
    rate = RateLoop(config.control_rate, clock=clock, sleep=lambda s: None) if clock else None
    rate = rate or RateLoop(config.control_rate)
    limits = supervisor.limits
    log = _open_log(args, model, config, gains)
    grace = config.ticks(MASTER_GRACE)
    stop = {"asked": 0}
    previous = signal.signal(signal.SIGINT, lambda *_: stop.update(asked=stop["asked"] + 1))
    reported = 0
    try:
        for k in rate.ticks(config.ticks(args.duration)):
            external = {"overrun"} if rate.lateness > limits.overrun_time else set()
            if stop["asked"]:
                external.add("stop_requested")
            if drill is not None:
                external |= set(drill(k, arm, rig, loop) or ())
            if receiver is not None:
                if sender is not None:
                    sender(k * arm.dt)
                sample = receiver.poll()
                if receiver.stale and k > grace:
                    external.add("master_stale")
                last = loop.last_reading or reading
                if sample is not None and np.all(np.isfinite(last.q)):
                    # The C++ teleop tick (as the C++ host's): blend, feed-forward, swivel, yaw.
                    X_M = _world_master(model) @ _pose(sample)
                    X0, xd0, xdd0, yaw, yaw_rate, _, _ = teleop.tick(
                        k * arm.dt, X_M, sample.elbow_accel, last.q
                    )
            start = time.perf_counter()
            loop.tick(X0, xd0, xdd0, yaw, yaw_rate, external=tuple(sorted(external)))
            work = time.perf_counter() - start
            reported = _report(supervisor, arm, reported)
            if log is not None:
                _log_row(log, loop, model, X0, rate, supervisor, work)
            if stop["asked"] > 1 or (stop["asked"] and supervisor.state == "disabled"):
                break
    finally:
        signal.signal(signal.SIGINT, previous)
        if log is not None:
            log.close()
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
        rejected = ", ".join(f"{k} {v}" for k, v in sorted(receiver.rejected.items()))
        print(
            f"master stream: accepted {receiver.accepted}, rejected {rejected or 'none'}, "
            f"resynchronised {receiver.resyncs}"
        )
    return 0 if supervisor.state == "running" else 1


def _report(supervisor, arm, reported: int) -> int:
    """Prints the faults that latched since the last call; returns how many are printed."""
    events = supervisor.events
    for e in events[reported if reported <= len(events) else 0 :]:
        joint = "" if e["joint"] is None else f" joint {arm.joints[e['joint']].name}"
        measured = f" value {e['value']:.4g} limit {e['limit']:.4g}" if e["limit"] else ""
        print(f"tick {e['tick']} ({e['time']:.3f} s): {e['fault']}{joint}{measured}", flush=True)
        for name, detail in arm.faults():
            if name == e["fault"]:
                print(f"  {detail}", flush=True)
    return len(events)


def _open_log(args, model, config, gains: str) -> RunLog | None:
    if not args.log:
        return None
    n = model.dof
    columns = ["t", "wall", "lateness", "work", "x", "y", "z", "x0", "y0", "z0"]
    for name in ("q", "qd", "tau", "tau_measured"):
        columns += [f"{name}{i}" for i in range(n)]
    columns += [f"f_ext{i}" for i in range(6)]
    columns += ["state", "active", "latched", "feedback_age", "sensor_age"]
    comment = (
        f"telesar {telesar.__version__} hw {args.hw_command} sim={args.sim or 'no'} {gains}\n"
        f"config {config.path} control_rate {config.control_rate:g} Hz\n"
        f"safety {_limits_text(config.safety_limits(model))}"
    )
    return RunLog(args.log, columns, comment=comment, overwrite=args.overwrite)


def _limits_text(limits) -> str:
    names = ("force_transient", "force_quasi_static", "quasi_static_time", "torque_rate_max")
    names += ("stale_time", "ft_stale_time", "stop_time", "overrun_time")
    return " ".join(f"{k}={getattr(limits, k):g}" for k in names)


def _log_row(log, loop, model, X0, rate, supervisor, work: float) -> None:
    r = loop.last_reading
    sent = np.zeros(model.dof) if loop.last_command is None else loop.last_command
    bits = lambda names: sum(FAULTS[f] for f in names)  # noqa: E731
    log.append(
        r.t,
        rate.starts[-1] - rate.starts[0],
        rate.lateness,
        work,
        *model.tool_pose(r.q)[:3, 3],
        *X0[:3, 3],
        *r.q,
        *r.qd,
        *sent,
        *(r.tau if r.tau is not None else np.zeros(model.dof)),
        *loop.controller.last.f_ext,
        STATES[supervisor.state],
        bits(supervisor.active),
        bits(supervisor.latched),
        r.feedback_age,
        r.sensor_age,
    )


def _master_stream(args):
    """The UDP receiver; with --sim, a sender playing the scripted operator (Fig. 7) too."""
    from telesar.hw.master_stream import MasterReceiver, MasterSender

    receiver = MasterReceiver((args.bind, args.port), stale_after=0.1)
    if not args.sim:
        return receiver, None
    from telesar.teleop.operator import operator_geometry, scripted

    motion, geometry = scripted("fig7"), operator_geometry()
    out = MasterSender(receiver.address)
    return receiver, lambda t: out.send(
        geometry.hand.tool_pose(motion.at(t)), np.array([0, 0, 9.81])
    )


def _teleop_tick(arm, X_start: np.ndarray, yaw_start: float, pieces: dict):
    """The C++ slave side of a teleop tick (telesar._core.TeleopTick), as the C++ host runs it."""
    from telesar import _core
    from telesar.teleop.session import ENGAGE_TIME, FEEDFORWARD_HZ, YAW_FILTER_HZ

    return _core.TeleopTick(
        arm.dt, ENGAGE_TIME, FEEDFORWARD_HZ, YAW_FILTER_HZ, ELBOW_PERIOD, X_start, yaw_start,
        np.linalg.inv(_world_master(arm.arm)), 1.0, pieces["estimator"].core,
        pieces["mapping"].core,
    )  # fmt: skip


def _pose(sample) -> np.ndarray:
    import mujoco

    X, R = np.eye(4), np.zeros(9)
    mujoco.mju_quat2Mat(R, sample.quaternion)
    X[:3, :3], X[:3, 3] = R.reshape(3, 3), sample.position
    return X
