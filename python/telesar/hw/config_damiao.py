"""The Damiao buses and joints of a robot TOML (telesar.hw.config): MIT-mode motors, pure torque.

A bus with ``protocol = "damiao"`` carries Damiao motors (:mod:`telesar.hw.damiao`), classical
CAN or CAN FD (``fd = true``, ``data_bitrate``), at a rate the motors have a CAN_BR code for.
Each of its joints names its ``motor`` (a catalogue model), the motor's ``can_id`` (ESC_ID) and
``master_id`` (MST_ID, where its answers come), ``direction`` and ``zero_offset`` (joint angle
= direction x motor position + zero_offset), the position and velocity limits and the motor's
communication-loss ``timeout`` [s] (register TIMEOUT: the watchdog that zeroes its torque when
the host falls silent). Refused with what to change: an unknown motor, ids that collide, a
model torque limit beyond the motor's T_MAX (the MIT frame cannot carry it), limits beyond what
the feedback can report, a bus over its load bound, a CiA 402 key on a Damiao joint.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import telesar.hw.damiao as dm
from telesar.hw.config_schema import NUMBER, get
from telesar.model import ArmModel

DAMIAO_MAX_LOAD = 1.0  # default bound: one command and its answer per motor and cycle must fit
TIMEOUT_PERIODS = 2.0  # the motor's timeout is at least this many control periods
# [s] and at most this: once the host falls silent, each motor keeps applying its last torque
# until the timeout, on an arm without brakes (tau / I x T^2 / 2 of a joint's travel: 20 N m
# on 0.5 kg m^2 for 20 ms turns it 8 mrad, for 1 s 20 rad).
TIMEOUT_MAX = 0.02
CAN_ID_MAX = 0xFF  # the motor takes every id whose low byte is its ESC_ID [FW]
MASTER_ID_MAX = 0x7FE  # 0x7FF is the register id
FD_BITRATE = 1_000_000  # [bit/s] the arbitration rate of a CAN FD bus (OpenArm's 1/5 Mbit/s)
TICK_TOLERANCE = 1e-6  # [ticks] a timeout within this of a whole number of 50 us ticks is one
DAMIAO_BUS_KEYS = ("fd", "data_bitrate")
DAMIAO_ONLY_KEYS = ("motor", "can_id", "master_id", "timeout")


@dataclass(frozen=True)
class DamiaoJointConfig:
    name: str
    bus: str
    motor: str  # catalogue model, e.g. "DM-J4340-2EC"
    can_id: int  # the motor's ESC_ID: where its commands go
    master_id: int  # the motor's MST_ID: where its feedback and register replies come
    direction: int  # +1 or -1: joint sense against the motor's
    zero_offset: float  # [rad] joint angle at motor position 0
    lower: float  # [rad]
    upper: float  # [rad]
    velocity_limit: float  # [rad/s]
    timeout: float  # [s] the motor's communication-loss timeout (register TIMEOUT)

    @property
    def limits(self) -> dm.MotorLimits:
        """The motor's factory MIT ranges (what its PMAX/VMAX/TMAX registers must read)."""
        return dm.limits_for(self.motor)


DAMIAO_JOINT_KEYS = tuple(DamiaoJointConfig.__dataclass_fields__)


def damiao_bus(t: dict, where: str) -> dict:
    """The Damiao part of a bus table: fd, data_bitrate, and the bit rates checked against the
    motors' CAN_BR codes."""
    fd = get(t, "fd", where, bool, default=False, what="true or false")
    if fd:
        data = get(t, "data_bitrate", where, int, lambda v: v in dm.CAN_BR_FD,
                   what=f"a Damiao CAN FD data rate {sorted(dm.CAN_BR_FD)} bit/s")  # fmt: skip
        if t["bitrate"] != FD_BITRATE:
            raise ValueError(
                f"{where}.bitrate: a CAN FD bus of Damiao motors arbitrates at {FD_BITRATE} "
                f"bit/s (CAN_BR codes name the data rate), got {t['bitrate']}"
            )
        return {"fd": True, "data_bitrate": data}
    if "data_bitrate" in t:
        raise ValueError(f"{where}.data_bitrate: only for a CAN FD bus (fd = true)")
    if t["bitrate"] not in dm.CAN_BR_CLASSIC:
        raise ValueError(
            f"{where}.bitrate: a Damiao motor runs classical CAN at one of "
            f"{sorted(dm.CAN_BR_CLASSIC)} bit/s, got {t['bitrate']}"
        )
    return {"fd": False, "data_bitrate": None}


def foreign_keys(t: dict, protocol: str, bus: str, where: str, cia402_keys: tuple) -> None:
    """Refuses a CiA 402 key on a Damiao joint and a Damiao key on a CiA 402 joint."""
    own, other = (DAMIAO_JOINT_KEYS, "cia402") if protocol == "damiao" else (cia402_keys, "damiao")
    foreign = DAMIAO_ONLY_KEYS if protocol == "cia402" else set(cia402_keys) - set(own)
    for key in t:
        if key in foreign:
            raise ValueError(
                f"{where}.{key}: a {other} key, and bus '{bus}' is protocol = '{protocol}': its "
                f"joints take {', '.join(own)}"
            )


def damiao_joint(t: dict, i: int, where: str, bus: str, arm: ArmModel, rate: float):
    """One Damiao joint, validated against the model (limits, torque) and the motor's ranges."""
    lo, hi = float(arm.lower_limits[i]), float(arm.upper_limits[i])
    motor = get(t, "motor", where, str, lambda v: v in dm.CATALOGUE,
                what=f"one of {sorted(dm.CATALOGUE)}")  # fmt: skip
    L = dm.limits_for(motor)
    # The torque the controller may ask for must fit the MIT frame's +-T_MAX.
    tau_max = float(arm.torque_limits[i])
    if tau_max > L.t_max:
        raise ValueError(
            f"{where}.motor: the model's torque limit of {tau_max:g} N m exceeds the {motor}'s "
            f"T_MAX {L.t_max:g} N m (the MIT frame's range): name the motor the joint has, or "
            "narrow the model's torque limit"
        )
    span = f"the model's range [{lo:.4f}, {hi:.4f}] rad"
    lower = get(t, "lower", where, NUMBER, lambda v: lo <= v < hi, lo, what=f"within {span}")
    upper = get(t, "upper", where, NUMBER, lambda v: lower < v <= hi, hi,
                what=f"above lower and within {span}")  # fmt: skip
    timeout = float(get(t, "timeout", where, NUMBER, lambda v: v > 0, what="> 0 s"))
    joint = DamiaoJointConfig(
        name=t["name"], bus=bus, motor=motor,
        can_id=get(t, "can_id", where, int, lambda v: 1 <= v <= CAN_ID_MAX,
                   what=f"an integer in [0x01, {CAN_ID_MAX:#04x}] (the motor's ESC_ID)"),
        master_id=get(t, "master_id", where, int, lambda v: 0 <= v <= MASTER_ID_MAX,
                      what=f"an integer in [0x000, {MASTER_ID_MAX:#05x}] (the motor's MST_ID)"),
        direction=get(t, "direction", where, int, lambda v: v in (-1, 1), what="+1 or -1"),
        zero_offset=float(get(t, "zero_offset", where, NUMBER, default=0.0, what="a number")),
        lower=float(lower), upper=float(upper),
        velocity_limit=float(get(t, "velocity_limit", where, NUMBER, lambda v: 0 < v <= L.v_max,
                                 what=f"in (0, {L.v_max:g}] rad/s (the {motor}'s V_MAX)")),
        timeout=timeout,
    )  # fmt: skip
    # The feedback reports +-P_MAX about the motor's zero: beyond it the position wraps.
    reach = max(abs(joint.lower - joint.zero_offset), abs(joint.upper - joint.zero_offset))
    if reach >= L.p_max:
        raise ValueError(
            f"{where}.zero_offset: the limits reach {reach:.3f} rad from the motor's zero, "
            f"beyond the feedback's +-{L.p_max:g} rad (P_MAX)"
        )
    # The watchdog: at least two control periods, at most TIMEOUT_MAX, a whole number of ticks.
    if timeout > TIMEOUT_MAX:
        raise ValueError(
            f"{where}.timeout: must be at most {TIMEOUT_MAX:g} s (a silent host leaves each "
            f"motor's last torque on the arm that long), got {timeout:g}"
        )
    ticks = timeout / dm.TIMEOUT_TICK
    if timeout * rate < TIMEOUT_PERIODS * (1 - 1e-9) or abs(ticks - round(ticks)) > TICK_TOLERANCE:
        raise ValueError(
            f"{where}.timeout: must be at least {TIMEOUT_PERIODS:g} control periods "
            f"({TIMEOUT_PERIODS / rate:g} s at {rate:g} Hz) and a whole number of "
            f"{dm.TIMEOUT_TICK * 1e6:g} us ticks (register TIMEOUT), got {timeout:g}"
        )
    dm.timeout_ticks(timeout)  # within the register's range
    return joint


def check_ids(joints: list[DamiaoJointConfig]) -> None:
    """Refuses colliding ids on a bus: two motors with one CAN id or one master id, or a master
    id whose low byte is a motor's CAN id (that motor would take the answers as commands)."""
    for bus in {j.bus for j in joints}:
        here = [j for j in joints if j.bus == bus]
        can_ids: dict[int, str] = {}
        for j in here:
            if j.can_id in can_ids:
                raise ValueError(
                    f"joint {j.name}: can_id {j.can_id:#04x} is also joint "
                    f"{can_ids[j.can_id]}'s on {bus}"
                )
            can_ids[j.can_id] = j.name
        masters: dict[int, str] = {}
        for j in here:
            if j.master_id in masters:
                raise ValueError(
                    f"joint {j.name}: master_id {j.master_id:#05x} is also joint "
                    f"{masters[j.master_id]}'s on {bus}: the host tells the motors apart by it"
                )
            masters[j.master_id] = j.name
            if j.master_id & 0xFF in can_ids:
                raise ValueError(
                    f"joint {j.name}: master_id {j.master_id:#05x} ends in can_id "
                    f"{j.master_id & 0xFF:#04x} of joint {can_ids[j.master_id & 0xFF]} on {bus}: "
                    "that motor would take this one's answers as its commands"
                )


def damiao_load(name: str, n: int, rate: float, bus: dict) -> float:
    """The worst-case load of n motors on a Damiao bus; ValueError naming what to change when
    it exceeds the bus's max_load."""
    load = dm.mit_bus_load(n, rate, bus["bitrate"], bus["data_bitrate"])
    if load <= bus["max_load"]:
        return load
    fits = math.floor(
        bus["max_load"] / dm.mit_bus_load(1, rate, bus["bitrate"], bus["data_bitrate"])
    )
    kind = f"CAN FD {bus['bitrate']}/{bus['data_bitrate']}" if bus["fd"] else f"{bus['bitrate']}"
    fd = "" if bus["fd"] else ", or CAN FD (fd = true, data_bitrate = 5000000)"
    raise ValueError(
        f"buses.{name}: worst-case load {load:.0%} exceeds max_load {bus['max_load']:.0%} ({n} "
        f"Damiao motor(s) at {rate:g} Hz, {kind} bit/s): at most {fits} motor(s) fit this bus; "
        f"split them over more buses, lower control_rate to "
        f"{rate * bus['max_load'] / load:.0f} Hz{fd}"
    )
