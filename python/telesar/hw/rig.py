"""Opening the arm for hardware commands: real CAN buses, or simulated drives (``sim``).

The configuration's ``robot`` names the arm model (telesar.models.robots); its buses' protocol
the backend: CiA 402 drives (:class:`CanArm`, either host) or Damiao motors
(:class:`telesar.hw.damiao_arm.DamiaoArm`, the Python host: the C++ host speaks CiA 402 only).
"""

from __future__ import annotations

import contextlib
from pathlib import Path

from telesar.hw.can_arm import CanArm
from telesar.hw.config import RobotConfig, load_config, robot_name
from telesar.models.robots import robot
from telesar.sim.plant import MujocoArm
from telesar.sim.robot import robot_plant


@contextlib.contextmanager
def simulated_damiao(
    config: RobotConfig, plant: MujocoArm, mode: str = "lockstep", process: bool = False, **motors
):
    """Yields (DamiaoArm, DamiaoRig): simulated Damiao motors moving ``plant`` over socketpairs
    and a host on them, not yet enabled (``motors``: DamiaoNetwork's saved, zero_error).
    Lockstep: the host runs on the plant's clock and never waits for frames; ``process``
    (wallclock): the motors in a forked process (:class:`telesar.hw.damiao_rig.DamiaoRig`)."""
    from telesar.hw.damiao_arm import DamiaoArm
    from telesar.hw.damiao_rig import DamiaoRig

    rig = DamiaoRig(config, plant, mode, process, **motors)
    waits = {"feedback_timeout": 0.0, "reply_timeout": 0.0} if mode == "lockstep" else {}
    try:
        arm = DamiaoArm(config, plant.arm, buses=rig.buses, clock=lambda: rig.time, **waits)
        try:
            yield arm, rig
        finally:
            arm.close()
    finally:
        rig.close()


@contextlib.contextmanager
def simulated(config: RobotConfig, plant: MujocoArm, mode: str = "lockstep"):
    """Yields (CanArm, SimulatedArm): simulated drives moving ``plant`` and a host on them,
    not yet enabled. Lockstep: the host runs on the drives' simulated clock and never waits
    for frames (they are all there): every run gives the same numbers."""
    from telesar.hw.drive_sim import SimulatedArm

    rig = SimulatedArm(config, plant, mode).start()
    if mode == "lockstep":
        arm = CanArm(
            config,
            plant.arm,
            plant.wrist_sensor,
            buses=rig.buses,
            clock=lambda: rig.time,
            feedback_timeout=0.0,
        )
    else:
        arm = CanArm(config, plant.arm, plant.wrist_sensor, "virtual", rig.channels)
    try:
        yield arm, rig
    finally:
        arm.close()
        rig.close()


@contextlib.contextmanager
def simulated_sockets(
    config: RobotConfig, plant: MujocoArm, mode: str = "lockstep", priority: int = 0, cpu: int = -1
):
    """Yields (CanArm, drives, fds): simulated drives over socketpairs carrying struct
    can_frame (the C++ host's transport; fds: the host's ends by bus), the CanArm on them
    not yet enabled. Lockstep: ``drives`` is a SocketDrives that answers each frame the
    CanArm sends, and that the caller serves between the C++ host's ticks; wallclock: a
    DriveProcess serving them on the wall clock in a process of its own (at ``priority``,
    on ``cpu``, if given)."""
    import socket

    from telesar.hw.drive_process import DriveProcess
    from telesar.hw.drive_sim import DriveNetwork, SocketDrives
    from telesar.hw.fdbus import FdBus

    if mode not in ("lockstep", "wallclock"):
        raise ValueError(f"mode must be 'lockstep' or 'wallclock', got {mode!r}")
    pairs = {n: socket.socketpair(socket.AF_UNIX, socket.SOCK_SEQPACKET) for n in config.buses}
    ends = {n: p[1].fileno() for n, p in pairs.items()}
    try:
        if mode == "lockstep":
            drives = SocketDrives(DriveNetwork(config, plant), ends)
            buses = {n: FdBus(p[0].fileno(), n, on_send=drives.serve) for n, p in pairs.items()}
            arm = CanArm(config, plant.arm, plant.wrist_sensor, buses=buses,
                         clock=lambda: drives.time, feedback_timeout=0.0)  # fmt: skip
        else:
            drives = DriveProcess(config, plant, ends, priority, cpu).start()
            buses = {n: FdBus(p[0].fileno(), n) for n, p in pairs.items()}
            arm = CanArm(config, plant.arm, plant.wrist_sensor, buses=buses)
        try:
            yield arm, drives, {n: p[0].fileno() for n, p in pairs.items()}
        finally:
            arm.close()
            if mode == "wallclock":
                drives.stop()
    finally:
        for a, b in pairs.values():
            a.close()
            b.close()


def bus_fds(arm: CanArm) -> dict[str, int]:
    """The file descriptors of a CanArm's SocketCAN buses, for the C++ host."""
    fds = {}
    for name, bus in arm.buses.items():
        sock = getattr(bus, "socket", None)
        if sock is None:
            raise ValueError(
                f"bus {name}: the C++ host needs a SocketCAN bus (interface 'socketcan'), this is "
                f"{type(bus).__name__}: use --host python"
            )
        fds[name] = sock.fileno() if hasattr(sock, "fileno") else int(sock)
    return fds


@contextlib.contextmanager
def open_arm(
    config_path: Path | str,
    sim: str | None = None,
    interface: str | None = None,
    channel: str | None = None,
    profile: str = "ideal",
    host: str = "python",
    enable: bool = True,
    drives_cpu: int = -1,
):
    """Yields (CanArm enabled, the MuJoCo plant or None, the simulated drives or None, the
    buses' descriptors for the C++ host or None). With ``sim`` ("lockstep" or "wallclock")
    the drives are simulated around a MuJoCo arm at the Fig. 4 posture (over socketpairs
    for ``host="cpp"``). ``enable=False``: the caller enables (after its slow set-up: the
    drives' watchdogs run from the first cycle). On the way out the drives are braked, never
    left with zero torque (Damiao motors hold the arm: they have no brakes)."""
    plant = robot_plant(robot(robot_name(config_path)), profile)  # at the Fig. 4 posture
    config = load_config(config_path, plant.arm)
    with contextlib.ExitStack() as stack:
        fds = None
        if config.protocol == "damiao":
            from telesar.hw.damiao_arm import DamiaoArm

            if sim:
                # On the wall clock the motors run in a process of their own (never waiting
                # for this one's GIL, as real motors); their plant is then that process's.
                wall = sim == "wallclock"
                arm, rig = stack.enter_context(simulated_damiao(config, plant, sim, wall))
                fds = rig.host_fds if host == "cpp" else None
            else:
                channels = {name: channel for name in config.buses} if channel else None
                arm, rig = DamiaoArm(config, plant.arm, None, interface, channels), None
                stack.callback(arm.close)
                fds = bus_fds(arm) if host == "cpp" else None
        elif sim:
            if host == "cpp":
                # The drives poll a CPU of their own, at normal priority (a SCHED_FIFO busy loop
                # would starve that CPU's kernel work: RT throttling stalls of ~50 ms).
                sockets = simulated_sockets(config, plant, sim, 0, drives_cpu)
                arm, rig, fds = stack.enter_context(sockets)
            else:
                arm, rig = stack.enter_context(simulated(config, plant, sim))
        else:
            channels = {name: channel for name in config.buses} if channel else None
            arm, rig = CanArm(config, plant.arm, plant.wrist_sensor, interface, channels), None
            stack.callback(arm.close)
            fds = bus_fds(arm) if host == "cpp" else None
        if enable:
            arm.enable()
        try:
            yield arm, (plant if sim else None), rig, fds
        finally:
            with contextlib.suppress(Exception):
                if arm.enabled:
                    arm.brake()


@contextlib.contextmanager
def hil_backend(plant: MujocoArm, robot_config=None):
    """The arm a controller talks to: the plant itself, or (with a robot configuration)
    an enabled CanArm on lockstep simulated drives moving that plant."""
    if robot_config is None:
        yield plant
        return
    rig = simulated_damiao if robot_config.protocol == "damiao" else simulated
    with rig(robot_config, plant) as (arm, _):
        arm.enable()
        yield arm
