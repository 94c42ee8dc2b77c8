"""Type stubs of telesar._core, the C++ rigid-body core.

Conventions: world frame W; 6-vectors [linear; angular]; the Jacobian maps qd
to [tool-point velocity; angular velocity]; a wrench is [force [N]; torque
[N m] about the tool-site origin] exerted by the environment on the tool.
Inputs are array-likes of float; wrong shapes or non-finite values raise
ValueError naming the argument.
"""

from collections.abc import Sequence

import numpy as np
import numpy.typing as npt

ArrayLike = npt.ArrayLike
Array = npt.NDArray[np.float64]

MAX_DOF: int

def rotation_vector(R: ArrayLike) -> Array:
    """Rotation vector (3,) [rad] of a rotation matrix (3, 3): the log map of SO(3)."""

class Link:
    """One link of a serial arm and the hinge joint that moves it (SI units)."""

    joint_name: str
    X_PB: Array  # (4, 4) body frame in the parent's frame at q = q_ref
    axis_B: Array  # (3,) joint axis in the body frame (normalised by ArmModel)
    anchor_B: Array  # (3,) [m] joint position in the body frame
    q_ref: float  # [rad]
    mass: float  # [kg]
    com_B: Array  # (3,) [m]
    I_com_B: Array  # (3, 3) [kg m^2] about the com, body axes
    armature: float  # [kg m^2]
    damping: float  # [N m s/rad]
    friction_loss: float  # [N m]
    q_min: float  # [rad]
    q_max: float  # [rad]
    tau_max: float  # [N m]
    def __init__(self) -> None: ...

class ArmModel:
    """A serial arm of hinge joints with its own preallocated workspace."""

    def __init__(
        self, links: Sequence[Link], tool_link: int, X_BT: ArrayLike, gravity: ArrayLike
    ) -> None: ...
    @property
    def dof(self) -> int: ...
    @property
    def links(self) -> list[Link]: ...
    @property
    def tool_link(self) -> int: ...
    @property
    def X_BT(self) -> Array: ...  # (4, 4) tool in its link's body frame
    @property
    def gravity(self) -> Array: ...  # (3,) [m/s^2]
    @property
    def joint_names(self) -> list[str]: ...
    @property
    def lower_limits(self) -> Array: ...  # (dof,) [rad]
    @property
    def upper_limits(self) -> Array: ...  # (dof,) [rad]
    @property
    def torque_limits(self) -> Array: ...  # (dof,) [N m]
    @property
    def armature(self) -> Array: ...  # (dof,) [kg m^2]
    @property
    def damping(self) -> Array: ...  # (dof,) [N m s/rad]
    @property
    def friction_loss(self) -> Array: ...  # (dof,) [N m]
    def tool_pose(self, q: ArrayLike) -> Array:
        """X_WT (4, 4): pose of the tool in the world for q (dof,) [rad]."""
    def link_poses(self, q: ArrayLike) -> Array:
        """X_WB (dof, 4, 4): pose of every link's body frame in the world."""
    def jacobian(self, q: ArrayLike) -> Array:
        """J_WT (6, dof): qd -> [tool-point velocity [m/s]; angular velocity [rad/s]]."""
    def jacobian_dot_qdot(self, q: ArrayLike, qd: ArrayLike) -> Array:
        """(dJ_WT/dt) qd (6,) [m/s^2; rad/s^2], so that acceleration = J qdd + Jdot qd."""
    def inverse_dynamics(
        self, q: ArrayLike, qd: ArrayLike, qdd: ArrayLike, f_ext: ArrayLike | None = None
    ) -> Array:
        """tau (dof,) [N m] = M qdd + V + G + armature qdd - J_WT^T f_ext (eq. 1)."""
    def gravity_torques(self, q: ArrayLike) -> Array:
        """G(q) (dof,) [N m]."""
    def mass_matrix(self, q: ArrayLike) -> Array:
        """M(q) + diag(armature) (dof, dof) [kg m^2], as mj_fullM."""
