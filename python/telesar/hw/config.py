"""The robot configuration file (TOML): buses, joints, wrist F/T sensor, rates, safety.

Every key is validated at load with an error that names it; unknown keys are refused
with the nearest known one suggested. Example: ``telesar/robots/telesar.toml``
(``ROBOT_TOML``), the bundled arm. Joint limits default to the arm model's and may
only narrow them. Every value is checked against what it becomes on the wire
(telesar.hw.config_wire). Each bus's worst-case load is computed (telesar.hw.bus_load)
and a configuration over ``max_load`` (default 0.8) is refused with what to change.
The [safety] defaults are the C++ core's (``telesar._core.SafetyLimits(arm)``). ``robot``
names the arm model the file drives (:func:`robot_name`, read before the model is built). A
bus speaks ``protocol`` "cia402" (default) or "damiao" (telesar.hw.config_damiao: Damiao MIT
motors, e.g. ``telesar/robots/openarm.toml``); every bus of a robot speaks the same one.
"""

from __future__ import annotations

import argparse
import sys
from dataclasses import dataclass, fields
from pathlib import Path

import telesar._core as _core
from telesar.hw.bus_load import MAX_LOAD, advice, bus_load
from telesar.hw.config_damiao import (
    DAMIAO_BUS_KEYS,
    DAMIAO_JOINT_KEYS,
    DAMIAO_MAX_LOAD,
    DamiaoJointConfig,
    check_ids,
    damiao_bus,
    damiao_joint,
    damiao_load,
    foreign_keys,
)
from telesar.hw.config_safety import SAFETY_KEYS, SafetyConfig, core_limits, parse_safety
from telesar.hw.config_schema import NUMBER, check_keys, get, get_eds, get_ms, get_table
from telesar.hw.config_types import BusConfig, FTConfig, JointConfig
from telesar.hw.config_wire import RATED_TORQUE_MAX, RATED_TORQUE_MIN, check_ft, check_joint
from telesar.model import ArmModel
from telesar.models.robots import ROBOTS

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

ROBOT_TOML = Path(__file__).resolve().parents[1] / "robots" / "telesar.toml"
# The bundled robots' configurations, by name (`--config openarm`).
BUNDLED = {path.stem: path for path in sorted(ROBOT_TOML.parent.glob("*.toml"))}


def config_file(text: str) -> Path:
    """A robot configuration: a bundled robot's name (BUNDLED: openarm, telesar) or a TOML file
    that exists; argparse.ArgumentTypeError otherwise, naming both kinds."""
    if text in BUNDLED:
        return BUNDLED[text]
    path = Path(text)
    if path.is_file():
        return path
    reason = "is a folder" if path.is_dir() else "does not exist"
    raise argparse.ArgumentTypeError(
        f"expected a configuration file or a bundled robot ({', '.join(BUNDLED)}), got {text!r} "
        f"({reason})"
    )


# Defaults of the optional keys.
HEARTBEAT_PERIOD = 0.1  # [s] the drives' heartbeat producer time (0x1017)
HOST_NODE_ID = 127  # the host's node id: its heartbeat is COB-ID 0x700 + id
HOST_HEARTBEAT_PERIOD = 0.01  # [s] the host's heartbeat, sent from the control loop
HOST_HEARTBEAT_TIMEOUT = 0.05  # [s] every drive's heartbeat consumer time (0x1016:01)
RPDO_DEADLINE = 0.01  # [s] RPDO1 event timer (0x1400:05): the drive stops on its own
ZERO_OFFSET = 0.0  # [rad]
BYTE_ORDER = "little"  # of the F/T frames

# Ranges.
CONTROL_RATE_MAX = 10_000.0  # [Hz]
BITRATE_MIN, BITRATE_MAX = 10_000, 1_000_000  # [bit/s] classical CAN
HOST_TIMEOUT_FACTOR = 2.0  # host_heartbeat_timeout >= this x host_heartbeat_period
RPDO_DEADLINE_PERIODS = 2.0  # rpdo_deadline >= this many control periods
TOLERANCE = 1e-9  # relative, on comparisons of periods
VELOCITY_UNITS = ("rpm", "rev/s", "increments/s", "rad/s")  # of 0x606C without 0x60A9
SI_UNIT_VELOCITY = 0x60A9  # the drive's own statement of the unit of 0x606C


@dataclass(frozen=True)
class RobotConfig:
    control_rate: float  # [Hz]
    heartbeat_period: float  # [s] drives' heartbeat producer time (0x1017)
    buses: dict[str, BusConfig]
    joints: list[JointConfig] | list[DamiaoJointConfig]
    ft_sensor: FTConfig | None
    host_node_id: int  # the host's heartbeat is COB-ID 0x700 + host_node_id
    host_heartbeat_period: float  # [s]
    host_heartbeat_timeout: float  # [s] drives' heartbeat consumer time (0x1016:01)
    rpdo_deadline: float  # [s] RPDO1 event timer (0x1400:05)
    safety: SafetyConfig
    path: Path  # of the TOML file
    robot: str = "telesar"  # the arm model (telesar.models.robots.robot)

    @property
    def protocol(self) -> str:
        """What every bus speaks: "cia402" or "damiao"."""
        return next(iter(self.buses.values())).protocol

    def ticks(self, seconds: float) -> int:
        """Control ticks in ``seconds`` [s] at control_rate: at least 1."""
        return max(1, int(round(seconds * self.control_rate)))

    def safety_limits(self, arm: ArmModel) -> _core.SafetyLimits:
        """The core's limits for ``arm``: its defaults, the joints' position and velocity
        limits (q_min, q_max [rad], qd_max [rad/s]) and the [safety] values."""
        if list(arm.joint_names) != [j.name for j in self.joints]:
            raise ValueError(f"arm joints {arm.joint_names} are not the configuration's")
        return core_limits(
            self.safety,
            arm,
            q_min=[j.lower for j in self.joints],
            q_max=[j.upper for j in self.joints],
            qd_max=[j.velocity_limit for j in self.joints],
        )


TOP_KEYS = (
    "control_rate", "heartbeat_period", "host_node_id", "host_heartbeat_period",
    "host_heartbeat_timeout", "rpdo_deadline", "buses", "joints", "ft_sensor", "safety", "robot",
)  # fmt: skip
BUS_KEYS = ("interface", "channel", "bitrate", "max_load", "protocol", *DAMIAO_BUS_KEYS)
PROTOCOLS = ("cia402", "damiao")
JOINT_KEYS = tuple(f.name for f in fields(JointConfig))
FT_KEYS = tuple(f.name for f in fields(FTConfig))


def _bus(name: str, t: dict) -> dict:
    where = f"buses.{name}"
    check_keys(t, BUS_KEYS, where)
    protocol = get(t, "protocol", where, str, lambda v: v in PROTOCOLS, "cia402",
                   what=f"one of {list(PROTOCOLS)}")  # fmt: skip
    if protocol == "cia402" and (key := next((k for k in DAMIAO_BUS_KEYS if k in t), None)):
        raise ValueError(f"{where}.{key}: CAN FD is for protocol = 'damiao' buses (the CiA 402 "
                         "host speaks classical CAN)")  # fmt: skip
    bus = {
        "name": name,
        "interface": get(t, "interface", where, str, what="a python-can interface name"),
        "channel": str(get(t, "channel", where, (str, int), what="a channel")),
        "bitrate": get(t, "bitrate", where, int, lambda v: BITRATE_MIN <= v <= BITRATE_MAX,
                       what=f"an integer bit rate in [{BITRATE_MIN}, {BITRATE_MAX}]"),
        "max_load": get(t, "max_load", where, NUMBER, lambda v: 0 < v <= 1,
                        DAMIAO_MAX_LOAD if protocol == "damiao" else MAX_LOAD,
                        what="a fraction in (0, 1]"),
        "protocol": protocol,
    }  # fmt: skip
    return bus | (damiao_bus(t, where) if protocol == "damiao" else {})


def _joint(t: dict, i: int, where: str, buses: dict, arm: ArmModel, folder: Path) -> JointConfig:
    lo, hi = arm.lower_limits[i], arm.upper_limits[i]
    lower = get(
        t,
        "lower",
        where,
        NUMBER,
        lambda v: lo <= v < hi,
        float(lo),
        what=f"within the model's range [{lo:.4f}, {hi:.4f}] rad",
    )
    upper = get(
        t,
        "upper",
        where,
        NUMBER,
        lambda v: lower < v <= hi,
        float(hi),
        what=f"above lower and within the model's range [{lo:.4f}, {hi:.4f}] rad",
    )
    eds, objects = get_eds(t, where, folder)
    joint = JointConfig(
        name=t["name"],
        bus=get(t, "bus", where, str, lambda v: v in buses, what=f"one of {list(buses)}"),
        node_id=get(t, "node_id", where, int, lambda v: 1 <= v <= 127,
                    what="an integer in [1, 127]"),
        gear_ratio=float(get(t, "gear_ratio", where, NUMBER, lambda v: v > 0, what="> 0")),
        encoder_counts_per_rev=get(t, "encoder_counts_per_rev", where, int, lambda v: v > 0,
                                   what="an integer > 0"),
        rated_torque=float(get(
            t, "rated_torque", where, NUMBER,
            lambda v: RATED_TORQUE_MIN <= v <= RATED_TORQUE_MAX,
            what=f"in [{RATED_TORQUE_MIN:g}, {RATED_TORQUE_MAX:.3f}] N m "
            "(0x6076 is a u32 in mN m)",
        )),
        direction=get(t, "direction", where, int, lambda v: v in (-1, 1), what="+1 or -1"),
        zero_offset=float(get(t, "zero_offset", where, NUMBER, default=ZERO_OFFSET,
                              what="a number")),
        lower=float(lower), upper=float(upper),
        velocity_limit=float(get(t, "velocity_limit", where, NUMBER, lambda v: v > 0,
                                 what="> 0 rad/s")),
        eds=eds,
        velocity_unit=get(t, "velocity_unit", where, str, lambda v: v in VELOCITY_UNITS,
                          what=f"one of {list(VELOCITY_UNITS)}") if "velocity_unit" in t else None,
    )  # fmt: skip
    # Without velocity_unit the drive's 0x60A9 is read: its EDS must have one.
    if eds is not None and joint.velocity_unit is None and SI_UNIT_VELOCITY not in objects:
        raise ValueError(
            f"{where}.velocity_unit: missing: {eds.name} has no 0x60A9 (SI unit velocity), "
            f"so the unit of 0x606C must be given: one of {list(VELOCITY_UNITS)}"
        )
    check_joint(joint, where, float(arm.torque_limits[i]))
    return joint


def read_toml(path: Path | str) -> dict:
    """The TOML document at ``path``; ValueError naming the file if it cannot be read."""
    try:
        with open(path, "rb") as f:
            return tomllib.load(f)
    except (OSError, tomllib.TOMLDecodeError) as error:
        raise ValueError(f"cannot read robot configuration '{path}': {error}") from error


def robot_name(path: Path | str) -> str:
    """The ``robot`` key of a configuration (default "telesar"): which arm model to build for
    :func:`load_config` (``telesar.models.robots.robot(name)``)."""
    doc = read_toml(path)
    return get(doc, "robot", "config", str, lambda v: v in ROBOTS, "telesar",
               what=f"one of {list(ROBOTS)}")  # fmt: skip


def _one_table_per_channel(bus_fields: dict[str, dict]) -> None:
    """One [buses.*] table per physical channel (interface, channel): the node and CAN id checks
    and the bus load are per table, so two tables on one wire would escape them."""
    seen: dict[tuple[str, str], str] = {}
    for name, b in bus_fields.items():
        wire = (b["interface"], b["channel"])
        if wire in seen:
            raise ValueError(
                f"buses.{name}: channel {b['channel']!r} ({b['interface']}) is buses."
                f"{seen[wire]}'s too: one table per channel (its joints under one [buses.*], "
                "where their ids and the bus load are checked together)"
            )
        seen[wire] = name


def load_config(path: Path | str, arm: ArmModel) -> RobotConfig:
    """Reads and validates a robot configuration for ``arm`` (its joints, in order)."""
    doc = read_toml(path)
    robot = robot_name(path)
    path = Path(path).resolve()
    check_keys(doc, TOP_KEYS, "config")
    rate = float(
        get(
            doc,
            "control_rate",
            "config",
            NUMBER,
            lambda v: 0 < v <= CONTROL_RATE_MAX,
            what=f"a rate in (0, {CONTROL_RATE_MAX:g}] Hz",
        )
    )
    heartbeat = get_ms(doc, "heartbeat_period", "config", HEARTBEAT_PERIOD, "0x1017")
    host_node_id = get(
        doc,
        "host_node_id",
        "config",
        int,
        lambda v: 1 <= v <= 127,
        HOST_NODE_ID,
        what="an integer in [1, 127]",
    )
    # The host's heartbeat, sent from the control loop and watched by every drive.
    host_period = get_ms(
        doc, "host_heartbeat_period", "config", HOST_HEARTBEAT_PERIOD, "the host's 0x1017"
    )
    if host_period * rate < 1 - TOLERANCE:
        raise ValueError(
            f"config.host_heartbeat_period: must be at least one control period "
            f"({1 / rate:g} s at {rate:g} Hz), got {host_period:g}"
        )
    host_timeout = get_ms(
        doc, "host_heartbeat_timeout", "config", HOST_HEARTBEAT_TIMEOUT, "0x1016:01"
    )
    if host_timeout < HOST_TIMEOUT_FACTOR * host_period * (1 - TOLERANCE):
        raise ValueError(
            f"config.host_heartbeat_timeout: must be at least {HOST_TIMEOUT_FACTOR:g} x "
            f"host_heartbeat_period ({HOST_TIMEOUT_FACTOR * host_period:g} s), got {host_timeout:g}"
        )
    rpdo_deadline = get_ms(doc, "rpdo_deadline", "config", RPDO_DEADLINE, "0x1400:05")
    if rpdo_deadline * rate < RPDO_DEADLINE_PERIODS * (1 - TOLERANCE):
        raise ValueError(
            f"config.rpdo_deadline: must be at least {RPDO_DEADLINE_PERIODS:g} control periods "
            f"({RPDO_DEADLINE_PERIODS / rate:g} s at {rate:g} Hz), got {rpdo_deadline:g}"
        )

    buses = get(doc, "buses", "config", dict, lambda v: len(v) > 0, what="a table of buses")
    bus_fields = {
        name: _bus(name, get(buses, name, "buses", dict, what="a table")) for name in buses
    }
    _one_table_per_channel(bus_fields)
    if len({b["protocol"] for b in bus_fields.values()}) > 1:
        raise ValueError("buses: every bus of a robot must speak the same protocol (a host "
                         "drives either CiA 402 drives or Damiao motors)")  # fmt: skip
    joints_doc = get(doc, "joints", "config", list, lambda v: all(isinstance(t, dict) for t in v),
                     what="an array of [[joints]] tables")  # fmt: skip
    if [j.get("name") for j in joints_doc] != arm.joint_names:
        raise ValueError(f"joints: names must be the arm's joints in order: {arm.joint_names}")
    joints, nodes = [], {}
    for i, t in enumerate(joints_doc):
        where = f"joints[{i}] ({t['name']})"
        bus = get(t, "bus", where, str, lambda v: v in buses, what=f"one of {list(buses)}")
        protocol = bus_fields[bus]["protocol"]
        foreign_keys(t, protocol, bus, where, JOINT_KEYS)
        if protocol == "damiao":
            check_keys(t, DAMIAO_JOINT_KEYS, where)
            joints.append(damiao_joint(t, i, where, bus, arm, rate))
            continue
        check_keys(t, JOINT_KEYS, where)
        joint = _joint(t, i, where, buses, arm, path.parent)
        if (joint.bus, joint.node_id) in nodes:
            raise ValueError(
                f"{where}.node_id: node {joint.node_id} is used twice on bus '{joint.bus}'"
            )
        nodes[joint.bus, joint.node_id] = joint.name
        joints.append(joint)
    check_ids([j for j in joints if isinstance(j, DamiaoJointConfig)])
    # The host's heartbeat id must not be a drive's on any bus.
    for (bus, node), name in nodes.items():
        if node == host_node_id:
            raise ValueError(
                f"config.host_node_id: {host_node_id} is the node id of joint "
                f"'{name}' on bus '{bus}'; the host needs its own"
            )
    safety = parse_safety(get_table(doc, "safety", "config", SAFETY_KEYS) or {}, arm)

    ft = None
    if (t := get_table(doc, "ft_sensor", "config", FT_KEYS)) is not None:
        where = "ft_sensor"
        can_id = lambda v: 0 < v < 0x800  # noqa: E731
        cia402 = [n for n in buses if bus_fields[n]["protocol"] == "cia402"]
        ft = FTConfig(
            bus=get(t, "bus", where, str, lambda v: v in cia402, what=f"a CiA 402 bus {cia402}"),
            force_id=get(t, "force_id", where, int, can_id, what="an 11-bit CAN id"),
            torque_id=get(t, "torque_id", where, int, can_id, what="an 11-bit CAN id"),
            force_scale=float(get(t, "force_scale", where, NUMBER, lambda v: v > 0, what="> 0")),
            torque_scale=float(get(t, "torque_scale", where, NUMBER, lambda v: v > 0,
                                   what="> 0")),
            byte_order=get(t, "byte_order", where, str, lambda v: v in ("little", "big"),
                           BYTE_ORDER, what="'little' or 'big'"),
        )  # fmt: skip
        drives = [(node, name) for (bus, node), name in nodes.items() if bus == ft.bus]
        check_ft(ft, drives, host_node_id, safety)

    # Each bus's worst-case load against its bound.
    out = {}
    periods = {"heartbeat_period": heartbeat, "host_heartbeat_period": host_period}
    for name, b in bus_fields.items():
        n = sum(j.bus == name for j in joints)
        if b["protocol"] == "damiao":
            out[name] = BusConfig(load=damiao_load(name, n, rate, b), **b)
            continue
        has_ft = ft is not None and ft.bus == name
        load = bus_load(n, has_ft, rate, b["bitrate"], **periods)
        if load > b["max_load"]:
            raise ValueError(
                f"buses.{name}: worst-case load {load:.0%} exceeds max_load {b['max_load']:.0%} "
                f"({n} drive(s){' + F/T' if has_ft else ''} at {rate:g} Hz, {b['bitrate']} bit/s): "
                + advice(n, has_ft, rate, b["bitrate"], b["max_load"], **periods)
            )
        out[name] = BusConfig(load=load, **b)
    config = RobotConfig(
        control_rate=rate, heartbeat_period=heartbeat, buses=out, joints=joints, ft_sensor=ft,
        host_node_id=host_node_id, host_heartbeat_period=host_period,
        host_heartbeat_timeout=host_timeout, rpdo_deadline=rpdo_deadline, safety=safety,
        path=path, robot=robot,
    )  # fmt: skip
    # The core's own validation of the limits, at this control period.
    try:
        _core.SafetySupervisor(arm, 1.0 / rate, config.safety_limits(arm))
    except ValueError as error:
        raise ValueError(f"safety: the core refuses the limits: {error}") from error
    return config
