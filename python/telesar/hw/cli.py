"""``telesar hw``: check, gravity, impedance and teleop on the real arm or simulated drives.

Every command runs the fixed-rate loop with the safety supervisor last in the
tick, logs to ``--log`` (CSV, crash-safe) and prints the loop's period,
jitter and overruns and the supervisor's faults at the end.
"""

from __future__ import annotations

import argparse

import numpy as np

from telesar._core import SafetySupervisor
from telesar.control import ImpedanceController
from telesar.hw.config import ROBOT_TOML
from telesar.hw.rate import RateLoop
from telesar.hw.rig import open_arm
from telesar.hw.runlog import RunLog
from telesar.teleop.operator import minimum_jerk
from telesar.teleop.session import ENGAGE_TIME, _slerp_blend

DEFAULT_CONFIG = ROBOT_TOML
HAND_GUIDING_DAMPING = 0.5  # [N m s/rad] per joint in `telesar hw gravity`
OVERRUN_FAULT = 10  # a tick this many periods late is the supervisor's "overrun" fault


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
        p.add_argument("--sim", action="store_true", help="simulated drives on virtual buses")
        p.add_argument("--log", help="CSV run log to write")
        p.add_argument(
            "--overrun-periods",
            type=float,
            default=OVERRUN_FAULT,
            help=f"a tick this many periods late stops the arm (default {OVERRUN_FAULT})",
        )
        if name == "impedance":
            p.add_argument("--Md", type=float, default=1.5)
            p.add_argument("--Bd", type=float, default=30.0)
            p.add_argument("--Kd", type=float, default=300.0)
        if name == "teleop":
            p.add_argument("--port", type=int, default=47000, help="UDP port of the master stream")
        p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    # Everything slow happens before the drives are enabled: once they are, their watchdogs
    # fault them if SYNC stops for more than a few cycles.
    stream = _master_stream(args) if args.hw_command == "teleop" else (None, None)
    elbow = _ElbowToYaw() if args.hw_command == "teleop" else None
    with open_arm(args.config, args.sim, args.interface, args.channel) as (arm, plant):
        reading = arm.read()
        if args.hw_command == "check":
            print(f"{'joint':<16}{'node':>5}{'bus':>6}{'q [rad]':>10}{'tau [N m]':>11}  status")
            for i, j in enumerate(arm.joints):
                print(
                    f"{j.name:<16}{j.node_id:>5}{j.bus:>6}{reading.q[i]:>10.4f}"
                    f"{reading.tau[i]:>11.3f}  0x{arm.status[i]:04X}"
                )
            for b in arm.config.buses.values():
                print(
                    f"bus {b.name}: {b.interface}/{b.channel} {b.bitrate} bit/s, load {b.load:.0%}"
                )
            print(
                f"F/T wrench_S {np.round(reading.wrench_S, 3)}; "
                f"faults {sorted(reading.faults) or 'none'}"
            )
            return 0 if not reading.faults else 1
        return _control(args, arm, reading, stream, elbow)


def _control(args, arm, reading, stream, elbow) -> int:
    model = arm.arm
    supervisor = SafetySupervisor(model, arm.dt)
    supervisor.set_reference(model.gravity_torques(reading.q))  # what the brakes hold now
    controller = None
    X0 = model.tool_pose(reading.q)
    if args.hw_command in ("impedance", "teleop"):
        controller = ImpedanceController(model, wrist_sensor=arm.wrist_sensor)
        controller.set_impedance(
            Md=getattr(args, "Md", 1.5), Bd=getattr(args, "Bd", 30.0), Kd=getattr(args, "Kd", 300.0)
        )
    receiver, sender = stream
    X_start, yaw = X0.copy(), float(reading.q[2])
    X_start_yaw = yaw
    loop = RateLoop(1.0 / arm.dt)
    columns = [
        "t",
        "wall",
        "x",
        "y",
        "z",
        "x0",
        "y0",
        "z0",
        *(f"q{i}" for i in range(model.dof)),
        *(f"tau{i}" for i in range(model.dof)),
    ]
    log = RunLog(args.log, columns) if args.log else None
    try:
        for k in loop.ticks(int(round(args.duration / arm.dt))):
            if sender is not None:
                sender(k * arm.dt)
            reading = arm.read() if k else reading
            faults = set(reading.faults)
            if loop.lateness > args.overrun_periods * arm.dt:
                faults.add("overrun")
            if controller is None:  # hand guiding: gravity compensation, light damping
                command = model.gravity_torques(reading.q) - HAND_GUIDING_DAMPING * reading.qd
            else:
                if receiver is not None:
                    sample = receiver.poll()
                    faults |= {"master_stale"} if receiver.stale and k > 100 else set()
                    if sample is not None:
                        # Engagement: a minimum-jerk blend from the slave's pose to the master's.
                        s = float(minimum_jerk(np.array(k * arm.dt / ENGAGE_TIME)))
                        X0 = _slerp_blend(X_start, _master_pose(arm, sample), s)
                        if k % 10 == 0:
                            yaw = (1 - s) * float(X_start_yaw) + s * elbow(sample, X0, reading.q)
                command = controller.step_from_sensor(
                    reading.q, reading.qd, reading.wrench_S, X0, q_joint0=yaw
                )
            tau = supervisor.check(
                reading.q, reading.qd, command, np.zeros(6), sorted(faults), reading.feedback_age
            )
            arm.write(tau)
            if log:
                tool = model.tool_pose(reading.q)[:3, 3]
                wall = loop.starts[-1] - loop.starts[0]  # [s] since the first tick
                log.append(reading.t, wall, *tool, *X0[:3, 3], *reading.q, *tau)
    finally:
        if log:
            log.close()
        if receiver is not None:
            receiver.close()
    stats = loop.stats()
    print(
        f"{args.hw_command}: {stats['ticks']} ticks, "
        f"period {stats['period_mean_s'] * 1e3:.3f} ms, "
        f"jitter std {stats['jitter_std_s'] * 1e6:.0f} us, "
        f"max {stats['jitter_max_s'] * 1e6:.0f} us, overruns {stats['overruns']}; "
        f"supervisor {supervisor.state}, faults {supervisor.latched or 'none'}"
    )
    return 0 if supervisor.state == "running" else 1


def _master_stream(args):
    """The UDP receiver; with --sim, a sender playing the scripted operator (Fig. 7) too."""
    from telesar.hw.master_stream import MasterReceiver, MasterSender

    receiver = MasterReceiver(("127.0.0.1", args.port), stale_after=0.1)
    if not args.sim:
        return receiver, None
    from telesar.teleop.operator import operator_geometry, scripted

    motion, geometry = scripted("fig7"), operator_geometry()
    out = MasterSender(receiver.address)
    return receiver, lambda t: out.send(
        geometry.hand.tool_pose(motion.at(t)), np.array([0, 0, 9.81])
    )


class _ElbowToYaw:
    """Elbow accelerometer + hand pose -> swivel estimate -> the slave's shoulder-yaw target."""

    def __init__(self) -> None:
        from telesar.teleop.elbow_sensor import SwivelEstimator
        from telesar.teleop.mapping import SwivelMapping, slave_geometry
        from telesar.teleop.operator import operator_geometry

        self.estimator = SwivelEstimator(operator_geometry())
        self.mapping = SwivelMapping(slave_geometry())

    def __call__(self, sample, X0: np.ndarray, q: np.ndarray) -> float:
        import mujoco

        X = np.eye(4)
        R = np.zeros(9)
        mujoco.mju_quat2Mat(R, sample.quaternion)
        X[:3, :3], X[:3, 3] = R.reshape(3, 3), sample.position
        psi = self.estimator.update(X, sample.elbow_accel, 0.01).psi
        return self.mapping(psi, X0, q)


def _master_pose(arm, sample) -> np.ndarray:
    """The master's hand pose in the slave's world (the MasterArm's default calibration)."""
    import mujoco

    X = np.eye(4)
    R = np.zeros(9)
    mujoco.mju_quat2Mat(R, sample.quaternion)
    X[:3, :3], X[:3, 3] = R.reshape(3, 3), sample.position
    X[:3, 3] += arm.arm.link_poses(np.zeros(arm.arm.dof))[0, :3, 3]  # master origin at the shoulder
    return X
