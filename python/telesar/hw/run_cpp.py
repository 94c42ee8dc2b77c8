"""``telesar hw gravity|impedance|teleop`` through the C++ host (the default ``--host cpp``).

Python configures, starts, watches and logs; the cycle is C++
(:class:`telesar.hw.cpp_host.CppHost`). Lockstep simulation: Python calls each
tick and serves the simulated drives between ticks (simulated time, the same
numbers on any machine). Otherwise the loop runs in its C++ thread at the
control rate and Python reads its records at 100 Hz (for the log, the fault
reports and Ctrl-C).
"""

from __future__ import annotations

import signal
import threading
import time

import numpy as np

import telesar._core as _core
from telesar.hw.cpp_host import STATES, CppHost, fault_names
from telesar.hw.report import print_check, print_fault, print_link, print_master
from telesar.models.robots import robot

READ_PERIOD = 0.01  # [s] Python reads the loop's records this often (thread mode)
CHECK_TIME = 0.05  # [s] `telesar hw check` cycles the drives this long
LINK_STALE = 0.1  # [s] without a valid packet of the bilateral master: master_stale


class _Watch:
    """Prints faults as they latch (tick, time, what the drives report) and logs rows."""

    def __init__(self, host: CppHost, arm, log) -> None:
        self.host, self.arm, self.log = host, arm, log
        self.latched, self.last = 0, None
        self.all_lateness: list[np.ndarray] = []  # [s] per tick, thread mode
        self.all_work: list[np.ndarray] = []  # [s] per tick

    def take(self) -> None:
        records = self.host.records()
        model = self.arm.arm
        for r in records:
            new = int(r["latched"]) & ~self.latched
            if new:
                self.latched |= new
                lines = self._details(r)
                for name in fault_names(new):
                    print_fault(int(r["tick"]), float(r["t"]), name, lines=lines)
                    lines = ()
            if self.log is not None:
                self._log(r, model)
        if len(records):
            self.last = records[-1]
            self.all_lateness.append(records["lateness"])
            self.all_work.append(records["work"])

    def _log(self, r, model) -> None:
        """One record as a row of the run log (its link channels where the log has them)."""
        q, width = r["q"], len(self.log.columns)
        link = (*r["p_master"], r["link_accepted"], r["link_rejected"], *r["F_master"],
                *r["E_in"], *r["E_in_master"])  # fmt: skip
        common = (
            r["t"], r["t"], r["lateness"], r["work"], r["io"], *model.tool_pose(q)[:3, 3],
            *r["p_WT0"], *q, *r["qd"], *r["tau_command"], *r["tau_measured"], *r["F_ext_WT"],
            r["state"], r["active"], r["latched"], r["feedback_age"], r["sensor_age"],
        )  # fmt: skip
        self.log.append(*common, *link[: width - len(common)])

    def _details(self, record) -> list[str]:
        """What each drive reported at ``record``'s tick (an EMCY, a fault state, a node not
        operational), from the record itself: on the arm as in lockstep."""
        from telesar.hw.cia402 import state
        from telesar.hw.drive_setup import emcy_text

        out = []
        for i, j in enumerate(self.arm.joints):
            word, nmt = int(record["statusword"][i]), int(record["nmt"][i])
            if record["emergency"][i]:
                out.append(f"{j.name}: EMCY {emcy_text(int(record['emergency_code'][i]))}")
            s = state(word)
            if "FAULT" in s or nmt != 5:
                out.append(f"{j.name}: {s} (0x{word:04X}), NMT state {nmt}")
        return out


def lock_memory() -> str:
    """mlockall(MCL_CURRENT | MCL_FUTURE) for this process: "granted" or "refused: why"."""
    import ctypes
    import os

    libc = ctypes.CDLL(None, use_errno=True)
    if libc.mlockall(3) == 0:
        return "granted"
    return f"refused: {os.strerror(ctypes.get_errno())}"


def unlock_memory() -> None:
    """munlockall(): the command is over (the process may go on, e.g. a notebook)."""
    import ctypes

    ctypes.CDLL(None).munlockall()


def _lockstep(rig) -> bool:
    """Simulated drives served between the host's ticks (SocketDrives, a lockstep DamiaoRig),
    not on their own clock (a DriveProcess, a wallclock DamiaoRig, the real arm: None)."""
    return hasattr(rig, "serve") and getattr(rig, "mode", "lockstep") == "lockstep"


def check_cpp(arm, rig, fds) -> int:
    """``telesar hw check`` through the C++ host: CHECK_TIME of cycles with the drives
    switched on (brakes closed, nothing enabled), then the drives' table from what the host
    decoded; 0 if no fault latched."""
    host = CppHost(arm, fds, "monitor")
    host.set_reference(arm.arm.gravity_torques(arm.q))
    ticks = arm.config.ticks(CHECK_TIME)
    if _lockstep(rig):
        for _ in range(ticks):
            host.tick()
            rig.serve()
    else:
        host.start()
        time.sleep(ticks * arm.dt)
        host.stop()
    records, drives = host.records(), host.drives()
    if not len(records):
        raise RuntimeError("the C++ host ran no cycle")
    last = records[-1]
    stats = host.stats()
    print(f"check (C++ host): {stats['ticks']} cycles, {stats['rx']} frames received, "
          f"{stats['malformed']} malformed, {stats['unexpected']} unexpected")  # fmt: skip
    faults = fault_names(int(np.bitwise_or.reduce(records["latched"])))
    damiao = hasattr(arm, "set_up")  # its motors: state codes, no NMT
    return print_check(
        arm, last["q"], last["tau_measured"], [d["statusword"] for d in drives],
        last["wrench_S"], faults, None if damiao else [d["nmt"] for d in drives],
    )  # fmt: skip


def control_cpp(args, arm, rig, fds, controller, receiver, sender, teleop, log, drill) -> int:
    """Runs the command for ``args.duration`` through the C++ host; returns the exit code.
    ``controller``: a GravityCompensation (its damping is used) or an ImpedanceController."""
    config, model = arm.config, arm.arm
    kind = "gravity" if args.hw_command == "gravity" else "impedance"
    supervisor = _core.SafetySupervisor(model, arm.dt, config.safety_limits(model))
    impedance = controller if kind == "impedance" else None
    damping = controller.damping if kind == "gravity" else 0.0
    host = CppHost(arm, fds, kind, damping, impedance, supervisor)
    q0 = arm.q.copy()
    host.set_reference(model.gravity_torques(q0))
    yaw = float(q0[model.joint_names.index(robot(arm.config.robot).redundant_joint)])
    if kind == "impedance":
        host.post(X_WT0=model.tool_pose(q0), q_joint0=yaw)
    if teleop is not None:
        start = {"X_start": model.tool_pose(q0), "yaw_start": yaw}
        if getattr(args, "bilateral", None):
            host.enable_bilateral(receiver, stale_after=LINK_STALE, **start, **teleop)
        else:
            host.enable_teleop(receiver, **start, **teleop)
    lockstep = _lockstep(rig)
    watch = _Watch(host, arm, log)
    stop = {"asked": 0}
    ticks = config.ticks(args.duration)
    previous = signal.signal(signal.SIGINT, lambda *_: stop.update(asked=stop["asked"] + 1))
    try:
        if lockstep:
            for k in range(ticks):
                faults = set(drill(k, arm, rig, host) or ()) if drill is not None else set()
                if stop["asked"] or "stop_requested" in faults:
                    host.post(stop=True)
                # What the master put on the wire queued before the tick reads it: the same
                # run every time (over an emulated network some ticks send nothing).
                if sender is not None and sender(k * arm.dt):
                    receiver.wait()
                host.tick()
                rig.serve()
                watch.take()
                if stop["asked"] > 1 or (stop["asked"] and host.state == "disabled"):
                    break
        else:
            _threaded(host, args, ticks * arm.dt, sender, stop, watch)
    finally:
        signal.signal(signal.SIGINT, previous)
        host.stop()
        watch.take()
        if log is not None:
            log.close()
    return _summary(args, host, watch, receiver)


def _threaded(host: CppHost, args, duration: float, sender, stop, watch) -> None:
    """The C++ thread at the control rate; a master sender thread at it too (``--sim``)."""
    done = threading.Event()
    if sender is not None:

        def send() -> None:
            t0 = time.monotonic()
            while not done.wait(host.dt):
                sender(time.monotonic() - t0)

        threading.Thread(target=send, daemon=True).start()
    report = host.start(priority=args.priority, cpu=args.cpu)  # memory: locked before enabling
    asked = {k: v for k, v in report.items() if v["asked"]}
    for name, v in asked.items():
        print(f"real time: {name} {'granted' if v['granted'] else 'refused: ' + v['error']}")
    end = time.monotonic() + duration
    try:
        while time.monotonic() < end:
            time.sleep(READ_PERIOD)
            if stop["asked"]:
                host.post(stop=True)
            watch.take()
            state = watch.last["state"] if watch.last is not None else 0
            if stop["asked"] > 1 or (stop["asked"] and state == 2):
                break
    finally:
        done.set()


def _summary(args, host: CppHost, watch: _Watch, receiver) -> int:
    stats = host.stats()
    lateness = np.concatenate(watch.all_lateness) if watch.all_lateness else np.zeros(1)
    work = np.concatenate(watch.all_work) if watch.all_work else np.zeros(1)
    state = STATES[int(watch.last["state"])] if watch.last is not None else host.state
    latched = fault_names(watch.latched)
    args.result = {"ticks": stats["ticks"], "overruns": stats["overruns"], "drops": stats["drops"],
                   "state": state, "latched": latched, "realtime": host.realtime}  # fmt: skip
    print(
        f"{args.hw_command} (C++ host): {stats['ticks']} ticks, lateness p99.9 "
        f"{np.quantile(lateness, 0.999) * 1e6:.0f} us, max {lateness.max() * 1e6:.0f} us, "
        f"work median {np.median(work) * 1e6:.1f} us, overruns {stats['overruns']}, "
        f"ring drops {stats['drops']}; supervisor {state}, faults {latched or 'none'}"
    )
    print_master(host.master)
    print_link(host.link)
    unheard = _unheard(host)
    if unheard:
        print(f"{args.hw_command}: no packet of the master's came in the whole run ({unheard}): "
              "nothing was teleoperated")  # fmt: skip
    return 0 if state == "running" and not unheard else 1


def _unheard(host: CppHost) -> str:
    """The master's channels the run had and that never delivered a packet ("" if none)."""
    channels = (("the master stream", host.master), ("the bilateral link", host.link))
    return ", ".join(name for name, counts in channels if counts and counts["accepted"] == 0)
