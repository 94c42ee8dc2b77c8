"""The MuJoCo slave arm as a plant: torques in, sensor readings out.

The controller sees only what sensors give: joint encoders (optionally
quantised, velocity from encoder differences through a low-pass filter), the
wrist force/torque sensor (optionally noisy) and all of it optionally some
ticks late. Torques are held over a control period (zero-order hold) while
MuJoCo integrates at the profile's finer timestep.

Threads: the plant's methods may be called from several threads (they take turns), but not
while the C++ loop (:mod:`telesar.sim.rollout`) runs on it: they, and ``data`` and
``sensors``, then raise RuntimeError; :meth:`MujocoArm.snapshot` reads the state meanwhile.
(A reference to ``data`` kept from before the run is not guarded: MuJoCo functions on it
while the loop runs crash the interpreter.)
"""

from __future__ import annotations

import math
import numbers
import threading
import warnings

import mujoco
import numpy as np

import telesar._core as _core
from telesar.arm import ArmReading
from telesar.data import SCENE_XML
from telesar.model import ArmModel
from telesar.sim.actuators import as_torque_motors, replaced_line
from telesar.sim.guard import Snapshot, Turn, diverged_message
from telesar.sim.pace import Pace
from telesar.sim.profiles import Profile, apply_profile, get_profile
from telesar.wrist_sensor import sensor_slices, wrist_sensor_from_mujoco

BRAKE_SOLREF = (0.004, 1.0)  # [s], damping ratio: a gripping brake's constraint
BRAKE_SOLIMP = (0.9999, 0.9999, 0.001, 0.5, 2.0)
# MuJoCo's checks in mj_step, whose failure resets the mjData (time to 0): here an error.
_DIVERGED = ("mjWARN_BADQPOS", "mjWARN_BADQVEL", "mjWARN_BADQACC")
# Called with every new MujocoArm: a viewer (telesar.viewer.watch) attaches to the newest.
PLANT_CREATED: list = []


class MujocoArm:
    """The bundled arm (or any MJCF arm with a wrist F/T sensor) simulated under a profile.

    The arm interface every backend implements: ``read()`` a timestamped
    :class:`ArmReading`, ``write(tau)`` torques for the next control period,
    ``enable()``, ``brake()`` (drives off, every joint's brake grips: the arm is held,
    never left to fall under zero torque). The joint brakes are dry friction of
    ``brake_torque`` [N m] (default twice the torque limit) at the joint.

    Args:
        profile: "ideal", "realistic" or a :class:`Profile`.
        control_rate: [Hz] control ticks per second; a whole number of physics steps each.
        xml: the MJCF scene, a path or a ``mujoco.MjSpec`` (e.g.
            :func:`telesar.models.openarm.openarm_spec`); the controller's model (``arm``,
            ``wrist_sensor``) is built from the nominal model, the plant from it with the
            profile applied.
    """

    def __init__(
        self,
        profile: str | Profile = "ideal",
        control_rate: float = 1000.0,
        xml: str | mujoco.MjSpec = str(SCENE_XML),
        tool_site: str = "tool",
        sensor_site: str = "ft_sensor",
    ) -> None:
        if isinstance(control_rate, bool) or not isinstance(control_rate, numbers.Real):
            kind = type(control_rate).__name__
            raise TypeError(f"control_rate must be a number [Hz], got {kind}")
        if not (math.isfinite(control_rate) and control_rate > 0):
            raise ValueError(f"control_rate must be a finite number > 0 [Hz], got {control_rate}")
        self._lock = threading.RLock()  # one thread at a time in the plant's methods
        self._loop = None  # the C++ loop (rollout.Rollout) running on the plant, if any
        self._diverged: str | None = None  # the error since the simulation diverged
        self.profile = get_profile(profile)
        spec = xml if isinstance(xml, mujoco.MjSpec) else mujoco.MjSpec.from_file(str(xml))
        nominal = spec.compile()
        self.arm = ArmModel.from_mujoco(nominal, tool_site)
        self.wrist_sensor = wrist_sensor_from_mujoco(nominal, sensor_site, tool_site)
        self.model = spec.compile()
        # The controllers command torques: servos become motors (said so), never fed a torque.
        self.actuation = as_torque_motors(self.model, self.arm.torque_limits)
        if self.actuation:
            line = replaced_line(spec.modelname, self.actuation)
            warnings.warn(line, UserWarning, stacklevel=2)
        apply_profile(self.model, self.profile)
        self._data = mujoco.MjData(self.model)
        substeps = round(1.0 / (control_rate * self.model.opt.timestep))
        if not (
            control_rate > 0
            and substeps >= 1
            and abs(substeps * self.model.opt.timestep * control_rate - 1.0) < 1e-9
        ):
            raise ValueError(
                f"control period 1/{control_rate} s is not a whole number of physics steps "
                f"of {self.model.opt.timestep} s"
            )
        self.substeps = substeps
        self.dt = substeps * self.model.opt.timestep  # [s] control period
        self._force, self._torque = sensor_slices(self.model, sensor_site)
        self._tool = self.model.site(tool_site).id
        self._hand = int(self.model.site_bodyid[self._tool])
        self._pushed_torque = np.zeros(3)  # [N m] of the last push
        self._dofs = [int(self.model.jnt_dofadr[j]) for j in range(self.model.njnt)]
        self._rng = np.random.default_rng(self.profile.seed + 1000)
        self._warnings = [getattr(mujoco.mjtWarning, w) for w in _DIVERGED]
        p = self.profile
        self.noise_std = np.array([p.ft_force_noise] * 3 + [p.ft_torque_noise] * 3)  # [N, N m]
        alpha = (
            1.0
            if p.velocity_filter_hz == 0
            else 1.0 - np.exp(-2 * np.pi * p.velocity_filter_hz * self.dt)
        )
        self._sensors = _core.SensorModel(
            self.arm.dof,
            p.encoder_counts_per_rev,
            p.velocity_from_encoders,
            float(alpha),
            p.delay_ticks,
            self.dt,
        )
        self._friction = self.model.dof_frictionloss.copy()  # the profile's, brakes released
        self._solref, self._solimp = self.model.dof_solref.copy(), self.model.dof_solimp.copy()
        self.brake_torque = 2.0 * self.arm.torque_limits  # [N m] per joint
        self.enabled = True
        self.xml = xml if isinstance(xml, mujoco.MjSpec) else str(xml)  # a viewer's scene
        self._pace = Pace()
        self.reset(np.zeros(self.arm.dof))
        for hook in list(PLANT_CREATED):
            hook(self)

    @property
    def pace(self) -> float:
        """Simulated seconds per wall second of the runs on the plant, its steps and the C++
        loop's (0, the default: as fast as possible; a viewer sets 1)."""
        return self._pace.factor

    @pace.setter
    def pace(self, factor: float) -> None:
        self._pace.factor = factor

    @property
    def data(self) -> mujoco.MjData:
        """The plant's mjData; RuntimeError while the C++ loop runs on it."""
        with Turn(self, "data"):
            return self._data

    @property
    def sensors(self) -> _core.SensorModel:
        """The plant's sensor model; RuntimeError while the C++ loop runs on it."""
        with Turn(self, "sensors"):
            return self._sensors

    def reset(self, q: np.ndarray, qd: np.ndarray | None = None) -> None:
        """Puts the arm at q (dof,) [rad] with velocity qd (default 0), time 0, no external
        force, held: the motors apply the torque that keeps this state (gravity, within their
        bounds) until the first command, as a real arm's brakes hold it before its first tick.
        The first reading is of that held arm: the F/T sensor reads no force at rest."""
        with Turn(self, "reset"):
            d = self._data
            mujoco.mj_resetData(self.model, d)
            d.qpos[:] = q
            d.qvel[:] = 0.0 if qd is None else qd
            mujoco.mj_forward(self.model, d)
            # qacc = 0 without constraints: ctrl = bias - passive, clamped to the motors' range.
            hold = d.qfrc_bias - d.qfrc_passive
            lo, hi = self.model.actuator_ctrlrange.T
            limited = self.model.actuator_ctrllimited.astype(bool)
            d.ctrl[:] = np.where(limited, np.clip(hold, lo, hi), hold)
            mujoco.mj_forward(self.model, d)
            self._sensors.reset(d.qpos, d.qvel)
            self._diverged = None

    @property
    def time(self) -> float:
        """[s] simulated time."""
        with Turn(self, "time"):
            return float(self._data.time)

    def snapshot(self) -> Snapshot:
        """A copy of the true state, also while the C++ loop runs (then the state it
        published at its last tick's read): for a viewer in another thread."""
        with self._lock:
            if self._loop is not None:
                return self._loop.snapshot()
            d = self._data
            mujoco.mj_kinematics(self.model, d)  # the tool pose of qpos (as mj_forward gives)
            X_WT = np.eye(4)
            X_WT[:3, :3] = d.site_xmat[self._tool].reshape(3, 3)
            X_WT[:3, 3] = d.site_xpos[self._tool]
            return Snapshot(float(d.time), 0, d.qpos.copy(), d.qvel.copy(), X_WT)

    def read(self) -> ArmReading:
        """The reading of this tick, ``delay_ticks`` old (the oldest available at start).

        The sensors see the state now (the torque of the last tick still applied) through
        the profile's :class:`telesar.sim.SensorModel`; the F/T noise comes from the plant's seeded
        generator, one (6,) sample per reading.
        """
        with Turn(self, "read"):
            d = self._data
            mujoco.mj_forward(self.model, d)
            wrench = np.concatenate([d.sensordata[self._force], d.sensordata[self._torque]])
            t, q, qd, wrench_S, tau = self._sensors.sense(
                float(d.time), d.qpos, d.qvel, wrench, self.draw_noise(1)[0], d.actuator_force
            )
            return ArmReading(t, q, qd, wrench_S, tau)

    def draw_noise(self, ticks: int) -> np.ndarray:
        """(ticks, 6) [N; N m] F/T noise samples, one row per reading, from the seeded generator."""
        with Turn(self, "draw_noise"):
            return self._rng.normal(0.0, self.noise_std, size=(ticks, 6))

    def step(self, tau: np.ndarray) -> None:
        """Applies joint torques tau (dof,) [N m] for one control period.

        Raises TypeError for a dtype that is not a real number, ValueError (sending nothing) if
        tau is masked, of another shape, not finite or beyond the torque limits;
        RuntimeError if the simulation diverges (where MuJoCo warns and resets its mjData,
        which it is left in: time goes back to 0), and from then on until :meth:`reset`.
        """
        # The core's boundary rule: real numbers only, unmasked, of the shape, finite.
        tau = _core.real_array(tau, "tau", (self.arm.dof,))
        if np.any(np.abs(tau) > self.arm.torque_limits * (1 + 1e-12)):
            raise ValueError("tau exceeds the torque limits")
        with Turn(self, "step"):
            d = self._data
            d.ctrl[:] = tau if self.enabled else 0.0
            counts = [d.warning[self._warnings[k]].number for k in range(3)]
            for _ in range(self.substeps):
                t = float(d.time)
                mujoco.mj_step(self.model, d)
                for k, w in enumerate(self._warnings):
                    if d.warning[w].number != counts[k]:
                        text = mujoco.mju_warningText(w, d.warning[w].lastinfo)
                        self._diverged = diverged_message(t, text)
                        raise RuntimeError(self._diverged)
            now = float(d.time)
        self._pace.wait(now)  # outside the plant's lock: a viewer reads it meanwhile

    def write(self, tau: np.ndarray) -> None:
        """The arm interface's name for :meth:`step`: torques for one control period."""
        self.step(tau)

    def enable(self) -> None:
        """Drives on, brakes released: written torques are applied."""
        with Turn(self, "enable"):
            self.enabled = True
            self.set_brakes(np.zeros(self.arm.dof, dtype=bool))

    def brake(self) -> None:
        """Drives off, every brake grips, until :meth:`enable`; the period still passes."""
        with Turn(self, "brake"):
            self.enabled = False
            self.set_brakes(np.ones(self.arm.dof, dtype=bool))
            self.step(np.zeros(self.arm.dof))

    def set_brakes(self, engaged: np.ndarray) -> None:
        """Joint brakes (dof,) bool: an engaged one holds its joint with ``brake_torque``."""
        engaged = np.asarray(engaged, dtype=bool)
        if engaged.shape != (self.arm.dof,):
            raise ValueError(f"engaged must have shape ({self.arm.dof},)")
        dofs = np.array(self._dofs[: self.arm.dof])
        m = self.model
        with Turn(self, "set_brakes"):
            rows = self.brake_rows(engaged)
            m.dof_frictionloss[dofs] = rows[:, 0]
            m.dof_solref[dofs] = rows[:, 1:3]
            m.dof_solimp[dofs] = rows[:, 3:]

    def brake_rows(self, engaged: np.ndarray) -> np.ndarray:
        """(dof, 8): each joint's frictionloss, solref (2) and solimp (5) with its brake
        ``engaged`` (dof,) or released; the C++ loop engages the brakes with these rows."""
        dofs = np.array(self._dofs[: self.arm.dof])
        friction = self._friction[dofs]
        # A gripping brake is a stiff constraint (creep < 0.1 mm in 3 s at the tool).
        return np.column_stack([
            np.where(engaged, np.maximum(self.brake_torque, friction), friction),
            np.where(engaged[:, None], BRAKE_SOLREF, self._solref[dofs]),
            np.where(engaged[:, None], BRAKE_SOLIMP, self._solimp[dofs]),
        ])  # fmt: skip

    @property
    def brakes(self) -> np.ndarray:
        """(dof,) bool: which brakes grip."""
        dofs = self._dofs[: self.arm.dof]
        with Turn(self, "brakes"):
            return self.model.dof_frictionloss[dofs] > self._friction[dofs]

    def push(self, force_W: np.ndarray, torque_W: np.ndarray | None = None) -> None:
        """Applies a force (3,) [N] at the tool point, and a torque (3,) [N m] (default none),
        world frame, until changed."""
        force_W = np.asarray(force_W, dtype=float)
        torque_W = np.zeros(3) if torque_W is None else np.asarray(torque_W, dtype=float)
        if force_W.shape != (3,) or torque_W.shape != (3,):
            raise ValueError("force_W and torque_W must have shape (3,)")
        if not (np.all(np.isfinite(force_W)) and np.all(np.isfinite(torque_W))):
            raise ValueError("force_W and torque_W must be finite")
        with Turn(self, "push"):
            d = self._data
            r = d.site_xpos[self._tool] - d.xipos[self._hand]
            d.xfrc_applied[self._hand, :3] = force_W
            d.xfrc_applied[self._hand, 3:] = _cross(r, force_W) + torque_W
            self._pushed_torque = torque_W.copy()

    def applied_wrench(self) -> np.ndarray:
        """(6,) the wrench applied by ``push`` [N; N m about the tool point], world frame."""
        with Turn(self, "applied_wrench"):
            force = self._data.xfrc_applied[self._hand, :3]
            return np.concatenate([force, self._pushed_torque])

    def tool_position(self) -> np.ndarray:
        """(3,) [m] true tool position (the plant's, not the controller's estimate)."""
        with Turn(self, "tool_position"):
            return self._data.site_xpos[self._tool].copy()

    def tool_rotation(self) -> np.ndarray:
        """(3, 3) true tool orientation in the world."""
        with Turn(self, "tool_rotation"):
            return self._data.site_xmat[self._tool].reshape(3, 3).copy()

    def tool_velocity(self) -> np.ndarray:
        """(3,) [m/s] true tool velocity: MuJoCo's site Jacobian times qvel, summed joint by joint
        in the order the C++ loop sums it (the same bits, where a matrix product might not be)."""
        jacp = np.zeros((3, self.model.nv))
        with Turn(self, "tool_velocity"):
            mujoco.mj_jacSite(self.model, self._data, jacp, None, self._tool)
            v = np.zeros(3)
            for c, qd in enumerate(self._data.qvel):
                v += jacp[:, c] * qd
            return v


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """a x b of two (3,) vectors: np.cross's arithmetic without its axis handling (about 80 us
    a call, the largest single cost of a bilateral run's tick)."""
    return np.array(
        [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
    )
