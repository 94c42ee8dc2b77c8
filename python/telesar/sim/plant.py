"""The MuJoCo slave arm as a plant: torques in, sensor readings out.

The controller sees only what sensors give: joint encoders (optionally
quantised, velocity from encoder differences through a low-pass filter), the
wrist force/torque sensor (optionally noisy) and all of it optionally some
ticks late. Torques are held over a control period (zero-order hold) while
MuJoCo integrates at the profile's finer timestep.
"""

from __future__ import annotations

import mujoco
import numpy as np

from telesar import _core
from telesar.arm import ArmReading
from telesar.model import ArmModel
from telesar.models import SCENE_XML
from telesar.sim.profiles import Profile, apply_profile, get_profile
from telesar.wrist_sensor import sensor_slices, wrist_sensor_from_mujoco

BRAKE_SOLREF = (0.004, 1.0)  # [s], damping ratio: a gripping brake's constraint
BRAKE_SOLIMP = (0.9999, 0.9999, 0.001, 0.5, 2.0)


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
        xml: the MJCF scene; the controller's model (``arm``, ``wrist_sensor``) is built
            from the nominal file, the plant from it with the profile applied.
    """

    def __init__(
        self,
        profile: str | Profile = "ideal",
        control_rate: float = 1000.0,
        xml: str = str(SCENE_XML),
        tool_site: str = "tool",
        sensor_site: str = "ft_sensor",
    ) -> None:
        self.profile = get_profile(profile)
        nominal = mujoco.MjModel.from_xml_path(xml)
        self.arm = ArmModel.from_mujoco(nominal, tool_site)
        self.wrist_sensor = wrist_sensor_from_mujoco(nominal, sensor_site, tool_site)
        self.model = mujoco.MjModel.from_xml_path(xml)
        apply_profile(self.model, self.profile)
        self.data = mujoco.MjData(self.model)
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
        self._dofs = [int(self.model.jnt_dofadr[j]) for j in range(self.model.njnt)]
        self._rng = np.random.default_rng(self.profile.seed + 1000)
        p = self.profile
        self.noise_std = np.array([p.ft_force_noise] * 3 + [p.ft_torque_noise] * 3)  # [N, N m]
        alpha = (
            1.0
            if p.velocity_filter_hz == 0
            else 1.0 - np.exp(-2 * np.pi * p.velocity_filter_hz * self.dt)
        )
        self.sensors = _core.SensorModel(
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
        self.reset(np.zeros(self.arm.dof))

    def reset(self, q: np.ndarray, qd: np.ndarray | None = None) -> None:
        """Puts the arm at q (dof,) [rad] with velocity qd (default 0), time 0, no force."""
        mujoco.mj_resetData(self.model, self.data)
        self.data.qpos[:] = q
        self.data.qvel[:] = 0.0 if qd is None else qd
        mujoco.mj_forward(self.model, self.data)
        self.sensors.reset(self.data.qpos, self.data.qvel)

    @property
    def time(self) -> float:
        return float(self.data.time)

    def read(self) -> ArmReading:
        """The reading of this tick, ``delay_ticks`` old (the oldest available at start).

        The sensors see the state now (the torque of the last tick still applied) through
        the profile's :class:`telesar.sim.SensorModel`; the F/T noise comes from the plant's seeded
        generator, one (6,) sample per reading.
        """
        mujoco.mj_forward(self.model, self.data)
        wrench = np.concatenate(
            [self.data.sensordata[self._force], self.data.sensordata[self._torque]]
        )
        t, q, qd, wrench_S, tau = self.sensors.sense(
            self.time,
            self.data.qpos,
            self.data.qvel,
            wrench,
            self.draw_noise(1)[0],
            self.data.actuator_force,
        )
        return ArmReading(t, q, qd, wrench_S, tau)

    def draw_noise(self, ticks: int) -> np.ndarray:
        """(ticks, 6) [N; N m] F/T noise samples, one row per reading, from the seeded generator."""
        return self._rng.normal(0.0, self.noise_std, size=(ticks, 6))

    def step(self, tau: np.ndarray) -> None:
        """Applies joint torques tau (dof,) [N m] for one control period.

        Raises ValueError, sending nothing, if tau is not finite or exceeds the torque limits.
        """
        tau = np.asarray(tau, dtype=float)
        if tau.shape != (self.arm.dof,):
            raise ValueError(f"tau must have shape ({self.arm.dof},), got {tau.shape}")
        if not np.all(np.isfinite(tau)):
            raise ValueError("tau must be finite")
        if np.any(np.abs(tau) > self.arm.torque_limits * (1 + 1e-12)):
            raise ValueError("tau exceeds the torque limits")
        self.data.ctrl[:] = tau if self.enabled else 0.0
        for _ in range(self.substeps):
            mujoco.mj_step(self.model, self.data)

    def write(self, tau: np.ndarray) -> None:
        """The arm interface's name for :meth:`step`: torques for one control period."""
        self.step(tau)

    def enable(self) -> None:
        """Drives on, brakes released: written torques are applied."""
        self.enabled = True
        self.set_brakes(np.zeros(self.arm.dof, dtype=bool))

    def brake(self) -> None:
        """Drives off, every brake grips, until :meth:`enable`; the period still passes."""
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
        m.dof_frictionloss[dofs] = np.where(
            engaged, np.maximum(self.brake_torque, self._friction[dofs]), self._friction[dofs]
        )
        # A gripping brake is a stiff constraint (creep < 0.1 mm in 3 s at the tool).
        m.dof_solref[dofs] = np.where(engaged[:, None], BRAKE_SOLREF, self._solref[dofs])
        m.dof_solimp[dofs] = np.where(engaged[:, None], BRAKE_SOLIMP, self._solimp[dofs])

    @property
    def brakes(self) -> np.ndarray:
        """(dof,) bool: which brakes grip."""
        dofs = self._dofs[: self.arm.dof]
        return self.model.dof_frictionloss[dofs] > self._friction[dofs]

    def push(self, force_W: np.ndarray) -> None:
        """Applies a force (3,) [N] (world frame) at the tool point until changed."""
        r = self.data.site_xpos[self._tool] - self.data.xipos[self._hand]
        self.data.xfrc_applied[self._hand, :3] = force_W
        self.data.xfrc_applied[self._hand, 3:] = np.cross(r, force_W)

    def applied_wrench(self) -> np.ndarray:
        """(6,) the wrench applied by ``push`` [N; N m about the tool point], world frame."""
        return np.concatenate([self.data.xfrc_applied[self._hand, :3], np.zeros(3)])

    def tool_position(self) -> np.ndarray:
        """(3,) [m] true tool position (the plant's, not the controller's estimate)."""
        return self.data.site_xpos[self._tool].copy()

    def tool_rotation(self) -> np.ndarray:
        """(3, 3) true tool orientation in the world."""
        return self.data.site_xmat[self._tool].reshape(3, 3).copy()

    def tool_velocity(self) -> np.ndarray:
        """(3,) [m/s] true tool velocity."""
        jacp = np.zeros((3, self.model.nv))
        mujoco.mj_jacSite(self.model, self.data, jacp, None, self._tool)
        return jacp @ self.data.qvel
