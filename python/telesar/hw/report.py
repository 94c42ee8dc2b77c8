"""What ``telesar hw`` commands print and log, the same for both hosts.

One run-log layout (:func:`open_run_log`), one line per fault as it latches
(:func:`print_fault`), the master stream's counts (:func:`print_master`) and
the drives' table of ``telesar hw check`` (:func:`print_check`).
"""

from __future__ import annotations

import datetime

import numpy as np

import telesar
from telesar.hw import cia402 as co
from telesar.hw.runlog import RunLog

LIMIT_NAMES = ("force_transient", "force_quasi_static", "quasi_static_time", "torque_rate_max",
               "stale_time", "ft_stale_time", "stop_time", "overrun_time")  # fmt: skip


# Teleop's channels, after the common columns: the master's hand in the slave's world [m] and
# the packets accepted and rejected since the start; bilateral's add the wrench the master
# measured (the operator's hand on it) [N] and the energy each side put into the link [J]
# (translation, rotation: the passivity budget of TDPA and the waves).
TELEOP_COLUMNS = ["p_master_x", "p_master_y", "p_master_z", "link_accepted", "link_rejected"]
BILATERAL_COLUMNS = ["F_master_x", "F_master_y", "F_master_z", "E_in_t", "E_in_r",
                     "E_in_master_t", "E_in_master_r"]  # fmt: skip


def log_columns(dof: int, teleop: bool = False, bilateral: bool = False) -> list[str]:
    """The run log's columns: times [s] (io: the part of the work in frame and datagram
    system calls, C++ host; NaN for the Python host), the tool's position p_WT_x/y/z and the
    target's p_WT0_x/y/z [m] (world), joints [rad, rad/s, N m], the external wrench
    F_ext_WT_fx..tz [N, N m] (world, about the tool), the supervisor (state, fault bits) and the
    ages [ticks]; then TELEOP_COLUMNS (``teleop``) and BILATERAL_COLUMNS (``bilateral``)."""
    columns = ["t", "wall", "lateness", "work", "io"]
    columns += [f"{p}_{axis}" for p in ("p_WT", "p_WT0") for axis in "xyz"]
    for name in ("q", "qd", "tau", "tau_measured"):
        columns += [f"{name}{i}" for i in range(dof)]
    columns += [f"F_ext_WT_{c}" for c in ("fx", "fy", "fz", "tx", "ty", "tz")]
    columns += ["state", "active", "latched", "feedback_age", "sensor_age"]
    return columns + (TELEOP_COLUMNS if teleop else []) + (BILATERAL_COLUMNS if bilateral else [])


def open_run_log(args, model, config, gains: str) -> RunLog | None:
    """The ``--log`` CSV of a command (None without ``--log``), its configuration and safety
    limits in the comment lines."""
    if not args.log:
        return None
    limits = config.safety_limits(model)
    comment = (
        f"telesar {telesar.__version__} hw {args.hw_command} sim={args.sim or 'no'} "
        f"host={args.host} {gains}\n"
        f"config {config.path} control_rate {config.control_rate:g} Hz\n"
        f"safety {' '.join(f'{k}={getattr(limits, k):g}' for k in LIMIT_NAMES)}\n"
        f"start {datetime.datetime.now(datetime.timezone.utc).isoformat(timespec='milliseconds')}"
    )
    teleop = args.hw_command == "teleop"
    bilateral = teleop and getattr(args, "bilateral", None) is not None
    columns = log_columns(model.dof, teleop, bilateral)
    return RunLog(args.log, columns, comment=comment, overwrite=args.overwrite)


def print_fault(tick: int, t: float, fault: str, detail: str = "", lines=()) -> None:
    """A fault as it latches: tick, time [s], name, what was measured, what the bus said."""
    print(f"tick {tick} ({t:.3f} s): {fault}{detail}", flush=True)
    for line in lines:
        print(f"  {line}", flush=True)


def rejections(rejected: dict[str, int]) -> str:
    """Rejection counts by reason as printed, e.g. "duplicate 1, jump 2" ("none": none)."""
    return ", ".join(f"{k} {v}" for k, v in sorted(rejected.items())) or "none"


def print_master(counts: dict | None) -> None:
    """The master stream's summary: {accepted, resyncs, rejected: {reason: n}}."""
    if counts is None:
        return
    print(
        f"master stream: accepted {counts['accepted']}, rejected "
        f"{rejections(counts['rejected'])}, resynchronised {counts['resyncs']}"
    )


def print_link(counts: dict | None) -> None:
    """The bilateral link's summary: {accepted, resyncs, rejected, sent, unsent, send_failed}."""
    if counts is None:
        return
    print(
        f"bilateral link: master packets accepted {counts['accepted']}, rejected "
        f"{rejections(counts['rejected'])}, resynchronised {counts['resyncs']}; slave packets sent "
        f"{counts['sent']}, not sent (non-finite) {counts['unsent']}, refused "
        f"{counts['send_failed']}"
    )


def print_check(arm, q, tau, status, wrench_S, faults, nmt=None) -> int:
    """The drives' table of ``telesar hw check``; 0 if nothing is wrong, else 1."""
    w = max([16] + [len(j.name) + 1 for j in arm.joints])  # the joint column's width
    print(f"{'joint':<{w}}{'node':>5}{'bus':>6}{'q [rad]':>10}{'tau [N m]':>11}  status")
    for i, j in enumerate(arm.joints):
        extra = "" if nmt is None or nmt[i] == co.NMT_OPERATIONAL else f", NMT state {nmt[i]}"
        # A Damiao motor: its CAN id in the node column, its feedback's state.
        state = f"0x{int(status[i]):04X} ({co.state(int(status[i]))})"
        if hasattr(arm, "state_text"):
            state = arm.state_text(i, int(status[i]))
        node = getattr(j, "node_id", None) or getattr(j, "can_id", 0)
        print(f"{j.name:<{w}}{node:>5}{j.bus:>6}{q[i]:>10.4f}{tau[i]:>11.3f}  {state}{extra}")
    for b in arm.config.buses.values():
        rate = f"{b.bitrate}/{b.data_bitrate} bit/s CAN FD" if b.fd else f"{b.bitrate} bit/s"
        print(f"bus {b.name}: {b.protocol} {b.interface}/{b.channel} {rate}, load {b.load:.0%}")
    print(f"F/T wrench_S {np.round(wrench_S, 3)}; faults {sorted(faults) or 'none'}")
    return 0 if not faults else 1
