"""The C++ real-time host (``telesar._core.CanHost``) taking over from an enabled CanArm
(CiA 402 drives) or DamiaoArm (Damiao motors in MIT mode).

:class:`telesar.hw.can_arm.CanArm` sets the drives up (python-canopen SDO, NMT,
CiA 402 to "switched on"); :class:`CppHost` then runs the cycle in C++ on the
same CAN descriptors: each tick drains the ports, decodes TPDOs, F/T frames,
heartbeats and EMCY, runs the controller (gravity compensation or impedance)
and the SafetySupervisor, and sends every RPDO1 (enable operation with the
torque, or disable operation with 0 once disabled), the host heartbeat when
due and SYNC per bus: the sequence of CanArm + ClosedLoop. ``tick()`` runs one
cycle from Python (lockstep; the GIL is released); ``start()`` runs them in a
C++ thread on absolute deadlines that never takes the GIL. Python talks to
the loop through a lock-free mailbox (:meth:`post`) and reads a lock-free
ring of per-tick records (:meth:`records`). On Damiao buses
(:class:`telesar.hw.damiao_arm.DamiaoArm` sets the motors up and enables them) each tick
sends every motor its pure-torque MIT frame (CAN FD on an FD bus) and decodes the
feedback; there is no SYNC or heartbeat, and a disabled arm is held, the motors having no
brakes (``DamiaoArm``'s hold, :data:`telesar.hw.damiao_arm.HOLD_DEFLECTION`).
"""

from __future__ import annotations

import numpy as np

import telesar._core as _core
from telesar.control import ImpedanceController
from telesar.hw.can_arm import HEARTBEAT_LOST_AFTER, CanArm

STATES = ("running", "controlled_stop", "disabled")  # Record.state 0, 1, 2


def record_dtype(dof: int) -> np.dtype:
    """The numpy dtype of one tick's record for an arm of ``dof`` joints (units: SI)."""
    return np.dtype([
        ("tick", "i8"), ("t", "f8"), ("lateness", "f8"), ("work", "f8"), ("io", "f8"),
        ("q", "f8", (dof,)), ("qd", "f8", (dof,)), ("tau_command", "f8", (dof,)),
        ("tau_measured", "f8", (dof,)), ("wrench_S", "f8", (6,)), ("F_ext_WT", "f8", (6,)),
        ("p_WT0", "f8", (3,)), ("yaw_target", "f8"), ("swivel_estimate", "f8"),
        ("p_master", "f8", (3,)), ("F_master", "f8", (3,)), ("E_in", "f8", (2,)),
        ("E_in_master", "f8", (2,)), ("link_accepted", "i8"), ("link_rejected", "i8"),
        ("state", "i4"), ("active", "u4"), ("latched", "u4"), ("feedback_age", "i4"),
        ("sensor_age", "i4"), ("rx_frames", "i4"), ("malformed", "i8"),
        ("statusword", "u2", (dof,)), ("emergency_code", "u2", (dof,)), ("nmt", "i4", (dof,)),
        ("emergency", "u1", (dof,)),
    ])  # fmt: skip


def fault_names(bits: int) -> list[str]:
    """The names (``telesar._core.FAULTS``) of the fault bits set in ``bits``."""
    return [name for name, bit in _core.FAULTS.items() if int(bits) & bit]


class CppHost:
    """The C++ host on the descriptors ``fds`` (bus name -> fd carrying struct can_frame) of
    ``arm``, an enabled CanArm (its configuration, drive units and cycle count are used).

    Args:
        controller: ``"gravity"`` (G(q) - damping qd, ``damping`` [N m s/rad]) or
            ``"impedance"`` (``impedance``: an ImpedanceController, copied; default: the
            arm's with its wrist sensor), or ``"monitor"`` (the drives kept switched on,
            brakes closed: the host only reads and checks them, as ``telesar hw check``).
        supervisor: its limits are used (default: the configuration's safety limits).
        ring_capacity: records kept for :meth:`records` (a power of two); beyond, dropped.
    """

    def __init__(
        self,
        arm: CanArm,
        fds: dict[str, int],
        controller: str = "gravity",
        damping: float = 1.0,
        impedance: ImpedanceController | None = None,
        supervisor: _core.SafetySupervisor | None = None,
        ring_capacity: int = 4096,
    ) -> None:
        if controller not in ("gravity", "impedance", "monitor"):
            raise ValueError(
                f"controller must be 'gravity', 'impedance' or 'monitor', got {controller!r}"
            )
        config = arm.config
        buses = list(config.buses)
        if set(fds) != set(buses):
            raise ValueError(f"fds must name every bus {buses}, got {sorted(fds)}")
        damiao = any(b.protocol == "damiao" for b in config.buses.values())
        # Damiao motors are left disabled for a check (monitor), enabled otherwise.
        if damiao and controller == "monitor":
            ready, wanted = not arm.enabled, "set up and left disabled (a check)"
        else:
            stopped = getattr(arm, "braked", False) or getattr(arm, "holding", False)
            ready, wanted = arm.enabled and not stopped, "enabled (arm.enable())"
        if not ready or (not damiao and any(u is None for u in arm.units)):
            raise ValueError(f"the {type(arm).__name__} must be {wanted} before the C++ host")
        ports = [(int(fds[name]), bool(config.buses[name].fd)) for name in buses]
        drives, motors, hold_deflection = [], [], 0.0
        if damiao:
            from telesar.hw.damiao_arm import HOLD_DEFLECTION

            motors = [
                (i, buses.index(j.bus), j.can_id, j.master_id, L.p_max, L.v_max, L.t_max,
                 float(j.direction), j.zero_offset)
                for i, (j, L) in enumerate(zip(arm.joints, arm.limits, strict=True))
            ]  # fmt: skip
            hold_deflection = HOLD_DEFLECTION
        else:
            drives = [
                (buses.index(j.bus), j.node_id, u.rad_per_count, u.rad_s_per_unit,
                 u.nm_per_mille, j.zero_offset)
                for j, u in zip(arm.joints, arm.units, strict=True)
            ]  # fmt: skip
        ft = config.ft_sensor
        ft_tuple = None
        if ft is not None:
            ft_tuple = (buses.index(ft.bus), ft.force_id, ft.torque_id, ft.force_scale,
                        ft.torque_scale, ft.byte_order == "big")  # fmt: skip
        if supervisor is None:
            supervisor = _core.SafetySupervisor(arm.arm, arm.dt, config.safety_limits(arm.arm))
        if controller == "impedance" and impedance is None:
            impedance = ImpedanceController(arm.arm, wrist_sensor=arm.wrist_sensor)
        self.arm, self.dof, self.dt = arm, arm.arm.dof, arm.dt
        self.kind = controller
        self._dtype = record_dtype(self.dof)
        self._host = _core.CanHost(
            ports, drives, ft_tuple,
            host_node_id=config.host_node_id,
            heartbeat_every=config.ticks(config.host_heartbeat_period),
            heartbeat_lost_ticks=config.ticks(HEARTBEAT_LOST_AFTER * config.heartbeat_period),
            dt=arm.dt, first_cycle=arm.cycle, ring_capacity=ring_capacity,
            arm=arm.arm, supervisor=supervisor,
            controller=impedance if controller == "impedance" else None,
            sensor=arm.wrist_sensor, damping=damping,
            motors=motors, hold_deflection=hold_deflection,
        )  # fmt: skip
        self._host.seed(arm.q, arm.qd)  # the CanArm's last reading: the first tick's state
        if controller == "monitor":
            self._host.monitor_only()

    # The loop.
    def tick(self) -> None:
        """One cycle now (lockstep). RuntimeError while the thread runs."""
        self._host.tick()

    def start(
        self, rate_hz: float | None = None, priority: int = 0, cpu: int = -1,
        lock_memory: bool = False,
    ) -> dict:  # fmt: skip
        """Ticks in a C++ thread at ``rate_hz`` [Hz] (default 1 / dt) until :meth:`stop`.
        ``priority`` > 0: SCHED_FIFO; ``cpu`` >= 0: affinity; ``lock_memory``: mlockall.
        Returns :attr:`realtime`: what was asked and granted (never silently refused)."""
        self._host.start(rate_hz or 1.0 / self.dt, priority, cpu, lock_memory)
        return self.realtime

    def stop(self) -> None:
        """Stops and joins the loop thread (no-op when not running)."""
        self._host.stop()

    @property
    def running(self) -> bool:
        return self._host.running

    @property
    def realtime(self) -> dict:
        """{priority | cpu | lock_memory: {asked, granted, value, error}} of the last start()."""
        return self._host.realtime

    def set_reference(self, tau: np.ndarray) -> None:
        """The torque (dof,) [N m] the supervisor's rate limit starts from, e.g. the gravity
        torque the brakes hold (not while the thread runs)."""
        self._host.set_reference(np.asarray(tau, dtype=float))

    # Python -> loop.
    def post(
        self,
        X_WT0: np.ndarray | None = None,
        V_WT0: np.ndarray | None = None,
        A_WT0: np.ndarray | None = None,
        q_joint0: float | None = None,
        qd_joint0: float | None = None,
        stop: bool = False,
        **gains: np.ndarray | float,
    ) -> None:
        """Posts to the loop, applied at the next tick: target pose X_WT0 (4, 4), twist
        V_WT0 (6,) [m/s; rad/s], acceleration A_WT0 (6,) [m/s^2; rad/s^2], PD-joint target
        q_joint0 [rad], qd_joint0 [rad/s], impedance gains Md, Bd, Kd, Md_rot, Bd_rot, Kd_rot
        ((3, 3) or a scalar times I; kg, N s/m, N/m, kg m^2, N m s/rad, N m/rad), and a stop request
        (sticky: kStopRequested). Everything is validated first (ValueError: nothing posted);
        what is not given keeps its last posted value."""
        self._host.post(X_WT0, V_WT0, A_WT0, q_joint0, qd_joint0, gains, stop)

    def enable_teleop(
        self,
        receiver,
        X_world_master: np.ndarray,
        X_start: np.ndarray,
        yaw_start: float,
        estimator,
        mapping,
        sensor_period: float,
        grace: float,
    ) -> None:
        """Teleoperation in the loop (impedance only): each tick reads the master's stream
        on ``receiver``'s socket (a :class:`telesar.hw.master_stream.MasterReceiver`, which
        Python then no longer polls; its limits and stale time) and runs the C++ teleop
        tick: X_world_master (4, 4) the master frame in the slave's world, X_start (4, 4) the
        tool's pose and yaw_start [rad] the shoulder yaw at the start, ``estimator`` and
        ``mapping`` (telesar.teleop SwivelEstimator / SwivelMapping or PaperMapping, or None),
        the elbow sensor's period [s], and ``grace`` [s] before a silent stream is a fault."""
        ENGAGE_TIME, FEEDFORWARD_HZ, YAW_FILTER_HZ = teleop_defaults()

        self._host.enable_teleop(
            receiver._socket.fileno(), receiver.stale_after, grace, X_world_master,
            ENGAGE_TIME, FEEDFORWARD_HZ, YAW_FILTER_HZ, sensor_period, X_start, yaw_start,
            estimator.core, None if mapping is None else mapping.core, receiver.limits,
        )  # fmt: skip

    def enable_bilateral(
        self,
        link,
        settings: dict,
        X_world_master: np.ndarray,
        X_start: np.ndarray,
        yaw_start: float,
        estimator,
        mapping,
        sensor_period: float,
        grace: float,
        stale_after: float,
    ) -> None:
        """Bilateral teleoperation in the loop (impedance only; docs/bilateral.md): each tick
        reads the master's link packets on ``link``'s socket (a
        :class:`telesar.bilateral.link.UdpLink` of the slave side, connected to the master;
        Python then no longer polls it, its limits apply), runs the C++ teleop tick on them
        (the engagement blend, the elbow sensor's yaw: as :meth:`enable_teleop`) and sends the
        slave's packet back. ``settings``: how the slave takes the master's packets and the
        delay's method, {twist_gain, wrench_gain, tdpa, wave}
        (:func:`telesar.bilateral.control.host_link_settings` makes them: the host holds no
        bilateral parameter of its own); ``stale_after`` [s] without a valid packet (after
        ``grace``) is the master_stale fault (telesar/host/host_teleop.hpp)."""
        ENGAGE_TIME, FEEDFORWARD_HZ, YAW_FILTER_HZ = teleop_defaults()
        self._host.enable_bilateral(
            link.fileno(), stale_after, grace, X_world_master, ENGAGE_TIME, FEEDFORWARD_HZ,
            YAW_FILTER_HZ, sensor_period, X_start, yaw_start, estimator.core,
            None if mapping is None else mapping.core, settings["twist_gain"],
            settings["wrench_gain"], link.limits, settings["tdpa"], settings["wave"],
        )  # fmt: skip

    @property
    def link(self) -> dict | None:
        """The loop's bilateral link counts {accepted, resyncs, rejected, sent, unsent,
        send_failed} (bilateral; not while the thread runs)."""
        return self._host.link

    @property
    def master(self) -> dict | None:
        """The loop's master stream counts {accepted, resyncs, rejected} (teleop; not while
        the thread runs)."""
        return self._host.master

    # Loop -> Python.
    def records(self) -> np.ndarray:
        """Every record since the last call: a structured array (:func:`record_dtype`)."""
        columns = self._host.pop_records()
        out = np.zeros(len(columns["tick"]), dtype=self._dtype)
        for name, values in columns.items():
            out[name] = values
        return out

    def stats(self) -> dict:
        """Counters: ticks, drops (records lost to a full ring), rx, tx, tx_failed,
        read_errors, error_frames, bus_off, malformed, unexpected, overruns, gains_refused,
        max_work [s], max_lateness [s]."""
        return self._host.stats()

    @property
    def state(self) -> str:
        """The supervisor's state (not while the thread runs: read records then)."""
        return self._host.state

    @property
    def latched(self) -> list[str]:
        return fault_names(self._host.latched_bits)

    def safety(self) -> dict:
        """What the supervisor did (:meth:`telesar.ControlTick.summary`); not while the thread
        runs."""
        return self._host.safety()

    @property
    def braked(self) -> bool:
        return self._host.braked

    def drives(self) -> list[dict]:
        """Per drive: statusword, nmt, emergency (active), emergency_code (last)."""
        return self._host.drives()

    def close(self) -> None:
        self.stop()

    def __enter__(self) -> CppHost:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


class LockstepLoop:
    """The C++ host ticked from Python against lockstep simulated drives (``SocketDrives``):
    the tick interface of :class:`telesar.sim.ClosedLoop` (``tick(X_WT0)``, ``ticks``,
    ``controller``, ``plant``, ``saturated_ticks``: ticks that sent a torque at its limit)
    for experiments run through the C++ host."""

    def __init__(self, host: CppHost, drives, controller: ImpedanceController) -> None:
        self.host, self.drives, self.controller = host, drives, controller
        self.plant = host.arm  # the CanArm: what the experiment talks to is the CAN path
        self.ticks, self.saturated_ticks = 0, 0
        self.real_time_factor = float("nan")
        self._X_WT0 = None

    def tick(self, X_WT0: np.ndarray | None = None) -> np.ndarray:
        """One host tick, then the drives served (the plant steps); the target pose X_WT0
        (4, 4) posted if it changed (None: the loop's own target, e.g. the master's stream in
        teleoperation). Returns the tick's records (:func:`record_dtype`)."""
        if X_WT0 is not None and (self._X_WT0 is None or not np.array_equal(X_WT0, self._X_WT0)):
            self.host.post(X_WT0=X_WT0)
            self._X_WT0 = np.array(X_WT0)
        self.host.tick()
        self.drives.serve()
        self.ticks += 1
        records = self.host.records()
        limits = self.host.arm.arm.torque_limits * (1 - 1e-12)
        self.saturated_ticks += int(np.any(np.abs(records["tau_command"]) >= limits, axis=1).sum())
        return records

    @property
    def safety(self) -> dict:
        """What the host's supervisor did (:meth:`CppHost.safety`)."""
        return self.host.safety()


__all__ = ["STATES", "CppHost", "LockstepLoop", "fault_names", "record_dtype"]


def teleop_defaults() -> tuple[float, float, float]:
    """The C++ TeleopTick's engagement time [s], feed-forward and yaw filters [Hz]."""
    d = _core.TELEOP_DEFAULTS
    return d["engage_time"], d["feedforward_hz"], d["yaw_filter_hz"]
