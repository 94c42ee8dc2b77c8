"""CAN bus load of a cyclic CANopen configuration, from frame sizes and the control rate.

Worst-case length of a classical CAN frame with an 11-bit identifier and n data
bytes, bit stuffing included (Davis et al. 2007): 8 n + 47 + floor((34 + 8 n - 1) / 4)
bits; 135 bits for 8 bytes, so a 1 Mbit/s bus carries about 7.4 such frames per ms.

Per control cycle and bus: one SYNC (0 bytes); per drive, with the default PDO
mapping (see canopen.md): RPDO1 controlword + target torque (4 bytes), TPDO1
statusword + actual torque (4 bytes), TPDO2 actual position + actual velocity
(8 bytes); the F/T sensor: force and torque frames (6 bytes each). Heartbeats: 1 byte
per drive per heartbeat_period, and the host's own 1 byte per host_heartbeat_period on
every bus it talks to (one with drives or the F/T sensor).
"""

from __future__ import annotations

MAX_LOAD = 0.8  # default bound on a bus's worst-case load
SYNC_BYTES = 0
HEARTBEAT_BYTES = 1  # NMT state
DRIVE_FRAMES = (4, 4, 8)  # RPDO1, TPDO1, TPDO2 data bytes per cycle
FT_FRAMES = (6, 6)


def frame_bits(n_bytes: int) -> int:
    """Worst-case bits of a classical CAN frame with an 11-bit id and n_bytes of data."""
    if not 0 <= n_bytes <= 8:
        raise ValueError("a classical CAN frame holds 0 to 8 data bytes")
    return 8 * n_bytes + 47 + (34 + 8 * n_bytes - 1) // 4


def cycle_bits(n_drives: int, has_ft: bool) -> int:
    """Bits on one bus per control cycle (SYNC, the drives' PDOs, the F/T frames)."""
    bits = frame_bits(SYNC_BYTES) if (n_drives or has_ft) else 0
    bits += n_drives * sum(frame_bits(n) for n in DRIVE_FRAMES)
    return bits + (sum(frame_bits(n) for n in FT_FRAMES) if has_ft else 0)


def heartbeat_bits_per_second(
    n_drives: int, has_ft: bool, heartbeat_period: float, host_heartbeat_period: float
) -> float:
    """Heartbeat bits per second [bit/s]: the drives' (period [s]) and the host's."""
    bits = n_drives * frame_bits(HEARTBEAT_BYTES) / heartbeat_period
    if n_drives or has_ft:
        bits += frame_bits(HEARTBEAT_BYTES) / host_heartbeat_period
    return bits


def bus_load(
    n_drives: int,
    has_ft: bool,
    control_rate: float,
    bitrate: int,
    *,
    heartbeat_period: float,
    host_heartbeat_period: float,
) -> float:
    """Worst-case fraction of the bus's bit time used (control_rate [Hz], bitrate [bit/s],
    heartbeat periods [s])."""
    bits_per_second = cycle_bits(n_drives, has_ft) * control_rate
    bits_per_second += heartbeat_bits_per_second(
        n_drives, has_ft, heartbeat_period, host_heartbeat_period
    )
    return bits_per_second / bitrate


def advice(
    n_drives: int,
    has_ft: bool,
    control_rate: float,
    bitrate: int,
    max_load: float,
    *,
    heartbeat_period: float,
    host_heartbeat_period: float,
) -> str:
    """What to change so that a bus fits under max_load (heartbeats included)."""
    # Load of each drive, and of what is on the bus whatever the number of drives.
    per_drive = (
        sum(frame_bits(n) for n in DRIVE_FRAMES) * control_rate
        + frame_bits(HEARTBEAT_BYTES) / heartbeat_period
    ) / bitrate
    fixed = (
        cycle_bits(0, True) * control_rate if has_ft else frame_bits(SYNC_BYTES) * control_rate
    ) + frame_bits(HEARTBEAT_BYTES) / host_heartbeat_period
    fixed /= bitrate
    fit = int((max_load - fixed) // per_drive) if max_load > fixed else 0
    # The rate at which these drives fit: the heartbeats do not scale with it.
    beats = heartbeat_bits_per_second(n_drives, has_ft, heartbeat_period, host_heartbeat_period)
    rate = max(max_load * bitrate - beats, 0.0) / max(cycle_bits(n_drives, has_ft), 1)
    return (
        f"put at most {fit} drive(s) on this bus at {control_rate:g} Hz, "
        f"or lower control_rate to {int(rate)} Hz or less, or raise the bitrate"
    )
