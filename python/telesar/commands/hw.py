"""``telesar hw``: check, gravity, impedance and teleop on the real arm or simulated drives.

This module parses and sets up; the cycle is a host's: the C++ host by default
(:func:`telesar.hw.run_cpp.control_cpp`, SocketCAN or ``--sim``) or the
python-can host (``--host python``: :func:`telesar.hw.run_python.control_python`,
whose tick is :class:`telesar.sim.ClosedLoop`'s). Either prints each fault when
it latches (tick, fault, joint, value, limit, and what the bus reported), keeps
reading and logging the held arm after a stop until ``--duration`` ends, and
ends with a summary; Ctrl-C asks for a controlled stop (a second one ends at
once, braked). ``--log`` writes a crash-safe CSV with the run's configuration
in its comment lines. ``check`` sets the drives up, leaves them switched on
(brakes closed) and reports what the host reads of each; on Damiao motors (OpenArm) it runs
their set-up and zero check and leaves them disabled, as they were.
"""

from __future__ import annotations

import argparse
import contextlib
import os

import numpy as np

import telesar.commands.args as arg
from telesar.bilateral.control import ARCHITECTURES, host_link_settings, impedance_gains
from telesar.bilateral.passivity import METHODS
from telesar.control import DEFAULT_GAINS, GravityCompensation, ImpedanceController
from telesar.hw.can_arm import BusUnavailable
from telesar.hw.config import ROBOT_TOML, config_file, robot_name
from telesar.hw.report import open_run_log, print_check
from telesar.hw.rig import open_arm
from telesar.hw.run_cpp import check_cpp, control_cpp, lock_memory, unlock_memory
from telesar.hw.run_python import control_python
from telesar.models.robots import robot
from telesar.sim.robot import robot_plant
from telesar.teleop.master import master_calibration
from telesar.teleop.swivel import plant_geometry
from telesar.viewer.watch import watching

DEFAULT_CONFIG = ROBOT_TOML
HAND_GUIDING_DAMPING = 0.5  # [N m s/rad] per joint in `telesar hw gravity`
ELBOW_PERIOD = 0.01  # [s] the elbow sensor's period in `telesar hw teleop`
MASTER_GRACE = 0.1  # [s] after the start before a silent master stream is a fault
NO_ADAPTER = (
    "no CAN adapter? --sim runs simulated drives; --interface and --channel choose another "
    "(e.g. --interface pcan --channel PCAN_USBBUS1 --host python)"
)
DEFAULTS = {k: DEFAULT_GAINS[k] for k in ("Md", "Bd", "Kd")}  # [kg], [N s/m], [N/m] hw impedance


def add_parser(commands) -> argparse._SubParsersAction:
    """Adds ``hw`` and its commands to the ``telesar`` command line; returns its subcommands
    (where ``telesar.cli`` adds ``hw bench`` and ``hw master``)."""
    hw = commands.add_parser("hw", help="the real arm over CAN (or --sim drives)")
    sub = hw.add_subparsers(dest="hw_command", required=True, metavar="COMMAND")
    for name, help_text in (
        ("check", "bring the buses up, read every drive, report"),
        ("gravity", "gravity compensation: hand guiding"),
        ("impedance", "hold the current pose with Md, Bd, Kd"),
        ("teleop", "master-slave from the UDP master stream"),
    ):
        p = sub.add_parser(name, help=help_text, description=help_text)
        _arm_options(p)
        if name != "check":  # check runs a fixed number of cycles, logs nothing
            _control_options(p)
        if name == "impedance":
            for gain, unit in (("Md", "kg"), ("Bd", "N s/m"), ("Kd", "N/m")):
                p.add_argument(f"--{gain}", type=arg.positive_float, default=DEFAULTS[gain],
                               help=f"[{unit}] target {gain}")  # fmt: skip
        if name == "teleop":
            p.add_argument(
                "--port", type=arg.port, default=47000, help="UDP port of the master stream"
            )
            p.add_argument("--bind", default="127.0.0.1", help="address to receive it on")
            p.add_argument("--bilateral", nargs="?", const="impedance_bilateral",
                           choices=ARCHITECTURES, metavar="ARCHITECTURE",
                           help="bilateral: the master's link packets on --port from --master, "
                           "the slave's sent back (C++ host; docs/bilateral.md) [alone: "
                           f"impedance_bilateral; one of {', '.join(ARCHITECTURES)}]")  # fmt: skip
            p.add_argument("--master", type=arg.address, metavar="HOST:PORT",
                           help="the force-feedback master's link address (--bilateral): a "
                           "master arm, or `telesar hw master --sim` in another process (with "
                           "--sim wallclock) (default with --sim: a simulated master in this "
                           "process)")  # fmt: skip
            arg.network_options(p, "--sim --bilateral: the network the simulated master emulates")
            p.add_argument(
                "--method",
                choices=METHODS,
                default="none",
                help="--bilateral: the delay's control at the slave's port (and "
                "at the simulated master's); wave: --bilateral force_reflecting",
            )
            p.add_argument(
                "--playout",
                type=arg.nonnegative_float,
                metavar="S",
                help="[s] --method wave: the jitter margin of the waves' playout "
                "(default: 3 ms, plus the emulated network's spread with --sim)",
            )
            p.add_argument("--grace", type=arg.nonnegative_float, metavar="S",
                           help="[s] the master may be silent at the start (default: 0.1, with "
                           "--sim plus --delay; a delayed real master: give its round trip "
                           "more)")  # fmt: skip
        p.set_defaults(func=run)
    return sub


def _arm_options(p: argparse.ArgumentParser) -> None:
    """The options of every hw command: which arm, over which buses, by which host."""
    p.add_argument("--config", type=config_file, default=str(DEFAULT_CONFIG), metavar="TOML",
                   help="robot configuration: a TOML file, or a bundled robot's name (openarm, "
                   "telesar)")  # fmt: skip
    p.add_argument("--interface", type=arg.can_interface, help="python-can interface for every bus "
                   "(default: the configuration's, socketcan)")  # fmt: skip
    p.add_argument("--channel", help="python-can channel for every bus (default: the "
                   "configuration's, can0..can3)")  # fmt: skip
    p.add_argument(
        "--sim",
        nargs="?",
        const="lockstep",
        choices=("lockstep", "wallclock"),
        help="simulated drives: lockstep (simulated time, repeatable; what --sim alone means) "
        "or wallclock (a thread on virtual buses, for timing work) (default: none, the real arm)",
    )
    arg.viewer_options(p)
    p.add_argument(
        "--host",
        choices=("cpp", "python"),
        default="cpp",
        help="the control loop: cpp (the C++ host: SocketCAN or --sim; CiA 402 drives or "
        "Damiao motors) or python (python-can: any interface, at the rates a Python loop holds)",
    )


def _control_options(p: argparse.ArgumentParser) -> None:
    """The options of the commands that control the arm: how long, real time, the run log."""
    p.add_argument("--duration", type=arg.positive_float, default=2.0, metavar="S",
                   help="[s] of control (ticks at the configuration's rate)")  # fmt: skip
    p.add_argument("--priority", type=arg.priority, default=0,
                   help="SCHED_FIFO priority of the C++ loop, 0: none")  # fmt: skip
    p.add_argument("--cpu", type=arg.cpu, default=-1, help="CPU to pin the C++ loop to, -1: none")
    p.add_argument("--lock-memory", action="store_true", help="mlockall (C++ host)")
    p.add_argument("--log", type=arg.new_file, metavar="CSV", help="run log to write")
    arg.outputs(p, files=("log",), inputs=("config",))


def run(args: argparse.Namespace, drill=None) -> int:
    """Runs ``args.hw_command``. ``drill(k, arm, rig, loop)``, if given, is called before
    each tick k (fault drills: inject a fault, record the arm) and may return fault names
    to report to the supervisor."""
    # Everything slow happens before the drives are enabled: once they are, their watchdogs
    # quick-stop them if the host's RPDOs or heartbeat stop for more than a few cycles.
    teleop = args.hw_command == "teleop"
    if teleop and args.bilateral and args.sim and robot_name(args.config) != "telesar":
        raise ValueError("the simulated master is the bundled arm's (telesar.models.master): "
                         "--bilateral --sim needs a configuration of robot 'telesar'")  # fmt: skip
    chosen = robot(robot_name(args.config))  # the configuration's arm
    pieces = _teleop_pieces(chosen) if teleop else None
    if args.viewer and not args.sim:
        raise ValueError("--viewer shows the simulated drives' arm: add --sim")
    with contextlib.ExitStack() as stack:
        stack.enter_context(watching(args, f"hw {args.hw_command}"))  # before the plant
        bilateral = teleop and args.bilateral is not None
        if bilateral:
            receiver, sender = _bilateral_link(args, stack)
        elif teleop:
            receiver, sender = _master_stream(args, stack, chosen.side)
        else:
            receiver, sender = None, None
        try:
            arm, _plant, rig, fds = stack.enter_context(
                open_arm(
                    args.config,
                    args.sim,
                    args.interface,
                    args.channel,
                    host=args.host,
                    enable=False,
                    drives_cpu=_other_cpu(args),
                )  # fmt: skip
            )
        except BusUnavailable as error:
            raise BusUnavailable(f"{error}\n  {NO_ADAPTER}") from None
        if args.hw_command == "check":
            # CiA 402: set up and "switched on" (the brakes hold, nothing enabled); Damiao: the
            # registers and the zero check, the motors left disabled.
            if hasattr(arm, "set_up"):
                arm.set_up()
            else:
                arm.enable()
            if args.host == "cpp":
                return check_cpp(arm, rig, fds)
            r = arm.read()
            return print_check(arm, r.q, r.tau, arm.status, r.wrench_S, r.faults)
        controller, gains = _controller(args, arm, chosen.redundant_joint)
        log = open_run_log(args, arm.arm, arm.config, gains)
        if pieces is not None:
            pieces |= {"sensor_period": ELBOW_PERIOD, "grace": _grace(args)}
        if bilateral:  # how the slave takes the master's packets, the delay's method
            gains = _gains(args) if args.method in ("tdpa", "wave") else None
            pieces["settings"] = host_link_settings(
                args.bilateral, method=args.method, gains=gains, playout=_playout(args)
            )
        if args.host == "python":
            arm.enable()
            return control_python(args, arm, rig, controller, receiver, sender, pieces, log, drill)
        if args.lock_memory:  # before enabling: locking a process's pages takes a while
            print(f"real time: lock_memory {lock_memory()}")
        # Enabled last: from the first cycle the drives' watchdogs expect the host every tick.
        arm.enable()
        arm.read()
        try:
            return control_cpp(args, arm, rig, fds, controller, receiver, sender, pieces, log,
                               drill)  # fmt: skip
        finally:
            if args.lock_memory:
                unlock_memory()


def _teleop_pieces(chosen) -> dict:
    """The elbow swivel estimator of the operator's arm on the robot's side, the robot's
    swivel mapping and the master frame in its world (:class:`telesar.models.robots.Robot`;
    slow to build: before enabling)."""
    from telesar.teleop.elbow_sensor import SwivelEstimator
    from telesar.teleop.mapping import SwivelMapping
    from telesar.teleop.operator import operator_geometry

    plant = robot_plant(chosen)  # the robot's model, at its Fig. 4 posture
    return {
        "estimator": SwivelEstimator(operator_geometry(chosen.side)),
        "mapping": SwivelMapping(plant_geometry(plant), chosen.redundant_joint),
        "X_world_master": master_calibration(chosen, plant),
    }


def _gains(args) -> dict:
    """The impedance gains of the command line (impedance_bilateral: the virtual tool's)."""
    if getattr(args, "bilateral", None) == "impedance_bilateral":
        return impedance_gains()  # docs/bilateral.md
    return {k: getattr(args, k, d) for k, d in DEFAULTS.items()}


def _playout(args) -> float:
    """[s] the wave method's playout margin: --playout, else the emulated network's."""
    from telesar.bilateral.channel import Network
    from telesar.bilateral.wave import playout

    if args.playout is not None:
        return args.playout
    return playout(Network(args.delay, args.jitter, args.loss) if args.sim else None)


def _controller(args, arm, pd_joint: str):
    model = arm.arm
    if args.hw_command == "gravity":
        return GravityCompensation(model, HAND_GUIDING_DAMPING, arm.wrist_sensor), ""
    controller = ImpedanceController(model, pd_joint=pd_joint, wrist_sensor=arm.wrist_sensor)
    gains = _gains(args)
    controller.set_impedance(**gains)
    return controller, " ".join(f"{k}={v:g}" for k, v in gains.items())


def _other_cpu(args) -> int:
    """With --sim wallclock and the C++ loop pinned (--cpu), the simulated drives get another."""
    if args.sim != "wallclock" or getattr(args, "cpu", -1) < 0 or os.cpu_count() < 2:
        return -1
    return 0 if args.cpu != 0 else 1


def _grace(args) -> float:
    """[s] the master may be silent at the start: --grace, else MASTER_GRACE (plus the
    emulated round trip of a simulated master)."""
    if getattr(args, "grace", None) is not None:
        return args.grace
    return MASTER_GRACE + (getattr(args, "delay", 0.0) if args.sim else 0.0)


def _bilateral_link(args, stack: contextlib.ExitStack):
    """The slave's end of the bilateral link on (--bind, --port), connected to --master; with
    --sim, a simulated master (:func:`telesar.bilateral.master_end.simulated_master`) whose
    ticks the returned sender runs. Closed by ``stack``."""
    from telesar.bilateral.channel import Network
    from telesar.bilateral.link import SLAVE_TO_MASTER, UdpLink
    from telesar.bilateral.master_end import LINK_LIMITS, simulated_master, start_packet

    if args.host != "cpp":
        raise ValueError("--bilateral runs on the C++ host: leave out --host python")
    if args.method == "wave" and args.bilateral != "force_reflecting":
        raise ValueError("--method wave recodes the force-reflecting link: --bilateral "
                         "force_reflecting")  # fmt: skip
    if args.master is None and not args.sim:
        raise ValueError("--bilateral needs the master's link address: --master HOST:PORT")
    network = Network(args.delay, args.jitter, args.loss)
    if (not args.sim or args.master is not None) and not network.ideal:
        raise ValueError("--delay/--jitter/--loss are the simulated master's: with a real one, "
                         "emulate the network at it (telesar hw master --delay ...) and give "
                         "this side --grace")  # fmt: skip
    if args.master is not None and args.sim == "lockstep":
        raise ValueError("a master process at --master runs on the wall clock: --sim wallclock "
                         "(or leave out --master for the simulated one, lockstep)")  # fmt: skip
    link = UdpLink(SLAVE_TO_MASTER, start_packet(), (args.bind, args.port), limits=LINK_LIMITS)
    stack.callback(link.close)
    if args.master is not None:  # a real master, or `telesar hw master --sim` in its own process
        link.connect(args.master)
        return link, None
    end = simulated_master(args.bilateral, link.address, network=network, method=args.method,
                           playout=args.playout)  # fmt: skip
    stack.callback(end.close)
    link.connect(end.address)
    return link, end.sender(lockstep=args.sim != "wallclock")


def _master_stream(args, stack: contextlib.ExitStack, side: str):
    """The UDP receiver; with --sim, a sender playing the scripted operator's ``side`` arm
    (Fig. 7) too. Both sockets are closed by ``stack``."""
    from telesar.hw.master_stream import MasterReceiver, MasterSender

    receiver = MasterReceiver((args.bind, args.port), stale_after=0.1)
    stack.callback(receiver.close)
    if not args.sim:
        return receiver, None
    from telesar.teleop.operator import operator_geometry, scripted

    motion, geometry = scripted("fig7", side), operator_geometry(side)
    out = MasterSender(receiver.address)
    stack.callback(out.close)
    # Stamped with the run's time t [s] (simulated in lockstep): the speed check's clock.

    def send(t: float) -> int:
        out.send(geometry.hand.tool_pose(motion.at(t)), np.array([0, 0, 9.81]), timestamp=t)
        return 1  # one datagram on the wire

    return receiver, send
