"""A bilateral run of :func:`telesar.bilateral.session.run`'s scenarios through the C++
real-time host: the hardware path, end to end, in lockstep simulation.

The slave: the C++ host (:class:`telesar.hw.cpp_host.CppHost` in bilateral mode: the master's
link packets through its teleop tick, its impedance controller and safety supervisor, its
packet back every tick) on simulated CiA 402 drives over socketpairs moving the slave's scene
(the environment of the scenario). The master: a :class:`telesar.bilateral.master_end.
MasterEnd` on a :class:`telesar.bilateral.device.SimulatedMaster`, over loopback UDP. Each
tick: the host's reply to the last tick waited for, the master's tick (its packet sent), the
packet waited for, the host's tick, the drives served. Nothing waits on a clock: every run
gives the same numbers. What differs from the direct session: both ends blend the other's
pose in over the engagement time, and the slave reads the master's packet of the same period
(the master reads the slave's a period late).
"""

from __future__ import annotations

import contextlib

import numpy as np

from telesar.bilateral.channel import Network
from telesar.bilateral.control import Side, host_link_settings
from telesar.bilateral.device import SimulatedMaster
from telesar.bilateral.environment import TOOL_GEOM
from telesar.bilateral.grasp import HandGrasp
from telesar.bilateral.link import SLAVE_TO_MASTER, UdpLink
from telesar.bilateral.master_end import LINK_LIMITS, MasterEnd, start_packet
from telesar.bilateral.session import ROBOT, BilateralLog, bilateral_log, scene
from telesar.bilateral.wave import playout
from telesar.hw.config import ROBOT_TOML, load_config
from telesar.hw.cpp_host import CppHost, LockstepLoop, fault_names
from telesar.hw.rig import simulated_sockets
from telesar.hw.run_cpp import LINK_STALE
from telesar.teleop.elbow_sensor import SwivelEstimator
from telesar.teleop.mapping import SwivelMapping
from telesar.teleop.master import master_calibration
from telesar.teleop.operator import operator_geometry
from telesar.teleop.swivel import plant_geometry

GRACE = 0.1  # [s] after the start before a silent link is a fault
DATAGRAM_TIMEOUT = 1.0  # [s] a loopback datagram not queued by then: an error, not a wait


def run_host(scenario: str, architecture: str, profile: str = "ideal",
             stiffness: float | None = None, duration: float | None = None,
             config=ROBOT_TOML, network: Network | None = None,
             method: str = "none",
             slave_stiffness: float | None = None) -> tuple[BilateralLog, dict]:  # fmt: skip
    """The scenario through the C++ host on lockstep drives (robot configuration ``config``);
    the log (its swivels the operator's, the host's estimate, the slave's) and the host's link
    counts. ``network``: emulated at the master's end, both ways; ``method``: the delay's
    control on both ends (the host's own in C++); ``slave_stiffness`` [N/m] a following slave's
    Kd (None: the paper's). RuntimeError if the host latches a fault."""
    grasp = HandGrasp()
    slave, plan, names, k_env, b_env = scene(scenario, profile, stiffness, grasp)
    tool_body = int(slave.model.geom(TOOL_GEOM).bodyid[0]) if names else -1  # fe: its cfrc_ext
    calibration = master_calibration(ROBOT, slave)
    device = SimulatedMaster(profile, 1.0 / slave.dt, plan, grasp, calibration, ROBOT.side)
    friction = None if device.plant.profile.friction else np.zeros(device.arm.dof)
    delay, joint = slave.profile.delay_ticks, ROBOT.redundant_joint
    # The slave's controller as the direct session's (gains, observer); the host copies it.
    side = Side(
        slave.arm,
        slave.wrist_sensor,
        "shoulder_yaw_pd",
        "slave",
        architecture,
        dt=slave.dt,
        delay_ticks=delay,
        pd_joint=joint,
        slave_stiffness=slave_stiffness,
    )
    controller = side.controller
    geometry = plant_geometry(slave)
    end_time = plan.duration if duration is None else min(duration, plan.duration)
    n = int(round(end_time / slave.dt))
    log = {k: np.zeros((n, 3)) for k in ("xm", "xs", "fh", "fe", "xi")}
    swivel = {k: np.zeros(n) for k in ("operator", "estimated", "slave")}
    with contextlib.ExitStack() as stack:
        link = stack.enter_context(UdpLink(SLAVE_TO_MASTER, start_packet(), limits=LINK_LIMITS))
        master = stack.enter_context(MasterEnd(device, architecture, link.address,
                                               friction=friction, delay_ticks=delay,
                                               network=network, method=method))  # fmt: skip
        link.connect(master.address)
        robot_config = load_config(config, slave.arm)
        arm, drives, fds = stack.enter_context(simulated_sockets(robot_config, slave))
        arm.enable()
        arm.read()
        host = CppHost(arm, fds, "impedance", impedance=controller)
        q0 = arm.q.copy()
        X_start, yaw_start = slave.arm.tool_pose(q0), float(q0[slave.arm.joint_names.index(joint)])
        host.set_reference(slave.arm.gravity_torques(q0))
        host.post(X_WT0=X_start, q_joint0=yaw_start)
        settings = host_link_settings(architecture, method=method, gains=side.gains,
                                      playout=playout(network))  # fmt: skip
        host.enable_bilateral(
            link, settings, calibration, X_start, yaw_start,
            SwivelEstimator(operator_geometry(ROBOT.side)), SwivelMapping(geometry, joint),
            device.operator.period, GRACE + (network.rtt if network else 0.0), LINK_STALE,
        )  # fmt: skip
        loop, send = LockstepLoop(host, drives, controller), master.sender(lockstep=True)
        for k in range(n):
            if send(k * slave.dt):  # what is on the wire queued before the host reads
                link.wait(DATAGRAM_TIMEOUT)
            record = loop.tick()[0]
            if record["latched"]:
                names_ = fault_names(record["latched"])
                raise RuntimeError(f"the C++ host latched {names_} at t = {k * slave.dt:.3f} s")
            log["xm"][k], log["xs"][k] = device.handle[:3, 3], slave.tool_position()
            log["fh"][k] = device.wrench[:3] + device.operator.hand_weight
            log["xi"][k] = device.operator.intended(k)[0][:3, 3]
            log["fe"][k] = slave.data.cfrc_ext[tool_body, 3:] if names else 0.0
            swivel["operator"][k] = device.operator.swivel(k)
            swivel["estimated"][k] = record["swivel_estimate"]
            swivel["slave"][k] = geometry.swivel(slave.data.qpos)
        counts = host.link
    log = bilateral_log(log, swivel, slave.dt, grasp.hand_mass, plan.phases, k_env, b_env)
    return log, counts
