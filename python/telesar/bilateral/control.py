"""The master's and the slave's controllers of each bilateral architecture (docs/bilateral.md).

Each side runs on its own arm and sensor and knows of the other side only what the link carries
(:class:`Packet`: pose, twist and measured wrench, a control period old):

- ``unilateral``: the slave's impedance target is the master's pose (the paper's system); the
  master compensates its own gravity and renders nothing.
- ``force_reflecting``: the slave as in unilateral; the master adds J^T of the slave's measured
  wrench (``force_scale`` of it) to its gravity compensation.
- ``impedance_bilateral``: both arms one virtual tool of the paper's Md, Bd, driven by
  F_h + F_e and coupled on their difference by Kc, Bc: the C++ impedance controller with the
  other arm's pose as target pose, Bc / (Bd + Bc) of its twist as target twist, gains
  (Md, Bd + Bc, Kc) and the other side's wrench as the target wrench F_WT0.

Friction and model errors are left to the impedance controller's momentum observer; the
master's rendering modes compensate their model's joint friction (Coulomb, smoothed over
``FRICTION_SPEED``) instead.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

import telesar._core as _core
from telesar.bilateral.passivity import METHODS, Tdpa
from telesar.bilateral.wave import WAVE_PLAYOUT, Wave
from telesar.control import DEFAULT_GAINS, OBSERVER_GAIN, ImpedanceController

ARCHITECTURES = ("unilateral", "force_reflecting", "impedance_bilateral")
GAINS = {k: float(np.asarray(v).flat[0]) for k, v in DEFAULT_GAINS.items()}  # the paper's
# [rad/s] the speed over which the friction compensation reaches full: its slope F_c / speed
# must stay below what the plant's friction and the grasp's damping absorb (at 0.02 rad/s the
# realistic handle held a sustained 1.8 Hz, 0.4 mm limit cycle in free space; at 0.05 none,
# 0.004 mm, for 1 % more of the operator's effort)
FRICTION_SPEED = 0.05


@dataclass(frozen=True)
class Packet:
    """What one side sends the other each period, world frame: the tool's (handle's) pose
    X (4, 4), twist V (6,) [m/s; rad/s] and measured external wrench F (6,) [N; N m about it];
    from the master, the operator's elbow accelerometer f_elbow (3,) [m/s^2, its sensor frame]
    (zeros from the slave, or from a master without the sensor); the energy E_in (2,) [J] the
    sender's port has put into the link, translation and rotation (the time-domain passivity
    approach, or the waves' energy; zeros without either); W (6,) the integral of the waves
    sent (wave variables; zeros without); the sender's timestamp [s] of a received one."""

    X: np.ndarray
    V: np.ndarray
    F: np.ndarray
    f_elbow: np.ndarray = field(default_factory=lambda: np.zeros(3))
    E_in: np.ndarray = field(default_factory=lambda: np.zeros(2))  # [J] translation, rotation
    W: np.ndarray = field(default_factory=lambda: np.zeros(6))  # the waves' integral [u; w]
    timestamp: float | None = None  # [s] when it was sent, the sender's clock (None: not sent)


@dataclass(frozen=True)
class Coupling:
    """The coupling of the two arms' difference (impedance_bilateral). With the paper's
    Md = 1.5 kg, Bd = 30 N s/m the defaults put the difference mode at sqrt(2 Kc / Md) =
    40 rad/s with damping ratio (Bd + 2 Bc) / (2 sqrt(2 Kc Md)) = 1.0 (docs/bilateral.md)."""

    Kc: float = 1200.0  # [N/m]
    Bc: float = 45.0  # [N s/m]
    Kc_rot: float = 20.0  # [N m/rad]
    Bc_rot: float = 0.8  # [N m s/rad]

    def __post_init__(self) -> None:
        for name in ("Kc", "Bc", "Kc_rot", "Bc_rot"):
            value = getattr(self, name)
            if not (np.isfinite(value) and value > 0):
                raise ValueError(f"{name} must be finite and > 0, got {value}")


def impedance_gains(coupling: Coupling | None = None) -> dict:
    """The impedance controller's gains of either arm in impedance_bilateral: the paper's Md,
    Bd + Bc, Kc (translation); Bd_rot + Bc_rot, Kc_rot (rotation)."""
    g, c = GAINS, coupling or Coupling()
    return {"Md": g["Md"], "Bd": g["Bd"] + c.Bc, "Kd": c.Kc, "Bd_rot": g["Bd_rot"] + c.Bc_rot,
            "Kd_rot": c.Kc_rot}  # fmt: skip


def follower_gains(stiffness: float) -> dict:
    """A following slave's translational impedance at ``stiffness`` Kd [N/m] (finite, > 0), its
    damping Bd at the paper's damping ratio (Bd / (2 sqrt(Kd Md)) = 0.71); rotation as the
    paper's. At 1.5 kN/m: Bd = 67 N s/m, the stiff position follower of the delay literature."""
    if isinstance(stiffness, bool) or not (np.isfinite(stiffness) and stiffness > 0):
        raise ValueError(f"slave_stiffness must be finite and > 0 [N/m], got {stiffness!r}")
    g = GAINS
    return {"Kd": float(stiffness), "Bd": g["Bd"] * float(np.sqrt(stiffness / g["Kd"]))}


def slave_link_gains(architecture: str, coupling: Coupling | None = None) -> tuple:
    """How the slave takes the master's packet: (twist_gain (6,), wrench_gain), so that its
    target twist is twist_gain * V and its target wrench wrench_gain * F (telesar/host/
    host_teleop.hpp): Bc / (Bd + Bc) per part and 1 in impedance_bilateral, 1 and 0 where the
    slave follows the master."""
    if architecture not in ARCHITECTURES:
        raise ValueError(f"unknown architecture {architecture!r}; one of {ARCHITECTURES}")
    if architecture != "impedance_bilateral":
        return np.ones(6), 0.0
    g, c = GAINS, coupling or Coupling()
    trans, rot = c.Bc / (c.Bc + g["Bd"]), c.Bc_rot / (c.Bc_rot + g["Bd_rot"])
    return np.array([trans] * 3 + [rot] * 3), 1.0


def host_link_settings(
    architecture: str,
    coupling: Coupling | None = None,
    method: str = "none",
    gains: dict | None = None,
    playout: float = WAVE_PLAYOUT,
) -> dict:
    """What the C++ host's slave side of the link takes (:meth:`telesar.hw.cpp_host.CppHost.
    enable_bilateral`; telesar/host/host_teleop.hpp): {twist_gain (6,), wrench_gain} of
    :func:`slave_link_gains`, and the delay's method: ``tdpa`` (the passivity approach's
    settings, the reference modulated by the controller's Kd) or ``wave`` (force_reflecting: the
    wave impedance, the local coupling the controller's impedance, ``playout`` [s] the jitter
    margin), None otherwise; ``gains``: the controller's {Kd, Kd_rot, Bd, Bd_rot} (tdpa, wave)."""
    from telesar.bilateral import passivity as p
    from telesar.bilateral.wave import DRIFT_GAIN, WAVE_IMPEDANCE

    twist_gain, wrench_gain = slave_link_gains(architecture, coupling)
    if method in ("tdpa", "wave") and gains is None:
        raise ValueError(
            f"method {method!r} needs the controller's gains {{Kd, Kd_rot, Bd, Bd_rot}}"
        )
    tdpa = wave = None
    if method == "tdpa":
        tdpa = {"alpha_max": p.ALPHA_MAX, "band": p.BAND, "reserve": p.RESERVE,
                "stiffness": gains["Kd"], "reference_energy": p.REFERENCE_ENERGY,
                "drift_gain": p.DRIFT_GAIN}  # fmt: skip
    if method == "wave":
        if architecture != "force_reflecting":
            raise ValueError("method 'wave' needs architecture force_reflecting")
        g = gains
        wave = {"b": WAVE_IMPEDANCE, "K": (g["Kd"], g["Kd_rot"]), "B": (g["Bd"], g["Bd_rot"]),
                "drift_gain": DRIFT_GAIN, "playout": playout}  # fmt: skip
    return {"twist_gain": twist_gain, "wrench_gain": wrench_gain, "tdpa": tdpa, "wave": wave}


class Side:
    """One arm's controller: ``model`` (the controller's ArmModel, without the operator's
    hand), its ``wrist_sensor`` (the handle's or the wrist's), ``strategy`` ("pseudo_inverse"
    for the 6-DOF master, "shoulder_yaw_pd" for the slave, with ``pd_joint``), ``role``
    ("master" or "slave"), the architecture, coupling, ``force_scale`` (force reflecting),
    ``observer_gain`` [1/s] (None: off), the period ``dt`` [s] and the readings' delay;
    ``friction`` (dof,) [N m]: the joint friction the rendering master compensates (default:
    its model's; a frictionless plant, as the ideal profile's, needs zeros); ``method``: "none",
    "tdpa" (telesar.bilateral.passivity: its energy in the packets, its damping added) or "wave"
    (telesar.bilateral.wave, force_reflecting only: waves in the packets, the master rendering
    the wave's force, the slave's target moved by the wave); ``slave_stiffness`` [N/m]: a
    following slave's Kd (:func:`follower_gains`; None: the paper's 300 N/m); ``playout`` [s]
    the wave method's jitter margin (telesar.bilateral.wave.Wave)."""

    def __init__(self, model, wrist_sensor, strategy: str, role: str, architecture: str,
                 coupling: Coupling = Coupling(), force_scale: float = 1.0,
                 observer_gain: float | None = OBSERVER_GAIN, dt: float = 1e-3,
                 delay_ticks: int = 0, pd_joint: str | None = None,
                 friction: np.ndarray | None = None, method: str = "none",
                 slave_stiffness: float | None = None, playout: float = 0.0) -> None:  # fmt: skip
        if method not in METHODS:
            raise ValueError(f"unknown method {method!r}; one of {METHODS}")
        if architecture not in ARCHITECTURES:
            raise ValueError(f"unknown architecture {architecture!r}; one of {ARCHITECTURES}")
        if method == "wave" and architecture != "force_reflecting":
            raise ValueError(
                "method 'wave' recodes the force-reflecting link (pose forward, force "
                f"back): the architecture must be force_reflecting, got {architecture!r}"
            )
        if slave_stiffness is not None and architecture == "impedance_bilateral":
            raise ValueError("slave_stiffness is a following slave's (unilateral, force_"
                             "reflecting); impedance_bilateral's is its Coupling")  # fmt: skip
        if role not in ("master", "slave"):
            raise ValueError(f"role must be 'master' or 'slave', got {role!r}")
        if not (np.isfinite(force_scale) and force_scale >= 0):
            raise ValueError(f"force_scale must be finite and >= 0, got {force_scale}")
        self.model, self.sensor, self.role = model, wrist_sensor, role
        self.architecture, self.coupling, self.force_scale = architecture, coupling, force_scale
        # The master renders without target dynamics in the first two architectures.
        self.renders = role == "master" and architecture != "impedance_bilateral"
        joint = {} if pd_joint is None else {"pd_joint": pd_joint}
        self.controller = ImpedanceController(model, strategy, wrist_sensor=wrist_sensor, **joint)
        self.gains = dict(GAINS)  # the impedance this side's controller runs
        if architecture == "impedance_bilateral":
            self.gains |= impedance_gains(coupling)
        elif slave_stiffness is not None and role == "slave":
            self.gains |= follower_gains(slave_stiffness)
        if self.gains != GAINS:
            self.controller.set_impedance(**self.gains)
        self.twist_gain, self.wrench_gain = slave_link_gains(architecture, coupling)
        if observer_gain and not self.renders:
            self.controller.set_disturbance_observer(observer_gain, dt, delay_ticks)
        # TDPA: a side that follows the other's pose modulates its reference by its Kd.
        follows = None if self.renders else self.gains["Kd"]
        self.tdpa = Tdpa(dt, stiffness=follows) if method == "tdpa" else None
        self.wave = Wave(dt, playout=playout) if method == "wave" else None
        modelled = np.array([link.friction_loss for link in model.links])
        self.friction = modelled if friction is None else np.asarray(friction, dtype=float)
        if self.friction.shape != modelled.shape or not np.all(np.isfinite(self.friction)):
            raise ValueError(f"friction must be finite with shape {modelled.shape}")
        self.core = self._core_side()  # what each tick runs

    def torque(self, q, qd, wrench_S, other: Packet, q_joint0: float = 0.0,
               qd_joint0: float = 0.0, now: float | None = None) -> np.ndarray:  # fmt: skip
        """tau (dof,) [N m] from this side's reading (q, qd (dof,) [rad, rad/s], the raw
        sensor wrench_S (6,)) and the other side's last packet (its timestamp None: the start
        packet); ``q_joint0`` [rad] and ``qd_joint0`` [rad/s]: the PD joint's target and its
        rate (the slave's redundant joint, from the elbow sensor); ``now`` [s] the tick's time
        (the wave method's playout needs it); the wrench it measured in :attr:`F_measured`.
        The C++ side (:class:`telesar._core.BilateralSide`) computes it."""
        if self.wave is not None and now is None:
            raise ValueError("the wave method needs the tick's time: torque(..., now=t)")
        return self.core.torque(q, qd, wrench_S, other, q_joint0, qd_joint0,
                                0.0 if now is None else now)  # fmt: skip

    @property
    def F_measured(self) -> np.ndarray:
        """(6,) [N; N m] the last tick's estimate of the external wrench (the packet's)."""
        return self.core.F_measured

    @property
    def E_in(self) -> np.ndarray:
        """(2,) [J] the energy that has entered at this side's port (TDPA), or that of the waves
        it has sent (wave); zeros without either."""
        return self.core.E_in

    @property
    def W(self) -> np.ndarray:
        """(6,) the integral of the waves this side has sent (zeros without wave variables)."""
        return self.core.W

    def _core_side(self) -> _core.BilateralSide:
        """The C++ side over this side's controller (None where it renders), settings, TDPA
        ports and reference or wave side."""
        g = self.gains
        settings = {
            "reflects": self.architecture == "force_reflecting",
            "force_scale": self.force_scale,
            "friction": self.friction,
            "friction_speed": FRICTION_SPEED,
            "twist_gain": np.asarray(self.twist_gain, dtype=float),
            "wrench_gain": float(self.wrench_gain),
            "wave_K": np.array([g["Kd"], g["Kd_rot"]]),
            "wave_B": np.array([g["Bd"], g["Bd_rot"]]),
        }
        tdpa, wave = self.tdpa, self.wave
        return _core.BilateralSide(
            self.model,
            self.sensor,
            None if self.renders else self.controller,
            settings,
            None if tdpa is None else tuple(tdpa.ports),
            None if tdpa is None else tdpa.follower,
            None if wave is None else wave.side,
        )
