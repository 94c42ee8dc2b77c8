"""Bilateral teleoperation in simulation: the operator's hand on the actuated master, the slave
against its environment, two plants stepped together that share only the link's packets.

The master is a device (telesar.bilateral.device.SimulatedMaster: the arm interface, its world
the slave's, the operator's elbow accelerometer) with the simulated operator on it
(telesar.bilateral.operator). Each control period k, at t = k dt, in this order (what a
real-time host runs on each side):

0. each side's link end takes what the network (telesar.bilateral.channel) delivered by t:
   without delay, jitter or loss, the other side's packet of the last period;
1. both arms read their sensors (``read()``);
2. the slave's teleop tick (``telesar._core.TeleopTick``, as the unilateral session's) on the
   master's last packet: its pose as X_M and, when ``sensor_due(t)``, its elbow reading
   ``f_elbow`` as f_S, with the slave's measured joints: the swivel estimate and the redundant
   joint's (shoulder yaw) target and rate; its pose outputs are not used (the bilateral target
   is the packet's);
3. each side's controller (telesar.bilateral.control) computes its torque from its own reading
   and the other side's last packet (a period old: what a link at the control rate carries),
   the slave's PD joint given the tick's yaw and yaw rate;
4. each side sends this period's packet (the master's with the operator's elbow reading) into
   its direction's channel;
5. the master device's ``write(tau)``: the operator's grasp (telesar.bilateral.grasp) pulls the
   handle toward the intended pose (telesar.bilateral.scenarios) and carries the hand's weight,
   the master plant steps, the operator's arm follows the handle at the intended swivel; the
   slave plant steps.

Before the first packet arrives the slave assumes the master at rest at its start with no
elbow reading (zeros: the estimator holds). The master's world is the slave's: its kinematics
are the slave's less the upper-arm yaw, on the same base (telesar.models.master); the operator's
frame is the robot's master calibration (telesar.models.robots) inverted.

``run(..., engine="cpp")`` runs the same loop in C++ (telesar.bilateral.cpp_loop, cpp/sim/
bilateral_rollout.hpp) on the same set-up, the GIL released, about seven times faster: the
same C++ pieces in both loops, every logged array bit-identical (tests/test_bilateral_rollout.py).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

import telesar._core as _core
from telesar.bilateral.channel import Network, deliver
from telesar.bilateral.control import Coupling, Packet, Side
from telesar.bilateral.device import SimulatedMaster
from telesar.bilateral.environment import (
    APPROACH_GAP,
    TOOL_GEOM,
    environment_names,
    slave_scene,
    stated,
    tune_contacts,
)
from telesar.bilateral.grasp import HandGrasp
from telesar.bilateral.link import MASTER_TO_SLAVE, SLAVE_TO_MASTER, LinkEnd, encode
from telesar.bilateral.scenarios import Intention, intention
from telesar.bilateral.wave import playout
from telesar.models.robots import robot
from telesar.sim import MujocoArm
from telesar.teleop.elbow_sensor import SwivelEstimator
from telesar.teleop.mapping import SwivelMapping
from telesar.teleop.master import master_calibration
from telesar.teleop.operator import operator_geometry
from telesar.teleop.session import ENGAGE_TIME, FEEDFORWARD_HZ, YAW_FILTER_HZ
from telesar.teleop.swivel import plant_geometry

ROBOT = robot("telesar")  # the slave: its redundant joint, swivel geometry, master calibration
ENVIRONMENT = {"free": "free", "wall": "wall", "soft": "soft", "chirp": "soft", "elbow": "free"}
PRESS_FORCE = 10.0  # [N] the contact force the operator means to reach (through the grasp)


@dataclass
class BilateralLog:
    """One row per control period, world frame: master handle and slave tool positions [m], the
    force the operator's hand applies to the handle (the grasp's, less the hand's inertia) and
    the one the environment applies to the tool [N] (both true, from the simulation), the
    intended hand position, the scenario's phases and the environment's k; the operator's
    (intended) elbow swivel, the slave's estimate of it and the slave's own swivel [rad]."""

    t: np.ndarray
    xm: np.ndarray  # (n, 3)
    xs: np.ndarray  # (n, 3)
    fh: np.ndarray  # (n, 3)
    fe: np.ndarray  # (n, 3)
    x_intended: np.ndarray  # (n, 3)
    phases: dict
    env_stiffness: float | None  # [N/m]
    env_damping: float | None  # [N s/m]
    operator_swivel: np.ndarray  # (n,) [rad]
    estimated_swivel: np.ndarray  # (n,) [rad]
    slave_swivel: np.ndarray  # (n,) [rad]
    # What each side's supervisor did ({"master": ..., "slave": ...}: ControlTick.summary()).
    safety: dict = field(default_factory=dict)


def _packet(arm, reading, side: Side, f_elbow: np.ndarray | None = None) -> Packet:
    """What a side sends: its tool's pose and twist from its encoders, the wrench it measured
    (and, from the master, the operator's elbow reading)."""
    X, V = arm.tool_pose(reading.q), arm.tool_twist(reading.q, reading.qd)
    elbow = np.zeros(3) if f_elbow is None else f_elbow
    return Packet(X, V, side.F_measured, elbow, side.E_in, side.W)


def _teleop_tick(slave: MujocoArm, geometry, q_start: np.ndarray, calibration: np.ndarray,
                 operator) -> _core.TeleopTick:  # fmt: skip
    """The slave side of the unilateral teleop tick (telesar.teleop.session's) for this run:
    the elbow sensor's swivel estimate (the ``operator``'s arm and sensor period) mapped onto
    the slave's swivel (its ``geometry``) through its redundant joint, from its start q_start
    (dof,) [rad]; ``calibration`` (4, 4): the master's frame in the slave's world."""
    joint = ROBOT.redundant_joint
    estimator = SwivelEstimator(operator_geometry(operator.side))
    yaw_start = float(q_start[slave.arm.joint_names.index(joint)])
    return _core.TeleopTick(
        slave.dt, ENGAGE_TIME, FEEDFORWARD_HZ, YAW_FILTER_HZ, operator.period,
        slave.arm.tool_pose(q_start), yaw_start, np.linalg.inv(calibration), 1.0,
        estimator.core, SwivelMapping(geometry, joint).core,
    )  # fmt: skip


def scene(scenario: str, profile: str, stiffness: float | None, grasp: HandGrasp,
          control_rate: float = 1000.0) -> tuple[MujocoArm, Intention, list, float | None,
                                                  float | None]:  # fmt: skip
    """The slave plant in the scenario's environment (``stiffness`` [N/m], None: its default)
    at Fig. 4, the operator's intended motion for ``grasp``, the environment's geom names and
    its stated k [N/m] and b [N s/m] (None in free space)."""
    env = ENVIRONMENT.get(scenario)
    if env is None:
        raise ValueError(f"unknown scenario {scenario!r}; choose one of {list(ENVIRONMENT)}")
    slave = MujocoArm(profile, control_rate, xml=slave_scene(env, stiffness))
    tune_contacts(slave.model)  # the profile's mass changes kept off the stated k and b
    slave.reset(slave.model.key_qpos[slave.model.key("fig4").id])
    names = environment_names(slave.model)
    k_env, b_env = stated(slave.model, names[0])[:2] if names else (None, None)
    # The operator means to press PRESS_FORCE into the environment through the grasp's spring
    # (the two springs in series).
    press = PRESS_FORCE * (1.0 / grasp.K + 1.0 / k_env) if k_env else 0.0
    plan = intention(scenario, slave.dt, APPROACH_GAP if env != "free" else 0.0, press)
    return slave, plan, names, k_env, b_env


ENGINES = ("python", "cpp")  # the loop's: the reference in Python, or all of it in C++


@dataclass
class Parts:
    """One run's set-up, what either engine's loop runs on: the network's two channels, the
    plants and devices, the two sides' controllers, the slave's teleop tick and swivel
    geometry, the environment's geom names, the handle's start X0 (4, 4)."""

    to_slave: _core.Channel
    to_master: _core.Channel
    master: SimulatedMaster
    slave: MujocoArm
    sides: tuple[Side, Side]
    tick: _core.TeleopTick
    geometry: object  # telesar.teleop.swivel.ArmGeometry
    names: list
    X0: np.ndarray
    ticks: tuple[_core.ControlTick, _core.ControlTick]  # each side's supervision (master, slave)
    tool_body: int  # the slave tool's body (the environment's force on it); -1: no environment


def run(scenario: str, architecture: str, profile: str = "ideal",
        stiffness: float | None = None, grasp: HandGrasp | None = None,
        coupling: Coupling | None = None, control_rate: float = 1000.0,
        duration: float | None = None, network: Network | None = None,
        method: str = "none", slave_stiffness: float | None = None,
        engine: str = "python") -> BilateralLog:  # fmt: skip
    """One bilateral run; ``stiffness`` [N/m] of the environment (None: the scenario's
    default: wall 50 kN/m, soft 500 N/m), ``duration`` [s] (None: the scenario's), ``network``
    the link's two channels (None: no delay, jitter or loss: each packet read a period late),
    ``method`` the delay's control on both sides (none, tdpa, wave: telesar.bilateral.
    passivity, telesar.bilateral.wave), ``slave_stiffness`` [N/m] a following slave's Kd
    (telesar.bilateral.control.follower_gains; None: the paper's); ``engine``: "python" (the
    loop below, the reference) or "cpp" (the same loop in C++, telesar.bilateral.cpp_loop)."""
    if engine not in ENGINES:
        raise ValueError(f"unknown engine {engine!r}; one of {ENGINES}")
    grasp = HandGrasp() if grasp is None else grasp
    to_slave, to_master = (network or Network()).channels()
    coupling = Coupling() if coupling is None else coupling
    slave, plan, names, k_env, b_env = scene(scenario, profile, stiffness, grasp, control_rate)
    dt = slave.dt
    calibration = master_calibration(ROBOT, slave)
    master = SimulatedMaster(profile, control_rate, plan, grasp, calibration, ROBOT.side,
                             seed=slave.profile.seed)  # fmt: skip
    delay = slave.profile.delay_ticks
    margin = playout(network)  # [s] the wave method's jitter margin
    # The ideal profile's plant has no joint friction: the controller's model neither.
    friction = None if master.plant.profile.friction else np.zeros(master.arm.dof)
    sides = (
        Side(master.arm, master.wrist_sensor, "pseudo_inverse", "master", architecture, coupling,
             dt=dt, delay_ticks=delay, friction=friction, method=method, playout=margin),
        Side(slave.arm, slave.wrist_sensor, "shoulder_yaw_pd", "slave", architecture, coupling,
             dt=dt, delay_ticks=delay, pd_joint=ROBOT.redundant_joint, method=method,
             slave_stiffness=slave_stiffness, playout=margin),
    )  # fmt: skip
    # The slave's 7th DOF from the operator's elbow, from the slave's start as it reads it.
    geometry = plant_geometry(slave)
    tick = _teleop_tick(slave, geometry, slave.read().q, calibration, master.operator)
    end = plan.duration if duration is None else min(duration, plan.duration)
    n = int(round(end / dt))
    X0 = master.operator.X0  # the handle's start as the master reads it
    # Each arm's torque passes its supervisor (the core's limits for its model).
    supervisors = (_core.SafetySupervisor(master.arm, dt), _core.SafetySupervisor(slave.arm, dt))
    ticks = tuple(_core.ControlTick(s) for s in supervisors)
    tool_body = int(slave.model.geom(TOOL_GEOM).bodyid[0]) if names else -1
    parts = Parts(to_slave, to_master, master, slave, sides, tick, geometry, names, X0, ticks,
                  tool_body)  # fmt: skip
    if engine == "cpp":
        from telesar.bilateral.cpp_loop import run_loop

        log, swivel = run_loop(parts, n)
    else:
        log, swivel = _run_loop(parts, n)
    result = bilateral_log(log, swivel, dt, grasp.hand_mass, plan.phases, k_env, b_env)
    result.safety = {side: t.summary() for side, t in zip(("master", "slave"), ticks, strict=True)}
    return result


def _run_loop(parts: Parts, n: int) -> tuple[dict, dict]:
    """The loop of :func:`run` for ``n`` periods (the module docstring's order): the rows (xm,
    xs, fh (the grasp's force), fe, xi (n, 3)) and the swivels (operator, estimated, slave
    (n,) [rad])."""
    master, slave, sides, tick = parts.master, parts.slave, parts.sides, parts.tick
    names = parts.names
    dt = slave.dt
    # Each side's receiving end of the link: the other's packets as datagrams, checked.
    start = Packet(parts.X0, np.zeros(6), np.zeros(6))
    at_slave, at_master = LinkEnd(MASTER_TO_SLAVE, start), LinkEnd(SLAVE_TO_MASTER, start)
    log = {k: np.zeros((n, 3)) for k in ("xm", "xs", "fh", "fe", "xi")}
    swivel = {k: np.zeros(n) for k in ("operator", "estimated", "slave")}
    for k in range(n):
        t = k * dt
        # What the network has delivered by now (without delay: the last period's packets).
        deliver(parts.to_slave, t, at_slave)
        deliver(parts.to_master, t, at_master)
        rm, rs = master.read(), slave.read()
        # The slave's teleop tick on the master's last packet: the yaw from the elbow.
        from_master = at_slave.latest
        f_S = from_master.f_elbow if tick.sensor_due(t) else None
        _, _, _, yaw, yaw_rate, psi, _ = tick.tick(t, from_master.X, f_S, rs.q)
        tau_m = sides[0].torque(rm.q, rm.qd, rm.wrench_S, at_master.latest, now=t)
        tau_s = sides[1].torque(rs.q, rs.qd, rs.wrench_S, from_master, yaw, yaw_rate, now=t)
        # Each side's supervisor: its torque, or None: the brakes.
        tau_m = parts.ticks[0].supervise(rm.q, rm.qd, tau_m, sides[0].F_measured)
        tau_s = parts.ticks[1].supervise(rs.q, rs.qd, tau_s, sides[1].F_measured)
        # This period's packets into the network.
        f_elbow = master.elbow_accel()
        packet = _packet(master.arm, rm, sides[0], f_elbow)
        parts.to_slave.send(encode(MASTER_TO_SLAVE, k, t, packet), t)
        parts.to_master.send(encode(SLAVE_TO_MASTER, k, t, _packet(slave.arm, rs, sides[1])), t)
        # The master's period (the operator's hand on the handle), then the slave's.
        if tau_m is None:
            master.brake()
        else:
            master.write(tau_m)
        log["xm"][k], log["xs"][k] = master.handle[:3, 3], slave.tool_position()
        log["fh"][k] = master.wrench[:3] + master.operator.hand_weight
        log["xi"][k] = master.operator.intended(k)[0][:3, 3]
        # The environment's force on the tool: its body's (read by the slave's mj_forward).
        log["fe"][k] = slave.data.cfrc_ext[parts.tool_body, 3:] if names else 0.0
        swivel["operator"][k], swivel["estimated"][k] = master.operator.swivel(k), psi
        swivel["slave"][k] = parts.geometry.swivel(slave.data.qpos)
        if tau_s is None:
            slave.brake()
        else:
            slave.step(tau_s)
    return log, swivel


def bilateral_log(log: dict, swivel: dict, dt: float, hand_mass: float, phases: dict,
                  k_env: float | None, b_env: float | None) -> BilateralLog:  # fmt: skip
    """The run's :class:`BilateralLog` from its rows (``log``: xm, xs, fh (the grasp's force),
    fe, xi, (n, 3); ``swivel``: operator, estimated, slave, (n,) [rad]) every ``dt`` [s]."""
    t = np.arange(len(log["xm"])) * dt
    # The hand's own inertia is the operator's: the force on the handle is the grasp's less it.
    accel = np.zeros_like(log["xm"])
    accel[1:-1] = (log["xm"][2:] - 2 * log["xm"][1:-1] + log["xm"][:-2]) / dt**2
    fh = log["fh"] - hand_mass * accel
    psi = (swivel[k] for k in ("operator", "estimated", "slave"))
    return BilateralLog(t, log["xm"], log["xs"], fh, log["fe"], log["xi"], phases, k_env, b_env,
                        *psi)  # fmt: skip
