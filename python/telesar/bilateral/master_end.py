"""The master's end of bilateral teleoperation over the link: a :class:`MasterDevice`, its
controller (:class:`telesar.bilateral.control.Side`, the master's role) and a UDP link to the
slave (the C++ host, ``telesar hw teleop --bilateral``).

Each tick: the device's reading; the slave's newest packet (or, while there is none or it is
stale, the master's own pose at rest: the master alone, rendering nothing); the slave's pose,
twist and wrench blended in over ``ENGAGE_TIME`` from the first fresh packet after any stale
period (minimum jerk, as the slave's target, from the master's own pose then: nothing jumps
when the two arms start apart, when the slave starts late or when it comes back); the torque
through the master's own safety supervisor (:class:`telesar._core.SafetySupervisor` on the
device's model: its joint limits, a bound on the torque's rate, and the slave's wrench checked
against ``force_transient``, so that a packet with an implausible force stops the master, which
holds and then brakes, as the slave's supervisor does) to the device;
this tick's packet (pose, twist, the operator's wrench on the handle, the elbow accelerometer)
to the slave. Run it lockstep from a loop (:meth:`MasterEnd.tick`) or in real time
(:meth:`MasterEnd.run`, a Python loop: it holds 1 kHz only as far as this machine lets it).
"""

from __future__ import annotations

import contextlib
import time

import numpy as np

import telesar._core as _core
from telesar.bilateral.channel import Network
from telesar.bilateral.control import Coupling, Packet, Side
from telesar.bilateral.link import MASTER_TO_SLAVE, UdpLink
from telesar.bilateral.wave import playout as wave_playout
from telesar.sim.robot import robot_plant
from telesar.teleop.master import master_calibration
from telesar.teleop.operator import minimum_jerk
from telesar.teleop.session import ENGAGE_TIME

STALE_AFTER = 0.1  # [s] without a slave packet: the master renders nothing
# What either end accepts of the other's tool position (the master stream's MasterLimits
# defaults; no workspace sphere: the link's poses are in the slave's world, not about the master).
LINK_LIMITS = {"max_jump": 0.5, "max_speed": 3.0}  # [m], [m/s]
REPLY_TIMEOUT = 1.0  # [s] lockstep: the host's reply not queued by then is taken as lost


def start_packet() -> Packet:
    """What a link end holds before its first packet (never used as a target: the ends wait
    for a packet, the C++ host for its grace period)."""
    return Packet(np.eye(4), np.zeros(6), np.zeros(6))


class MasterEnd:
    """``device`` (a MasterDevice), ``architecture`` (telesar.bilateral.control.ARCHITECTURES),
    the slave's address ``slave`` (host, port) and this end's ``local`` one; ``coupling`` as
    :class:`Side`'s; ``friction``: the joint friction the rendering modes compensate (None: the
    device model's); ``delay_ticks``: its readings' delay (the disturbance observer's);
    ``network``: emulated at this end (telesar.bilateral.link.UdpLink); ``method``: the passivity
    control at the master's port (none, tdpa, wave; the slave's host its own); ``playout`` [s]
    the wave method's jitter margin (None: telesar.bilateral.wave.playout of ``network``);
    ``limits``: the master's :class:`telesar._core.SafetyLimits` (None: the device model's
    defaults, whose ``force_transient`` bounds the slave's wrench it renders)."""

    def __init__(self, device, architecture: str, slave: tuple[str, int],
                 local: tuple[str, int] = ("127.0.0.1", 0), coupling: Coupling | None = None,
                 friction: np.ndarray | None = None, delay_ticks: int = 0,
                 network: Network | None = None, method: str = "none",
                 playout: float | None = None,
                 limits: _core.SafetyLimits | None = None) -> None:  # fmt: skip
        self.device, self.dt = device, float(device.dt)
        self.supervisor = _core.SafetySupervisor(device.arm, self.dt, limits)
        margin = wave_playout(network) if playout is None else playout
        self.side = Side(device.arm, device.wrist_sensor, "pseudo_inverse", "master", architecture,
                         coupling or Coupling(), dt=self.dt, delay_ticks=delay_ticks,
                         friction=friction, method=method, playout=margin)  # fmt: skip
        reading = device.read()
        self.X_start = device.arm.tool_pose(reading.q)
        self.alone = Packet(self.X_start, np.zeros(6), np.zeros(6))
        self.link = UdpLink(MASTER_TO_SLAVE, self.alone, local, slave, connect=True,
                            limits=LINK_LIMITS, network=network)  # fmt: skip
        self.sent = 0  # datagrams the last tick put on the wire
        self.ticks = 0
        self.stale_ticks = 0  # ticks rendered without a fresh slave packet
        # The engagement: since when [s] (None: not engaged) and the blend's start pose.
        self.engaged_at: float | None = None
        self.engagements = 0  # how many times the slave was blended in
        self._X_from = self.X_start
        self._F_slave = np.zeros(6)  # the slave's wrench this tick renders (zero when stale)

    @property
    def address(self) -> tuple[str, int]:
        return self.link.address

    def _slave(self, t: float, X_W: np.ndarray) -> Packet:
        """The slave's packet blended in from the start (or the master alone when stale)."""
        latest = self.link.poll(t)
        # The waves as they came (their own transform is passive: neither blended nor dropped).
        waves = {"E_in": latest.E_in, "W": latest.W, "timestamp": latest.timestamp}
        if self.link.end.stale(t, STALE_AFTER):
            self.stale_ticks += 1
            self.engaged_at = None
            self._F_slave = np.zeros(6)
            return Packet(X_W, np.zeros(6), np.zeros(6), **waves)
        self._F_slave = latest.F
        if self.engaged_at is None:  # fresh after none or a stale period: blend in from here
            self.engaged_at, self._X_from = t, X_W
            self.engagements += 1
        s = float(minimum_jerk(np.array(min((t - self.engaged_at) / ENGAGE_TIME, 1.0))))
        X = _core.slerp_blend(self._X_from, latest.X, s)
        return Packet(X, s * latest.V, s * latest.F, **waves)

    def tick(self, t: float) -> np.ndarray:
        """One period at this end's time t [s]: the torque (dof,) [N m] written to the device."""
        r = self.device.read()
        X_W = self.device.arm.tool_pose(r.q)
        other = self._slave(t, X_W)
        tau = self.side.torque(r.q, r.qd, r.wrench_S, other, now=t)
        # The supervisor: finite, bounded, rate-limited, or the stop's (no F/T staleness here).
        tau = self.supervisor.check(r.q, r.qd, tau, self._F_slave, sensor_age=-1)
        if self.supervisor.state == "disabled":  # stopped: the brakes hold, never zero torque
            self.device.brake()
        else:
            self.device.write(tau)
        V = self.device.arm.jacobian(r.q) @ r.qd
        elbow = np.asarray(self.device.elbow_accel(), dtype=float)
        packet = Packet(X_W, V, self.side.F_measured, elbow, self.side.E_in, self.side.W)
        self.sent = self.link.send(t, packet)
        self.ticks += 1
        return tau

    def run(self, duration: float, clock=time.monotonic, sleep=time.sleep) -> None:
        """Ticks at the device's period for ``duration`` [s] of ``clock``, then brakes."""
        start = clock()
        try:
            while (t := clock() - start) < duration:
                self.tick(t)
                sleep(max(0.0, (self.ticks * self.dt) - (clock() - start)))
        finally:
            self.device.brake()

    def sender(self, lockstep: bool = True):
        """``send(t) -> int`` for a host's loop: one tick at t [s], the datagrams it put on the
        wire; lockstep, after waiting for the host's reply to the last tick (queued over
        loopback, so every run is the same; one that never comes is lost, as over a network)."""

        def send(t: float) -> int:
            if lockstep and self.ticks:
                with contextlib.suppress(TimeoutError):
                    self.link.wait(REPLY_TIMEOUT)
            self.tick(t)
            return self.sent

        return send

    def close(self) -> None:
        self.link.close()

    def __enter__(self) -> MasterEnd:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def simulated_master(
    architecture: str,
    slave: tuple[str, int],
    scenario: str = "free",
    profile: str = "ideal",
    control_rate: float = 1000.0,
    local: tuple[str, int] = ("127.0.0.1", 0),
    network: Network | None = None,
    method: str = "none",
    playout: float | None = None,
) -> MasterEnd:
    """A :class:`MasterEnd` on a :class:`telesar.bilateral.device.SimulatedMaster` (the
    bundled arm's master frame; the operator's intended motion that of ``scenario``'s, in free
    space), linked from ``local`` to the slave at ``slave`` (host, port), over ``network``
    emulated at this end (None: as it is)."""
    from telesar.bilateral.device import SimulatedMaster
    from telesar.bilateral.grasp import HandGrasp
    from telesar.bilateral.scenarios import intention
    from telesar.models.robots import robot

    bundled = robot("telesar")
    calibration = master_calibration(bundled, robot_plant(bundled, profile, control_rate))
    plan = intention(scenario, 1.0 / control_rate)
    device = SimulatedMaster(profile, control_rate, plan, HandGrasp(), calibration)
    # The ideal profile's plant has no joint friction: its compensation would be active.
    friction = None if device.plant.profile.friction else np.zeros(device.arm.dof)
    return MasterEnd(device, architecture, slave, local, friction=friction,
                     delay_ticks=device.plant.profile.delay_ticks, network=network,
                     method=method, playout=playout)  # fmt: skip
