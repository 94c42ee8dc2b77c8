"""CAN bus load of a cyclic CANopen configuration, from frame sizes and the control rate.

Worst-case length of a classical CAN frame with an 11-bit identifier and n data
bytes, bit stuffing included (Davis et al. 2007): 8 n + 47 + floor((34 + 8 n - 1) / 4)
bits; 135 bits for 8 bytes, so a 1 Mbit/s bus carries about 7.4 such frames per ms.

Per control cycle and bus: one SYNC (0 bytes); per drive, with the default PDO
mapping (see canopen.md): RPDO1 controlword + target torque (4 bytes), TPDO1
statusword + actual torque (4 bytes), TPDO2 actual position + actual velocity
(8 bytes); the F/T sensor: force and torque frames (6 bytes each); heartbeats
(1 byte per drive per heartbeat period).
"""

from __future__ import annotations

MAX_LOAD = 0.8  # default bound on a bus's worst-case load
SYNC_BYTES = 0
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


def bus_load(
    n_drives: int, has_ft: bool, control_rate: float, bitrate: int, heartbeat_period: float = 0.1
) -> float:
    """Worst-case fraction of the bus's bit time used."""
    bits_per_second = cycle_bits(n_drives, has_ft) * control_rate
    bits_per_second += n_drives * frame_bits(1) / heartbeat_period
    return bits_per_second / bitrate


def advice(n_drives: int, has_ft: bool, control_rate: float, bitrate: int, max_load: float) -> str:
    """What to change so that a bus fits under max_load."""
    per_drive = sum(frame_bits(n) for n in DRIVE_FRAMES) * control_rate / bitrate
    fixed = (
        cycle_bits(0, has_ft) * control_rate / bitrate
        if has_ft
        else frame_bits(0) * control_rate / bitrate
    )
    fit = int((max_load - fixed) // per_drive) if max_load > fixed else 0
    rate = max_load * bitrate / max(cycle_bits(n_drives, has_ft), 1)
    return (
        f"put at most {fit} drive(s) on this bus at {control_rate:g} Hz, "
        f"or lower control_rate to {rate:.0f} Hz or less, or raise the bitrate"
    )
