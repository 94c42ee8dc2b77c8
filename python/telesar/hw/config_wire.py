"""Checks that configured values fit what they become on the CAN wire (telesar.hw.config).

Drives: target torque 0x6071 is an int16 in per mille of gear x rated torque (0x6076,
u32 in mN m); position 0x6064 and velocity 0x606C are int32 in encoder counts and
counts/s. The F/T sensor reports int16 counts per axis. CAN ids in use on a bus: the
CiA 301 pre-defined connection set of every drive node on it, plus NMT, SYNC, TIME,
LSS and the host's own heartbeat.
"""

from __future__ import annotations

import math

from telesar.hw.config_safety import SafetyConfig
from telesar.hw.config_types import FTConfig, JointConfig

INT16_MAX = 0x7FFF  # largest int16 count (0x6071 per mille, F/T counts)
INT32_MAX = 0x7FFF_FFFF  # largest int32 count (0x6064 [counts], 0x606C [counts/s])
U32_MAX = 0xFFFF_FFFF  # largest u32 (0x6076 [mN m])
PER_MILLE = 1000.0  # 0x6071 units per 0x6076
MNM_PER_NM = 1000.0  # [mN m / N m]
RATED_TORQUE_MIN = 1 / MNM_PER_NM  # [N m] 1 mN m, the smallest non-zero 0x6076
RATED_TORQUE_MAX = U32_MAX / MNM_PER_NM  # [N m]

# CiA 301 ids that are not per node (the complete pre-defined connection set, as a
# collision table: telesar.hw.cia402 holds only the ids the host uses).
SHARED_IDS = {
    0x000: "NMT",
    0x080: "SYNC",
    0x100: "TIME",
    0x7E4: "LSS (slave to master)",
    0x7E5: "LSS (master to slave)",
}
HEARTBEAT_BASE = 0x700  # heartbeat COB-ID = 0x700 + node id (the host's too)
# CiA 301 pre-defined connection set: COB-ID = base + node id.
NODE_IDS = (
    (0x080, "EMCY"),
    (0x180, "TPDO1"),
    (0x200, "RPDO1"),
    (0x280, "TPDO2"),
    (0x300, "RPDO2"),
    (0x380, "TPDO3"),
    (0x400, "RPDO3"),
    (0x480, "TPDO4"),
    (0x500, "RPDO4"),
    (0x580, "SDO (drive to host)"),
    (0x600, "SDO (host to drive)"),
    (HEARTBEAT_BASE, "heartbeat"),
)


def counts_per_rad(joint: JointConfig) -> float:
    """Motor encoder counts per joint radian [counts/rad]."""
    return joint.gear_ratio * joint.encoder_counts_per_rev / (2 * math.pi)


def check_joint(joint: JointConfig, where: str, tau_max: float) -> None:
    """Raises ValueError unless the joint's torque, position and velocity fit the drive's
    objects; ``tau_max`` [N m] is the model's torque limit of the joint."""
    # Target torque 0x6071: int16 per mille of gear_ratio x rated_torque.
    unit = joint.gear_ratio * joint.rated_torque / PER_MILLE  # [N m per per-mille count]
    if not math.isfinite(tau_max):
        raise ValueError(
            f"{where}: the model gives no finite torque limit; the per-mille target torque "
            "0x6071 (int16) needs one"
        )
    if tau_max / unit > INT16_MAX:
        rated = math.ceil(tau_max / (INT16_MAX * joint.gear_ratio) * 1e6) / 1e3
        gear = tau_max / (INT16_MAX * joint.rated_torque / PER_MILLE)
        raise ValueError(
            f"{where}.rated_torque: the model's torque limit {tau_max:g} N m is "
            f"{tau_max / unit:.0f} per mille of gear_ratio x rated_torque "
            f"({joint.gear_ratio:g} x {joint.rated_torque:g} N m); target torque 0x6071 is an "
            f"int16 (at most {INT16_MAX}): use rated_torque >= {rated:g} N m "
            f"or gear_ratio >= {gear:.4g}"
        )
    # Position 0x6064: int32 counts from zero_offset, at both limits.
    key, angle = max(
        (("lower", joint.lower), ("upper", joint.upper)),
        key=lambda kv: abs(kv[1] - joint.zero_offset),
    )
    counts = abs(angle - joint.zero_offset) * counts_per_rad(joint)
    if counts > INT32_MAX:
        raise ValueError(
            f"{where}.{key}: {angle:g} rad is {counts:.4g} encoder counts from zero_offset "
            f"{joint.zero_offset:g} rad; position actual 0x6064 is an int32 (at most "
            f"{INT32_MAX}): lower gear_ratio x encoder_counts_per_rev or move zero_offset"
        )
    # Velocity 0x606C: int32 counts/s.
    rate = joint.velocity_limit * counts_per_rad(joint)
    if rate > INT32_MAX:
        raise ValueError(
            f"{where}.velocity_limit: {joint.velocity_limit:g} rad/s is {rate:.4g} encoder "
            f"counts/s; velocity actual 0x606C is an int32 (at most {INT32_MAX})"
        )


def ids_in_use(drives: list[tuple[int, str]], host_node_id: int) -> dict[int, str]:
    """CAN id -> what sends it, on a bus with ``drives`` (node id, joint name)."""
    ids = dict(SHARED_IDS)
    for node, name in drives:
        for base, what in NODE_IDS:
            ids[base + node] = f"{what} of node {node} ({name})"
    ids[HEARTBEAT_BASE + host_node_id] = f"the host heartbeat (host_node_id {host_node_id})"
    return ids


def check_ft(
    ft: FTConfig, drives: list[tuple[int, str]], host_node_id: int, safety: SafetyConfig
) -> None:
    """Raises ValueError if the F/T frames' ids collide, or the sensor's int16 force counts
    cannot reach the supervisor's transient force threshold."""
    if ft.force_id == ft.torque_id:
        raise ValueError(
            f"ft_sensor.torque_id 0x{ft.torque_id:03X} collides with ft_sensor.force_id "
            f"on bus {ft.bus}"
        )
    ids = ids_in_use(drives, host_node_id)
    for key in ("force_id", "torque_id"):
        can_id = getattr(ft, key)
        if can_id in ids:
            raise ValueError(
                f"ft_sensor.{key} 0x{can_id:03X} collides with {ids[can_id]} on bus {ft.bus}"
            )
    # The stop threshold must be a reading the sensor can send (per axis).
    counts = safety.force_transient / ft.force_scale
    if counts > INT16_MAX:
        raise ValueError(
            f"ft_sensor.force_scale: safety.force_transient {safety.force_transient:g} N is "
            f"{counts:.0f} counts at {ft.force_scale:g} N per count, beyond the sensor's int16 "
            f"(at most {INT16_MAX}): it could not report the stop threshold; use "
            f"force_scale >= {safety.force_transient / INT16_MAX:.4g} N per count"
        )
