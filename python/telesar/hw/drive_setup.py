"""Setting up one CiA 402 drive by SDO (python-canopen), with everything read back.

The sequence (:func:`set_up`), each step refusing with a message that names
the drive, the object, the value and what to change:
 1. NMT pre-operational (a drive left operational by an earlier run, too).
 2. Identity: 0x1000 is a CiA 402 device (and matches the vendor EDS if one
    is named); 0x6502 supports cyclic synchronous torque.
 3. Units: 0x6076 rated torque against the configuration; 0x608F encoder
    resolution against ``encoder_counts_per_rev``; 0x606C's unit from 0x60A9
    (or the TOML's ``velocity_unit`` for a drive without it).
 4. PDOs in the CiA 301 procedure (canopen's PdoMap.save: invalidate, count 0,
    entries, count, validate): the mapping of :mod:`telesar.hw.cia402`,
    synchronous, every other PDO disabled.
 5. Drive-side watchdogs: RPDO1 deadline (event timer), heartbeat consumer
    0x1016 on the host's heartbeat, 0x6007 = quick stop, 0x605A = quick-stop
    ramp then disable (the brake); heartbeat producer 0x1017.
 6. Mode 0x6060 = 10, checked on the mode display 0x6061.
"""

from __future__ import annotations

import contextlib
import dataclasses
import math
import time
from dataclasses import dataclass

import canopen
from canopen.sdo.exceptions import SdoAbortedError, SdoCommunicationError

from telesar.hw import cia402 as co
from telesar.hw.config import RobotConfig
from telesar.hw.config_types import JointConfig

NO_OBJECT = 0x06020000  # SDO abort: object does not exist


class DriveError(RuntimeError):
    """A drive refused or failed its set-up; the message says which and why; ``code`` is
    the SDO abort code, if the drive sent one."""

    def __init__(self, message: str, code: int | None = None) -> None:
        super().__init__(message)
        self.code = code


class ObjectMissing(DriveError):
    """The drive (abort 0x06020000) or its object dictionary has no such object."""


@dataclass(frozen=True)
class DriveUnits:
    """Wire units of one drive, joint side, and the watchdogs it accepted."""

    rad_per_count: float  # 0x6064 increments -> [rad], direction included
    rad_s_per_unit: float  # 0x606C -> [rad/s], direction included
    nm_per_mille: float  # 0x6071 / 0x6077 per mille -> [N m], direction included
    watchdogs: tuple[str, ...] = ()  # "rpdo_deadline", "heartbeat_consumer"
    abort_connection: int = co.ABORT_CONNECTION_QUICK_STOP  # 0x6007 as set
    quick_stop: int = co.QUICK_STOP_THEN_DISABLE  # 0x605A as set


TRANSITION_TIMEOUT = 0.5  # [s] for a drive to show a new state or mode
OPTIONAL_SUB = (0x06090011, 0x06010002, 0x06090030)  # no sub-index, read only, range


def _where(j: JointConfig) -> str:
    return f"drive '{j.name}' (node {j.node_id} on {j.bus})"


def _var(node: canopen.RemoteNode, index: int, sub: int):
    """The SDO variable index:sub (a plain variable when sub is 0 and the object is one)."""
    entry = node.object_dictionary[index]
    if isinstance(entry, canopen.objectdictionary.ODVariable):
        return node.sdo[index]
    return node.sdo[index][sub]


@contextlib.contextmanager
def _sdo_errors(j: JointConfig, what: str, refused: str):
    """canopen's SDO errors as DriveError naming the drive, ``what`` and the abort."""
    try:
        yield
    except SdoAbortedError as e:
        kind = ObjectMissing if e.code == NO_OBJECT else DriveError
        raise kind(f"{_where(j)} refused {refused}: {e}", e.code) from e
    except SdoCommunicationError as e:
        raise DriveError(f"{_where(j)} does not answer SDO ({what}): {e}") from e
    except KeyError as e:
        raise ObjectMissing(f"{_where(j)}: its object dictionary lacks {e} ({what})") from e


def sdo_read(node: canopen.RemoteNode, j: JointConfig, index: int, sub: int = 0) -> int:
    where = f"0x{index:04X}:{sub:02X}"
    with _sdo_errors(j, where, f"to read {where}"):
        return _var(node, index, sub).raw


def sdo_write(node: canopen.RemoteNode, j: JointConfig, index: int, sub: int, value: int) -> None:
    where = f"0x{index:04X}:{sub:02X}"
    with _sdo_errors(j, where, f"to write {where} = {value}"):
        _var(node, index, sub).raw = value


def _write_checked(node, j: JointConfig, index: int, sub: int, value: int, what: str) -> None:
    sdo_write(node, j, index, sub, value)
    back = sdo_read(node, j, index, sub)
    if back != value:
        raise DriveError(
            f"{_where(j)}: {what} 0x{index:04X}:{sub:02X} reads back {back} after writing {value}"
        )


def _units(node, i: int, j: JointConfig) -> DriveUnits:
    rated = sdo_read(node, j, 0x6076) / 1000.0  # [N m]
    if abs(rated - j.rated_torque) > 0.01 * j.rated_torque:
        raise DriveError(
            f"{_where(j)}: rated torque 0x6076 is {rated} N m, the configuration says "
            f"{j.rated_torque} N m (joints[{i}].rated_torque)"
        )
    try:
        counts = sdo_read(node, j, 0x608F, 1) / max(sdo_read(node, j, 0x608F, 2), 1)
    except ObjectMissing:
        counts = j.encoder_counts_per_rev  # no 0x608F: the configuration is the only word
    if abs(counts - j.encoder_counts_per_rev) > 1e-9:
        raise DriveError(
            f"{_where(j)}: encoder resolution 0x608F is {counts:g} increments per motor turn, "
            f"the configuration says {j.encoder_counts_per_rev} "
            f"(joints[{i}].encoder_counts_per_rev)"
        )
    try:
        code = sdo_read(node, j, 0x60A9)
    except ObjectMissing as e:
        od = node.object_dictionary
        eds_code = od[0x60A9].default if j.eds is not None and 0x60A9 in od else None
        if j.velocity_unit is None and not eds_code:
            raise DriveError(
                f"{_where(j)} has no 0x60A9 (SI unit velocity) and its EDS gives none: set "
                f"joints[{i}].velocity_unit to one of {sorted(co.VELOCITY_UNIT_CODES)}"
            ) from e
        code = co.VELOCITY_UNIT_CODES[j.velocity_unit] if j.velocity_unit else eds_code
    else:
        if j.velocity_unit is not None and code != co.VELOCITY_UNIT_CODES[j.velocity_unit]:
            raise DriveError(
                f"{_where(j)}: 0x60A9 (SI unit velocity) is 0x{code:08X}, "
                f"joints[{i}].velocity_unit says '{j.velocity_unit}': remove or correct it"
            )
    try:
        unit = co.velocity_unit(code, j.encoder_counts_per_rev)
    except ValueError as e:
        raise DriveError(
            f"{_where(j)}: 0x60A9 (SI unit velocity) 0x{code:08X} is not a unit telesar "
            f"converts: set the drive's 0x60A9 to rpm (0x00B44700) or set joints[{i}].velocity_unit"
        ) from e
    counts_per_rad = j.gear_ratio * j.encoder_counts_per_rev / (2 * math.pi)
    return DriveUnits(
        rad_per_count=j.direction / counts_per_rad,
        rad_s_per_unit=j.direction * unit / j.gear_ratio,
        nm_per_mille=j.direction * j.gear_ratio * j.rated_torque / 1000.0,
    )


def _pdos(node, j: JointConfig, config: RobotConfig) -> bool:
    """The PDOs of the module docstring; True if the drive took the RPDO1 deadline."""
    deadline_ms = round(config.rpdo_deadline * 1000)
    used = {("rpdo", 1): "rpdo1", ("tpdo", 1): "tpdo1", ("tpdo", 2): "tpdo2"}
    bases = {"rpdo": (0x200, 0x1400), "tpdo": (0x180, 0x1800)}
    deadline = True
    for kind, maps in (("tpdo", node.tpdo), ("rpdo", node.rpdo)):
        for k in range(1, 5):
            base, comm = bases[kind]
            pdo, name = maps[k], used.get((kind, k))
            rtr = sdo_read(node, j, comm + k - 1, 1) & co.RTR_NOT_ALLOWED
            pdo.clear()
            pdo.cob_id, pdo.rtr_allowed = base + 0x100 * (k - 1) + j.node_id, not rtr
            pdo.enabled = name is not None
            pdo.trans_type = 1 if name else None
            pdo.event_timer = deadline_ms if name == "rpdo1" else None
            for index, sub, _ in co.MAPPING.get(name, ()):
                pdo.add_variable(index, sub)
            try:
                with _sdo_errors(j, "PDO configuration", f"its {kind.upper()}{k} configuration"):
                    pdo.save()
            except DriveError as e:
                if name != "rpdo1" or e.code not in OPTIONAL_SUB:
                    raise
                pdo.event_timer, deadline = None, False  # no deadline monitoring: heartbeat only
                with _sdo_errors(j, "PDO configuration", f"its {kind.upper()}{k} configuration"):
                    pdo.save()
    if deadline and sdo_read(node, j, 0x1400, 5) != deadline_ms:
        raise DriveError(f"{_where(j)}: the RPDO1 deadline 0x1400:05 did not take")
    return deadline


def _first_accepted(node, j: JointConfig, index: int, choices, what: str) -> int:
    """Writes the first of ``choices`` the drive accepts (and reads back)."""
    for value in choices[:-1]:
        try:
            _write_checked(node, j, index, 0, value, what)
            return value
        except ObjectMissing:
            raise
        except DriveError as e:
            if e.code is None:  # not refused: written and read back otherwise
                raise
    try:
        _write_checked(node, j, index, 0, choices[-1], what)
    except DriveError as e:
        tried = ", ".join(str(v) for v in choices[:-1])
        raise type(e)(f"{e} (after refusing {tried})", e.code) from e
    return choices[-1]


def _watchdogs(node, j: JointConfig, config: RobotConfig, deadline: bool) -> tuple[str, ...]:
    """The heartbeat consumer on the host's heartbeat; refuses a drive with no watchdog."""
    consumer = config.host_node_id << 16 | round(config.host_heartbeat_timeout * 1000)
    try:
        _write_checked(node, j, 0x1016, 1, consumer, "heartbeat consumer")
        have = ("heartbeat_consumer",)
    except DriveError as e:
        if deadline is False or (e.code is None and not isinstance(e, ObjectMissing)):
            raise DriveError(
                f"{_where(j)} has no watchdog: no RPDO deadline (0x1400:05) and no heartbeat "
                f"consumer (0x1016:01): {e}"
            ) from e
        have = ()
    return (("rpdo_deadline",) if deadline else ()) + have


def _wait(node, j: JointConfig, index: int, ok) -> int:
    """Reads ``index`` until ``ok(value)`` or TRANSITION_TIMEOUT; returns the last value."""
    end = time.monotonic() + TRANSITION_TIMEOUT
    while True:
        value = sdo_read(node, j, index)
        if ok(value) or time.monotonic() > end:
            return value
        time.sleep(0.002)


def set_up(node: canopen.RemoteNode, i: int, j: JointConfig, config: RobotConfig) -> DriveUnits:
    """Steps 1-6 of the module docstring for joint ``i``; returns the drive's units."""
    node.nmt.send_command(0x80)  # pre-operational: PDOs silent while they are configured
    device = sdo_read(node, j, 0x1000)
    if device & 0xFFFF != co.CIA402_PROFILE:
        raise DriveError(f"{_where(j)}: device type 0x1000 = 0x{device:08X} is not a CiA 402 drive")
    eds_device = node.object_dictionary[0x1000].default
    if j.eds is not None and eds_device not in (None, device):
        raise DriveError(
            f"{_where(j)}: the EDS {j.eds.name} describes device type 0x{eds_device:08X}, "
            f"the drive reports 0x{device:08X} (joints[{i}].eds names the wrong file)"
        )
    modes = sdo_read(node, j, 0x6502)
    if not modes >> (co.CST_MODE - 1) & 1:
        raise DriveError(
            f"{_where(j)}: supported drive modes 0x6502 = 0x{modes:08X} lack cyclic "
            "synchronous torque (bit 9)"
        )
    units = _units(node, i, j)
    watchdogs = _watchdogs(node, j, config, _pdos(node, j, config))
    abort = _first_accepted(node, j, 0x6007, co.ABORT_CONNECTION_CHOICES, "abort connection")
    quick = _first_accepted(node, j, 0x605A, co.QUICK_STOP_CHOICES, "quick stop option")
    _write_checked(node, j, 0x1017, 0, round(config.heartbeat_period * 1000), "heartbeat time")
    sdo_write(node, j, 0x6060, 0, co.CST_MODE)
    shown = _wait(node, j, 0x6061, lambda v: v == co.CST_MODE)
    if shown != co.CST_MODE:
        raise DriveError(
            f"{_where(j)}: mode display 0x6061 shows {shown} after setting 0x6060 = "
            f"{co.CST_MODE} (cyclic synchronous torque)"
        )
    return dataclasses.replace(units, watchdogs=watchdogs, abort_connection=abort, quick_stop=quick)


def switch_on(node: canopen.RemoteNode, j: JointConfig) -> None:
    """The CiA 402 state machine to "switched on", from any state (fault reset edge
    included); raises DriveError if the drive does not follow."""
    for _ in range(6):
        status = sdo_read(node, j, 0x6041)
        now = co.state(status)
        if now == "SWITCHED ON":
            return
        if now in ("FAULT", "FAULT REACTION ACTIVE"):
            commands = (co.CW_DISABLE_VOLTAGE, co.CW_FAULT_RESET)  # a rising edge of bit 7
        elif now == "OPERATION ENABLED":
            commands = (co.CW_DISABLE_OPERATION,)
        elif now == "QUICK STOP ACTIVE":
            commands = (co.CW_DISABLE_VOLTAGE,)
        elif now == "SWITCH ON DISABLED":
            commands = (co.CW_SHUTDOWN,)
        elif now == "READY TO SWITCH ON":
            commands = (co.CW_SWITCH_ON,)
        else:
            break
        for cw in commands:
            sdo_write(node, j, 0x6040, 0, cw)
        _wait(node, j, 0x6041, lambda v, now=now: co.state(v) != now)  # the drive follows
    raise DriveError(
        f"{_where(j)} did not switch on: statusword 0x{status:04X} ({co.state(status)})"
    )


def emcy_text(code: int) -> str:
    """An EMCY code with its CiA 301 meaning."""
    return f"0x{code:04X} ({canopen.emcy.EmcyError(code, 0, b'', 0).get_desc()})"
