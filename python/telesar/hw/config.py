"""The robot configuration file (TOML): buses, joints, wrist F/T sensor, control rate.

Every key is validated at load with an error that names it. Example:
``telesar/robots/telesar.toml`` (``ROBOT_TOML``), the bundled arm. Joint limits
default to the arm model's and may only narrow them. Each bus's worst-case load is
computed (telesar.hw.bus_load) and a configuration over ``max_load`` (default 0.8)
is refused with what to change.
"""

from __future__ import annotations

import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from telesar.hw.bus_load import MAX_LOAD, advice, bus_load
from telesar.model import ArmModel

ROBOT_TOML = Path(__file__).resolve().parents[1] / "robots" / "telesar.toml"

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib


@dataclass(frozen=True)
class BusConfig:
    name: str
    interface: str  # python-can interface ("socketcan", "pcan", "virtual", ...)
    channel: str
    bitrate: int  # [bit/s]
    max_load: float
    load: float  # worst-case fraction, computed


@dataclass(frozen=True)
class JointConfig:
    name: str
    node_id: int  # CANopen node 1..127
    bus: str
    gear_ratio: float  # motor turns per joint turn
    encoder_counts_per_rev: int  # of the motor
    rated_torque: float  # [N m] motor rated torque (0x6076); target torque in per mille of it
    direction: int  # +1 or -1: joint sense against the motor's
    zero_offset: float  # [rad] joint angle at encoder count 0
    lower: float  # [rad]
    upper: float  # [rad]
    velocity_limit: float  # [rad/s]


@dataclass(frozen=True)
class FTConfig:
    bus: str
    force_id: int  # CAN id of the force frame (3 x int16, fx fy fz)
    torque_id: int  # CAN id of the torque frame (3 x int16, tx ty tz)
    force_scale: float  # [N per count]
    torque_scale: float  # [N m per count]
    byte_order: str  # "little" or "big"


@dataclass(frozen=True)
class RobotConfig:
    control_rate: float  # [Hz]
    heartbeat_period: float  # [s] drives' heartbeat producer time
    buses: dict[str, BusConfig]
    joints: list[JointConfig]
    ft_sensor: FTConfig | None


def _get(table: dict, key: str, where: str, kind, check=None, default=None, what: str = ""):
    if key not in table:
        if default is not None:
            return default
        raise ValueError(f"{where}.{key}: missing")
    value = table[key]
    ok = isinstance(value, kind) and not (
        kind in (int, float, (int, float)) and isinstance(value, bool)
    )
    if ok and isinstance(value, (int, float)) and not isinstance(value, bool):
        ok = bool(np.isfinite(value))
    if not ok or (check is not None and not check(value)):
        raise ValueError(f"{where}.{key}: must be {what or kind}, got {value!r}")
    return value


def _bus(name: str, t: dict) -> dict:
    where = f"buses.{name}"
    return {
        "name": name,
        "interface": _get(t, "interface", where, str, what="a python-can interface name"),
        "channel": str(_get(t, "channel", where, (str, int), what="a channel")),
        "bitrate": _get(
            t,
            "bitrate",
            where,
            int,
            lambda v: 10_000 <= v <= 1_000_000,
            what="an integer bit rate in [10000, 1000000]",
        ),
        "max_load": _get(
            t,
            "max_load",
            where,
            (int, float),
            lambda v: 0 < v <= 1,
            MAX_LOAD,
            what="a fraction in (0, 1]",
        ),
    }


def load_config(path: Path | str, arm: ArmModel) -> RobotConfig:
    """Reads and validates a robot configuration for ``arm`` (its joints, in order)."""
    try:
        with open(path, "rb") as f:
            doc = tomllib.load(f)
    except (OSError, tomllib.TOMLDecodeError) as error:
        raise ValueError(f"cannot read robot configuration '{path}': {error}") from error
    rate = _get(
        doc,
        "control_rate",
        "config",
        (int, float),
        lambda v: 0 < v <= 10_000,
        what="a rate in (0, 10000] Hz",
    )
    heartbeat = _get(
        doc, "heartbeat_period", "config", (int, float), lambda v: v > 0, 0.1, what="a period > 0 s"
    )
    buses = _get(doc, "buses", "config", dict, lambda v: len(v) > 0, what="a table of buses")
    bus_fields = {name: _bus(name, t if isinstance(t, dict) else {}) for name, t in buses.items()}

    joints_doc = _get(doc, "joints", "config", list, what="an array of [[joints]] tables")
    if [j.get("name") for j in joints_doc] != arm.joint_names:
        raise ValueError(f"joints: names must be the arm's joints in order: {arm.joint_names}")
    joints, nodes = [], set()
    for i, t in enumerate(joints_doc):
        where = f"joints[{i}] ({t['name']})"
        node = (
            _get(t, "bus", where, str, lambda v: v in buses, what=f"one of {list(buses)}"),
            _get(t, "node_id", where, int, lambda v: 1 <= v <= 127, what="an integer in [1, 127]"),
        )
        if node in nodes:
            raise ValueError(f"{where}.node_id: node {node[1]} is used twice on bus '{node[0]}'")
        nodes.add(node)
        lo, hi = arm.lower_limits[i], arm.upper_limits[i]
        lower = _get(
            t,
            "lower",
            where,
            (int, float),
            lambda v, lo=lo, hi=hi: lo <= v < hi,
            float(lo),
            what=f"within the model's range [{lo:.4f}, {hi:.4f}] rad",
        )
        upper = _get(
            t,
            "upper",
            where,
            (int, float),
            lambda v, lower=lower, hi=hi: lower < v <= hi,
            float(hi),
            what=f"above lower and within the model's range [{lo:.4f}, {hi:.4f}] rad",
        )
        joints.append(JointConfig(
            name=t["name"], bus=node[0], node_id=node[1],
            gear_ratio=_get(t, "gear_ratio", where, (int, float), lambda v: v > 0, what="> 0"),
            encoder_counts_per_rev=_get(t, "encoder_counts_per_rev", where, int, lambda v: v > 0,
                                        what="an integer > 0"),
            rated_torque=_get(t, "rated_torque", where, (int, float), lambda v: v > 0,
                              what="> 0 N m"),
            direction=_get(t, "direction", where, int, lambda v: v in (-1, 1), what="+1 or -1"),
            zero_offset=_get(t, "zero_offset", where, (int, float), default=0.0, what="a number"),
            lower=float(lower), upper=float(upper),
            velocity_limit=_get(t, "velocity_limit", where, (int, float), lambda v: v > 0,
                                what="> 0 rad/s"),
        ))  # fmt: off

    ft = None
    if "ft_sensor" in doc:
        t, where = doc["ft_sensor"], "ft_sensor"
        can_id = lambda v: 0 < v < 0x800  # noqa: E731
        ft = FTConfig(
            bus=_get(t, "bus", where, str, lambda v: v in buses, what=f"one of {list(buses)}"),
            force_id=_get(t, "force_id", where, int, can_id, what="an 11-bit CAN id"),
            torque_id=_get(t, "torque_id", where, int, can_id, what="an 11-bit CAN id"),
            force_scale=_get(t, "force_scale", where, (int, float), lambda v: v > 0, what="> 0"),
            torque_scale=_get(t, "torque_scale", where, (int, float), lambda v: v > 0, what="> 0"),
            byte_order=_get(
                t,
                "byte_order",
                where,
                str,
                lambda v: v in ("little", "big"),
                "little",
                what="'little' or 'big'",
            ),
        )

    # Each bus's worst-case load against its bound.
    out = {}
    for name, b in bus_fields.items():
        n = sum(j.bus == name for j in joints)
        has_ft = ft is not None and ft.bus == name
        load = bus_load(n, has_ft, rate, b["bitrate"], heartbeat)
        if load > b["max_load"]:
            raise ValueError(
                f"buses.{name}: worst-case load {load:.0%} exceeds max_load {b['max_load']:.0%} "
                f"({n} drive(s){' + F/T' if has_ft else ''} at {rate:g} Hz, {b['bitrate']} bit/s): "
                + advice(n, has_ft, rate, b["bitrate"], b["max_load"])
            )
        out[name] = BusConfig(load=load, **b)
    return RobotConfig(float(rate), float(heartbeat), out, joints, ft)
