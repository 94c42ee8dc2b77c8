"""The actuated 6-DOF force-feedback master arm as a MuJoCo model (issue 13).

Its kinematics are the slave's (``telesar_arm.xml``) with ``shoulder_yaw`` locked at 0 (the
paper's master has no upper-arm rotation), so that no link length lives anywhere else: the
slave's bodies, joints, ranges and the sites ``elbow``, ``wrist``, ``ft_sensor`` and ``tool``
are kept; what the device is made of replaces the slave's mass, drives and geoms. Those numbers
live in ``master_device.toml`` alone (their sources in README.md, "The force-feedback master"):
the motors (Damiao DM-J4340-2EC at the shoulder and elbow, DM-J4310-2EC at the wrist, gear ratios
from :data:`telesar.data.GEAR_RATIOS`), each joint's friction and damping, the
encoder, and the construction (motor housings, aluminium tubes, the F/T sensor, the handle)
from which each body's mass, centre of mass and inertia are computed here.

The operator's hand (``hand_mass`` [kg], a point mass welded at the grasp point) is part of the
plant, not of the controller's model: a controller builds its ArmModel from ``master_spec()``
(no hand), :func:`controller_arm`, while the plant runs ``master_spec(hand_mass)``.
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

import mujoco
import numpy as np

from telesar.chain import find_chain, locked_spec, world_poses
from telesar.data import ARM_XML, GEAR_RATIOS, MODELS_DIR, REDUNDANT_JOINT
from telesar.mjcf import site_id
from telesar.model import ArmModel

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

DEVICE_TOML = MODELS_DIR / "master_device.toml"
LOCKED_JOINT = REDUNDANT_JOINT  # the 6-DOF master has no upper-arm rotation; locked at 0 [rad]
TOOL_SITE, SENSOR_SITE = "tool", "ft_sensor"
HAND_BODY = "operator_hand"  # the point mass of the operator's hand, when hand_mass > 0
ENCODER_NUMERIC = "telesar_encoder_counts_per_rev"  # <custom><numeric> in the master's model
KEYS = ("hanging", "fig4")  # the slave's postures, less the locked joint


def load_device(path: Path | str = DEVICE_TOML) -> dict:
    """The device's numbers (``master_device.toml``): motors, joints, encoder, parts."""
    with open(path, "rb") as f:
        device = tomllib.load(f)
    for key in ("motors", "joints", "encoder", "parts"):
        if key not in device:
            raise ValueError(f"{path}: no [{key}] section")
    for joint, entry in device["joints"].items():
        motor = entry.get("motor")
        if motor not in device["motors"] or motor not in GEAR_RATIOS:
            raise ValueError(
                f"{path}: joint '{joint}' names motor {motor!r}; known: "
                f"{sorted(set(device['motors']) & set(GEAR_RATIOS))}"
            )
    return device


DEVICE = load_device()
ENCODER_COUNTS_PER_REV = int(DEVICE["encoder"]["counts_per_rev"])


def armature(motor: str, device: dict = DEVICE) -> float:
    """Reflected rotor inertia [kg m^2] at the joint: rotor inertia x gear ratio^2."""
    return device["motors"][motor]["rotor_inertia"] * GEAR_RATIOS[motor] ** 2


def peak_torques(device: dict = DEVICE) -> dict[str, float]:
    """Each joint's torque limit [N m]: its motor's peak torque at the output."""
    return {j: device["motors"][e["motor"]]["peak_torque"] for j, e in device["joints"].items()}


def rated_torques(device: dict = DEVICE) -> dict[str, float]:
    """Each joint's continuous torque [N m]: its motor's rated torque at the output."""
    return {j: device["motors"][e["motor"]]["rated_torque"] for j, e in device["joints"].items()}


def _cylinder(mass: float, r_out: float, r_in: float, length: float, axis) -> np.ndarray:
    """(3, 3) inertia [kg m^2] about its centre of a (hollow) cylinder along unit ``axis``."""
    a = np.asarray(axis, float) / np.linalg.norm(axis)
    r2 = r_out**2 + r_in**2
    along, across = mass * r2 / 2.0, mass * (3.0 * r2 + length**2) / 12.0
    return across * (np.eye(3) - np.outer(a, a)) + along * np.outer(a, a)


def _part(
    part: dict, device: dict, X_W: dict, site_W: dict
) -> tuple[float, np.ndarray, np.ndarray, np.ndarray, float]:
    """One part: mass [kg], centre (3,) [m] and inertia (3, 3) about it [kg m^2] in its
    body's frame, and the segment (2, 3) [m] and radius [m] of its geom."""
    X_inv = np.linalg.inv(X_W[part["body"]])
    if part["kind"] == "tube":
        end = (X_inv @ X_W[part["child"]])[:3, 3]
        d = end / np.linalg.norm(end)
        a, b = d * part["gap_start"], end - d * part["gap_end"]
        r_out = part["outer_diameter"] / 2.0
        r_in = r_out - part["wall"]
        length = float(np.linalg.norm(b - a))
        mass = part["density"] * math.pi * (r_out**2 - r_in**2) * length
        return mass, (a + b) / 2.0, _cylinder(mass, r_out, r_in, length, d), np.array([a, b]), r_out
    centre = np.asarray(part.get("offset", [0.0, 0.0, 0.0]), float)
    if "at_site" in part:
        centre = centre + (X_inv @ np.append(site_W[part["at_site"]], 1.0))[:3]
    if part["kind"] == "motor":
        spec = device["motors"][part["motor"]]
        mass, radius, length = spec["mass"], spec["diameter"] / 2.0, spec["length"]
    elif part["kind"] == "cylinder":
        radius, length = part["diameter"] / 2.0, part["length"]
        mass = part.get("mass", part.get("density", 0.0) * math.pi * radius**2 * length)
    else:
        raise ValueError(f"part on '{part['body']}': unknown kind {part['kind']!r}")
    axis = np.asarray(part["axis"], float) / np.linalg.norm(part["axis"])
    ends = np.array([centre - axis * length / 2.0, centre + axis * length / 2.0])
    return mass, centre, _cylinder(mass, radius, 0.0, length, axis), ends, radius


def _body_inertial(parts: list) -> tuple[float, np.ndarray, np.ndarray, np.ndarray]:
    """Mass [kg], centre (3,) [m], principal inertia (3,) [kg m^2] and the principal axes'
    orientation (4,) (quaternion, body frame) of the parts together (parallel-axis theorem)."""
    mass = sum(p[0] for p in parts)
    com = sum(p[0] * p[1] for p in parts) / mass
    inertia = np.zeros((3, 3))
    for m, c, i, *_ in parts:
        d = c - com
        inertia += i + m * (d @ d * np.eye(3) - np.outer(d, d))
    principal, axes = np.linalg.eigh(inertia)
    axes[:, 0] *= np.sign(np.linalg.det(axes))  # a rotation
    quat = np.zeros(4)
    mujoco.mju_mat2Quat(quat, axes.ravel())
    return mass, com, principal, quat


def _check_hand_mass(hand_mass: float) -> float:
    if isinstance(hand_mass, bool) or not isinstance(hand_mass, (int, float, np.floating)):
        raise ValueError(f"hand_mass must be a number [kg], got {type(hand_mass).__name__}")
    if not (math.isfinite(hand_mass) and hand_mass >= 0.0):
        raise ValueError(f"hand_mass must be a finite number >= 0 [kg], got {hand_mass!r}")
    return float(hand_mass)


def master_spec(hand_mass: float = 0.0, device: dict = DEVICE) -> mujoco.MjSpec:
    """The master device (nq = nv = nu = 6): the slave's kinematics less ``shoulder_yaw``, the
    device's mass, friction, damping, armature and motor torque limits, the handle beyond the
    wrist F/T sensor (site ``ft_sensor``, sensors ``wrist_force``/``wrist_torque``), the grasp
    point (site ``tool``), keyframes ``hanging`` and ``fig4``, and the operator's hand as a
    point mass ``hand_mass`` [kg] at the grasp point if > 0. ValueError for a negative or
    non-finite ``hand_mass``."""
    hand_mass = _check_hand_mass(hand_mass)
    slave = mujoco.MjSpec.from_file(str(ARM_XML))
    slave_model = slave.compile()
    yaw_adr = int(slave_model.joint(LOCKED_JOINT).qposadr[0])
    keys = {}
    for name in KEYS:
        qpos = np.array(slave.key(name).qpos, float)
        if qpos[yaw_adr] != 0.0:
            raise ValueError(f"slave keyframe '{name}' has {LOCKED_JOINT} != 0: not a master pose")
        keys[name] = np.delete(qpos, yaw_adr)
    spec = locked_spec(slave, TOOL_SITE, locked={LOCKED_JOINT: 0.0})
    spec.modelname = "telesar_master"
    spec.delete(spec.text("telesar_redundant_joint"))  # the master has no redundant joint
    m = spec.compile()
    bodies, sites = world_poses(m, find_chain(m, site_id(m, TOOL_SITE), locked={}))
    X_W = {m.body(b).name: bodies[b] for b in range(1, m.nbody)}
    site_W = {m.site(s).name: sites[s][:3, 3] for s in range(m.nsite)}
    # The device's construction replaces the slave's mass and shapes.
    for geom in list(spec.geoms):
        spec.delete(geom)
    parts: dict[str, list] = {name: [] for name in X_W}
    for part in device["parts"]:
        if part["body"] not in parts:
            raise ValueError(f"part on unknown body '{part['body']}'; bodies: {sorted(parts)}")
        parts[part["body"]].append(_part(part, device, X_W, site_W))
    for name, carried in parts.items():
        body = spec.body(name)
        body.explicitinertial = True
        if not carried:  # a bracket welded to the next body, which carries it
            body.mass, body.ipos, body.inertia = 0.0, [0.0, 0.0, 0.0], [0.0, 0.0, 0.0]
            continue
        body.mass, body.ipos, body.inertia, body.iquat = _body_inertial(carried)
        for _, _, _, ends, radius in carried:
            body.add_geom(type=mujoco.mjtGeom.mjGEOM_CYLINDER, fromto=ends.ravel(),
                          size=[radius, 0, 0], density=0.0, contype=0, conaffinity=0, group=2,
                          rgba=[0.25, 0.27, 0.30, 1])  # fmt: skip
    # Drives: each joint's motor, friction and damping.
    joints = {j.name for j in spec.joints}
    if joints != set(device["joints"]):
        raise ValueError(f"device joints {sorted(device['joints'])} != master's {sorted(joints)}")
    peak = peak_torques(device)
    for name, entry in device["joints"].items():
        joint = spec.joint(name)
        joint.armature = armature(entry["motor"], device)
        joint.damping = [entry["damping"], 0.0, 0.0]  # linear viscous [N m s/rad]
        joint.frictionloss = entry["frictionloss"]
    for actuator in spec.actuators:
        actuator.gear = [1.0, 0, 0, 0, 0, 0]  # torque [N m] at the joint
        actuator.ctrllimited = True
        actuator.ctrlrange = [-peak[actuator.target], peak[actuator.target]]
    spec.add_numeric(name=ENCODER_NUMERIC, data=[float(ENCODER_COUNTS_PER_REV)])
    for name, qpos in keys.items():
        spec.add_key(name=name, qpos=qpos)
    if hand_mass > 0.0:
        grip = spec.body(m.body(m.site(TOOL_SITE).bodyid[0]).name)  # the tool site's body
        hand = grip.add_body(name=HAND_BODY, pos=spec.site(TOOL_SITE).pos)
        hand.explicitinertial = True
        hand.mass, hand.ipos, hand.inertia = hand_mass, [0.0, 0.0, 0.0], [0.0, 0.0, 0.0]
    return spec


def controller_arm(device: dict = DEVICE) -> ArmModel:
    """The controller's model of the master: its ArmModel without the operator's hand."""
    return ArmModel.from_mujoco(master_spec(0.0, device).compile(), TOOL_SITE)
