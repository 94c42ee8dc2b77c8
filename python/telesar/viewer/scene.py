"""The display model of the slave arm: the bundled scene, a draggable target and the overlays.

:class:`ArmScene` owns an MjModel and an MjData of its own, never the physics loop's: the viewer
draws them, the mouse writes into them, and the caller reads back what the user did. In MuJoCo's
viewer a double-click selects a body and Ctrl+right-drag pulls it:

- on the target marker (the mocap body ``telesar_target``) the drag moves it:
  :meth:`ArmScene.target` is its pose;
- on a body of the arm the drag is a spring force in ``data.xfrc_applied``:
  :meth:`ArmScene.perturbation` is that wrench, for the physics loop to apply.

Overlay colours: measured external force orange (an arrow from the tool, :data:`FORCE_SCALE`),
the theory's tool position light blue, the controller's target yellow with red/green/blue axes.
"""

from __future__ import annotations

import mujoco
import numpy as np

from telesar.data import SCENE_XML

TARGET_BODY = "telesar_target"  # the mocap body of the draggable target marker
FORCE_SCALE = 0.02  # [m/N] arrow length per newton of the external force
FORCE_RGBA = (1.0, 0.45, 0.0, 1.0)  # orange: the measured external force
THEORY_RGBA = (0.1, 0.7, 1.0, 0.8)  # light blue: the theory's predicted tool position
TARGET_RGBA = (1.0, 0.9, 0.1, 0.9)  # yellow: the controller's target position
MARKER_RGBA = (0.2, 0.9, 0.3, 0.35)  # translucent green: the draggable target marker
AXES_RGBA = ((0.9, 0.1, 0.1, 1.0), (0.1, 0.8, 0.1, 1.0), (0.1, 0.3, 0.9, 1.0))  # x, y, z


def default_camera(scene: ArmScene | None = None) -> mujoco.MjvCamera:
    """A free camera on the arm, the forearm across the view (azimuth 120 deg, elevation -15
    deg): on the bundled arm in its Fig. 4 posture, looking at [0.15, -0.2, 1.1] m from 1.2 m;
    with a ``scene``, looking at the middle of its arm (its first joint to the tool, as the
    scene stands) from 2.6 arm lengths (at least 1 m)."""
    camera = mujoco.MjvCamera()
    camera.type = mujoco.mjtCamera.mjCAMERA_FREE
    camera.lookat[:], camera.distance = (0.15, -0.2, 1.1), 1.2
    if scene is not None and scene.model.njnt:
        base = scene.data.xanchor[0]
        tool = scene.tool_pose()[:3, 3]
        camera.lookat[:] = 0.5 * (base + tool)
        camera.distance = max(1.0, 2.6 * float(np.linalg.norm(tool - base)))
    camera.azimuth, camera.elevation = 120.0, -15.0
    return camera


def _pose(pos: np.ndarray, mat: np.ndarray) -> np.ndarray:
    """A (4, 4) homogeneous pose of a position (3,) and a rotation (9,) or (3, 3)."""
    X = np.eye(4)
    X[:3, :3], X[:3, 3] = np.reshape(mat, (3, 3)), pos
    return X


class ArmScene:
    """The arm of ``xml`` with a target marker at the tool's initial pose, and its own MjData.

    ``dof`` joints [rad] come first in qpos. lite: no shadows and no floor reflection (2.7x the
    frames per second on software OpenGL, Mesa llvmpipe). Call its methods and the view's from
    one thread.
    """

    def __init__(
        self,
        xml: str | mujoco.MjSpec = str(SCENE_XML),
        tool_site: str = "tool",
        *,
        lite: bool = False,
    ) -> None:
        # The scene plus a mocap body: a translucent sphere (r 25 mm) and 60 mm axes, no contact.
        spec = xml.copy() if isinstance(xml, mujoco.MjSpec) else mujoco.MjSpec.from_file(str(xml))
        marker = spec.worldbody.add_body(name=TARGET_BODY, mocap=True)
        no_contact = {"contype": 0, "conaffinity": 0, "group": 1}
        marker.add_geom(
            type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[0.025, 0, 0], rgba=MARKER_RGBA, **no_contact
        )
        for axis, rgba in zip(np.eye(3), AXES_RGBA, strict=True):
            marker.add_geom(
                type=mujoco.mjtGeom.mjGEOM_CAPSULE,
                size=[0.003, 0, 0],
                fromto=[0, 0, 0, *(0.06 * axis)],
                rgba=rgba,
                **no_contact,
            )
        self.model = spec.compile()
        if lite:
            self.model.light_castshadow[:] = 0
            self.model.mat_reflectance[:] = 0.0
        self.data = mujoco.MjData(self.model)
        self.dof = self.model.nq
        # The tool site, the marker's mocap index and its geoms' opacity (set_target(None)).
        self._tool = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_SITE, tool_site)
        if self._tool < 0:
            sites = [self.model.site(i).name for i in range(self.model.nsite)]
            raise ValueError(f"unknown tool site '{tool_site}'; the model has {sites}")
        body = self.model.body(TARGET_BODY)
        self._mocap = int(body.mocapid[0])
        self._marker_body = body.id
        self._marker_geoms = np.flatnonzero(self.model.geom_bodyid == body.id)
        self._marker_alpha = self.model.geom_rgba[self._marker_geoms, 3].copy()
        mujoco.mj_forward(self.model, self.data)
        self.set_target(self.tool_pose())

    def set_state(self, q: np.ndarray, qd: np.ndarray | None = None) -> None:
        """Joints q (dof,) [rad] and velocities qd (dof,) [rad/s] (zero if None), then
        mj_forward."""
        self.data.qpos[: self.dof] = q
        self.data.qvel[: self.dof] = 0.0 if qd is None else qd
        mujoco.mj_forward(self.model, self.data)

    def tool_pose(self) -> np.ndarray:
        """X_WT (4, 4) of the tool site at the current state, world frame [m]."""
        return _pose(self.data.site_xpos[self._tool], self.data.site_xmat[self._tool])

    def set_target(self, X_WT0: np.ndarray | None) -> None:
        """Puts the target marker at X_WT0 (4, 4) [m] (world); None hides it."""
        alpha = self._marker_alpha if X_WT0 is not None else 0.0
        self.model.geom_rgba[self._marker_geoms, 3] = alpha
        if X_WT0 is not None:
            X_WT0 = np.asarray(X_WT0, dtype=float)
            self.data.mocap_pos[self._mocap] = X_WT0[:3, 3]
            mujoco.mju_mat2Quat(self.data.mocap_quat[self._mocap], X_WT0[:3, :3].reshape(9))
            mujoco.mj_kinematics(self.model, self.data)

    def target(self) -> np.ndarray:
        """X_WT0 (4, 4) [m] of the target marker (world), where the user dragged it."""
        mat = np.zeros(9)
        mujoco.mju_quat2Mat(mat, self.data.mocap_quat[self._mocap])
        return _pose(self.data.mocap_pos[self._mocap], mat)

    def perturbation(self) -> tuple[int, np.ndarray] | None:
        """The body of the arm the user pulls (its index, the same in the scene's MJCF: the
        marker is the last body) and its wrench (6,) [N; N m] (world frame, at the body's centre
        of mass, as ``data.xfrc_applied``); None when no body of the arm is pulled."""
        arm = self.data.xfrc_applied[: self._marker_body]
        pulled = np.flatnonzero(np.any(arm != 0.0, axis=1))
        if pulled.size == 0:
            return None
        body = int(pulled[0])
        return body, self.data.xfrc_applied[body].copy()

    def apply_perturbation(self, pert: mujoco.MjvPerturb) -> None:
        """What the viewer's sync does with the mouse's perturbation, headless: clears
        xfrc_applied, moves a dragged mocap body (mjv_applyPerturbPose) and writes the spring
        force on a pulled body (mjv_applyPerturbForce)."""
        self.data.xfrc_applied[:] = 0.0
        mujoco.mjv_applyPerturbPose(self.model, self.data, pert, 0)
        mujoco.mjv_applyPerturbForce(self.model, self.data, pert)
        mujoco.mj_kinematics(self.model, self.data)  # the marker drawn where it was dragged

    def pullable(self) -> list[str]:
        """The bodies of the arm a pull can move: those a joint moves (not the marker)."""
        m = self.model
        return [m.body(b).name for b in range(1, self._marker_body) if m.body_weldid[b] != 0]

    def check_pull(self, body: str) -> None:
        """ValueError unless ``body`` is one a pull moves (:meth:`pullable`), naming those."""
        if body not in self.pullable():
            known = body in self._names()
            why = "is not a body of the arm that a joint moves" if known else "is not in the scene"
            raise ValueError(f"--pull: body {body!r} {why}: pull one of {self.pullable()}")

    def _names(self) -> list[str]:
        return [self.model.body(b).name for b in range(self.model.nbody)]

    def drag(self, pert: mujoco.MjvPerturb, body: str, delta_W: np.ndarray) -> None:
        """Scripts a Ctrl+right-drag into ``pert``: selects ``body`` at its origin (as a
        double-click, mjv_initPerturb seen from the scene's :func:`default_camera`) and moves
        the grab point by delta_W (3,) [m] (world), as mjv_movePerturb does when the mouse
        moves."""
        scn = mujoco.MjvScene(self.model, maxgeom=self.model.ngeom + 100)
        mujoco.mjv_updateScene(
            self.model,
            self.data,
            mujoco.MjvOption(),
            None,
            default_camera(self),
            mujoco.mjtCatBit.mjCAT_ALL,
            scn,
        )
        pert.select, pert.localpos[:] = self.model.body(body).id, 0.0
        mujoco.mjv_initPerturb(self.model, self.data, scn, pert)
        pert.active = mujoco.mjtPertBit.mjPERT_TRANSLATE
        pert.refpos[:] += delta_W
        pert.refselpos[:] += delta_W

    def overlays(
        self,
        scn: mujoco.MjvScene,
        *,
        F_ext_WT: np.ndarray | None = None,
        p_WT: np.ndarray | None = None,
        p_theory: np.ndarray | None = None,
        X_WT0: np.ndarray | None = None,
    ) -> int:
        """Appends to scn, world frame [m]: the force of F_ext_WT (6,) [N; N m] as an orange
        arrow from p_WT (3,) (the tool site if None), FORCE_SCALE long per newton (not drawn
        below 0.01 N; the torque is not drawn); p_theory (3,) as a light-blue sphere (r 12 mm);
        X_WT0 (4, 4) as a yellow sphere (r 8 mm) with 80 mm red/green/blue axes. Returns the
        geoms added; ValueError, nothing added, when scn has no room for them all."""
        # Count first: all or nothing.
        force = None if F_ext_WT is None else np.asarray(F_ext_WT, dtype=float)[:3]
        draw_force = force is not None and np.linalg.norm(force) >= 0.01
        need = int(draw_force) + int(p_theory is not None) + 4 * int(X_WT0 is not None)
        if scn.ngeom + need > scn.maxgeom:
            raise ValueError(
                f"the scene holds {scn.ngeom} of its {scn.maxgeom} geoms: "
                f"no room for {need} overlays"
            )
        # The force arrow from the tool.
        if draw_force:
            start = self.data.site_xpos[self._tool] if p_WT is None else np.asarray(p_WT, float)
            _arrow(scn, start, start + FORCE_SCALE * force, 0.008, FORCE_RGBA)
        # The theory's tool position.
        if p_theory is not None:
            _sphere(scn, np.asarray(p_theory, dtype=float), 0.012, THEORY_RGBA)
        # The controller's target: a sphere and its axes.
        if X_WT0 is not None:
            X_WT0 = np.asarray(X_WT0, dtype=float)
            _sphere(scn, X_WT0[:3, 3], 0.008, TARGET_RGBA)
            for axis, rgba in zip(X_WT0[:3, :3].T, AXES_RGBA, strict=True):
                _arrow(scn, X_WT0[:3, 3], X_WT0[:3, 3] + 0.08 * axis, 0.004, rgba)
        return need


def _sphere(scn: mujoco.MjvScene, pos: np.ndarray, radius: float, rgba) -> None:
    """One sphere geom at pos (3,) [m], radius [m], appended to scn."""
    geom = scn.geoms[scn.ngeom]
    mujoco.mjv_initGeom(
        geom,
        mujoco.mjtGeom.mjGEOM_SPHERE,
        np.full(3, radius),
        pos,
        np.eye(3).reshape(9),
        np.asarray(rgba, dtype=np.float32),
    )
    geom.category = mujoco.mjtCatBit.mjCAT_DECOR
    scn.ngeom += 1


def _arrow(scn: mujoco.MjvScene, start: np.ndarray, end: np.ndarray, width: float, rgba) -> None:
    """One arrow geom from start (3,) to end (3,) [m], shaft width [m], appended to scn."""
    geom = scn.geoms[scn.ngeom]
    mujoco.mjv_initGeom(
        geom,
        mujoco.mjtGeom.mjGEOM_ARROW,
        np.zeros(3),
        np.zeros(3),
        np.eye(3).reshape(9),
        np.asarray(rgba, dtype=np.float32),
    )
    mujoco.mjv_connector(geom, mujoco.mjtGeom.mjGEOM_ARROW, width, start, end)
    geom.category = mujoco.mjtCatBit.mjCAT_DECOR
    scn.ngeom += 1
