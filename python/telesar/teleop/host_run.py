"""The teleoperation run of :func:`telesar.teleop.session.run` through the C++ real-time host.

The slave: the C++ host (:class:`telesar.hw.cpp_host.CppHost`: its own master-stream
reader, TeleopTick, impedance controller and safety supervisor) on lockstep simulated
CiA 402 drives over socketpairs (:func:`telesar.hw.rig.simulated_sockets`). The master:
the direct run's samples (:func:`telesar.teleop.master_side.master_side`: the MasterArm's
reading of the hand each tick, the elbow accelerometer's latest reading at its rate), sent
each tick as a master-stream datagram over loopback UDP to the MasterReceiver whose socket
the host reads. Each tick: send, wait until the datagram is queued
(:meth:`telesar.hw.master_stream.MasterReceiver.wait`), the host's tick, the drives served
(the plant steps). Nothing waits on a clock: every run gives the same numbers.
"""

from __future__ import annotations

import contextlib

import numpy as np

from telesar.control import ImpedanceController
from telesar.data import REDUNDANT_JOINT
from telesar.hw.cpp_host import CppHost, LockstepLoop, fault_names, record_dtype
from telesar.hw.master_stream import MasterReceiver, MasterSender
from telesar.hw.rig import simulated_sockets
from telesar.sim import MujocoArm
from telesar.teleop.master import MasterArm
from telesar.teleop.master_side import master_side
from telesar.teleop.operator import OperatorMotion
from telesar.teleop.records import TeleopLog

GRACE = 0.1  # [s] after the start before a silent master stream is a fault
DATAGRAM_TIMEOUT = 1.0  # [s] a loopback datagram not queued by then: an error, not a wait


def run_cpp_host(
    motion: OperatorMotion,
    plant: MujocoArm,
    controller: ImpedanceController,
    geometry,
    master: MasterArm,
    estimator,
    mapper,
    end: float,
    q0: np.ndarray,
    robot_config,
    joint: str = REDUNDANT_JOINT,
) -> tuple[TeleopLog, LockstepLoop]:
    """The ticks of the session's run while the time is < ``end`` [s], through the C++ host.

    ``plant`` reset to ``q0`` (dof,) [rad]; ``controller`` the slave's impedance controller
    (the host copies it); ``geometry`` the slave's ArmGeometry; ``master`` the run's
    MasterArm (its calibration is the master frame given to the host); ``estimator`` and
    ``mapper`` the swivel estimator and the yaw mapping (or None), copied by the host;
    ``joint`` the redundant joint (the mapping's).
    The log's t is the master side's tick times; its estimated_swivel and yaw_target are
    the host's (its records). RuntimeError if the host latches a fault."""
    if master.scale != 1.0:
        raise ValueError("the C++ host's teleop tick has no master scale: it must be 1")
    # The master side, as the direct run's, in the master frame the packet carries.
    step, seed = plant.model.opt.timestep, plant.profile.seed
    side = master_side(motion, end, step, plant.substeps, seed, master.calibration)
    X_world_master = master.calibration  # (4, 4) master frame -> slave world
    X_packet = np.linalg.inv(X_world_master) @ side.X_M  # (ticks, 4, 4)
    accel = side.f_S[np.maximum(np.cumsum(side.sensed) - 1, 0)]  # (ticks, 3) [m/s^2] latest
    X_start = plant.arm.tool_pose(q0)
    yaw_start = float(q0[plant.arm.joint_names.index(joint)])
    if not controller.has_wrist_sensor:
        controller.set_wrist_sensor(plant.wrist_sensor)
    n, dof = len(side.t), plant.arm.dof
    with contextlib.ExitStack() as stack:
        receiver = MasterReceiver()
        stack.callback(receiver.close)
        sender = MasterSender(receiver.address)
        stack.callback(sender.close)
        arm, drives, fds = stack.enter_context(simulated_sockets(robot_config, plant))
        if abs(arm.dt - plant.dt) > 1e-12:
            raise ValueError(f"the configuration's period {arm.dt} s is not the plant's {plant.dt}")
        arm.enable()
        arm.read()
        host = CppHost(arm, fds, "impedance", impedance=controller)
        host.set_reference(plant.arm.gravity_torques(arm.q))
        host.post(X_WT0=X_start, q_joint0=yaw_start)
        host.enable_teleop(
            receiver, X_world_master, X_start, yaw_start, estimator, mapper, side.sensor_period,
            GRACE,
        )  # fmt: skip
        loop = LockstepLoop(host, drives, controller)
        records = np.zeros(n, dtype=record_dtype(dof))
        q, slave, slave_R = np.empty((n, dof)), np.empty((n, 3)), np.empty((n, 3, 3))
        for k in range(n):
            sender.send(X_packet[k], accel[k], timestamp=side.t[k])
            receiver.wait(DATAGRAM_TIMEOUT)
            records[k] = loop.tick()[0]
            if records["latched"][k]:
                names = fault_names(records["latched"][k])
                raise RuntimeError(f"the C++ host latched {names} at t = {k * host.dt:.3f} s")
            # The plant after the tick (as the direct run logs it).
            q[k], slave[k] = plant.data.qpos, plant.tool_position()
            slave_R[k] = plant.tool_rotation()
    # The direct run's tick times (the host's clock, tick * dt, is these to rounding).
    t = side.t
    log = TeleopLog(
        t=t,
        master=side.X_M[:, :3, 3].copy(),
        target=records["p_WT0"],
        slave=slave,
        slave_R=slave_R,
        operator_swivel=np.interp(t, motion.t, motion.swivel),
        estimated_swivel=records["swivel_estimate"],
        slave_swivel=np.array([geometry.swivel(q_k) for q_k in q]),
        yaw_target=records["yaw_target"],
        tau=records["tau_command"],
        q=q,
    )
    return log, loop
