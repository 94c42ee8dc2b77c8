"""Type stubs of telesar._core, the C++ rigid-body core.

Conventions: world frame W; 6-vectors [linear; angular]; the Jacobian maps qd
to [tool-point velocity; angular velocity]; a wrench is [force [N]; torque
[N m] about the tool-site origin] exerted by the environment on the tool (the
external one: F_ext_WT). Inputs are array-likes of float; wrong shapes or non-finite values raise
ValueError naming the argument.
"""

from __future__ import annotations

import collections.abc
import typing

import numpy
import numpy.typing

__all__: list[str] = [
    "ArmModel",
    "BilateralSide",
    "CanHost",
    "Channel",
    "ControlTick",
    "FAULTS",
    "GravityCompensation",
    "GravityStep",
    "ImpedanceController",
    "ImpedanceStep",
    "Link",
    "MASTER_PACKET_SIZE",
    "MASTER_REJECTS",
    "MAX_DOF",
    "MasterReceiver",
    "PaperMapping",
    "PassivityPort",
    "PushingHand",
    "Redundancy",
    "SafetyLimits",
    "SafetySupervisor",
    "SensorModel",
    "SimulatedOperator",
    "SwivelEstimator",
    "SwivelGeometry",
    "SwivelMapping",
    "TeleopTick",
    "TickResult",
    "TrackingFilter",
    "WavePort",
    "WaveSide",
    "WristSensor",
    "YawMapping",
    "elbow_on_circle",
    "encode_master_packet",
    "minimum_jerk",
    "open_socketcan",
    "read_arm_file",
    "real_array",
    "rotation_vector",
    "run_teleop",
    "slerp_blend",
    "swivel_angle",
]

class BilateralSide:
    """
    One side's controller of the bilateral loop (telesar/bilateral_side.hpp): the
    one implementation the Python loop (telesar.bilateral.control.Side), the C++ loop
    and the host run; its controller, ports, reference and wave side used in place.
    """
    def __init__(
        self,
        model: ArmModel,
        sensor: WristSensor,
        controller: ImpedanceController,
        settings: dict,
        ports: typing.Any,
        reference: PassiveReference,
        wave: WaveSide,
    ) -> None: ...
    def torque(
        self,
        q: typing.Any,
        qd: typing.Any,
        wrench_S: typing.Any,
        other: typing.Any,
        q_joint0: typing.SupportsFloat | typing.SupportsIndex = 0.0,
        qd_joint0: typing.SupportsFloat | typing.SupportsIndex = 0.0,
        now: typing.SupportsFloat | typing.SupportsIndex = 0.0,
    ) -> numpy.typing.NDArray[numpy.float64]:
        """
        tau (dof,) [N m] from this side's reading and the other side's last packet `other` (a
        telesar.bilateral.control.Packet; its timestamp None: the start packet), the PD joint's
        target q_joint0 [rad], qd_joint0 [rad/s], the tick's time now [s].
        """
    @property
    def E_in(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        (2,) [J] the energy its port (TDPA) or its waves put into the link
        """
    @property
    def F_measured(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        (6,) [N; N m] the wrench the last tick measured (the packet's)
        """
    @property
    def W(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        (6,) the integral of the waves it sent
        """
    @property
    def dof(self) -> int: ...

def cia402_controlword_sdo(controlword: int) -> bytes:
    """
    The expedited SDO download of the controlword (0x6040:00), 8 bytes.
    """

def cia402_drive_fault(statusword: int, expect_enabled: bool) -> bool:
    """
    A drive fault in the statusword: its fault bit, or, expect_enabled, not 'operation enabled'.
    """

def cia402_encode_tpdo1(
    statusword: int,
    per_mille: int,
) -> bytes:
    """
    A drive's TPDO1: statusword, torque actual [per mille].
    """

def cia402_encode_tpdo2(
    position: int,
    velocity: int,
) -> bytes:
    """
    A drive's TPDO2: position and velocity actual [counts].
    """

def cia402_rpdo1(
    controlword: int,
    tau: typing.SupportsFloat | typing.SupportsIndex,
    nm_per_mille: typing.SupportsFloat | typing.SupportsIndex,
) -> bytes:
    """
    RPDO1's 4 bytes: the controlword and the target torque tau [N m] in per mille of
    nm_per_mille (rounded half to even, saturated to int16).
    """

def cia402_tpdo1(
    data: bytes, nm_per_mille: typing.SupportsFloat | typing.SupportsIndex
) -> tuple[int, float]:
    """
    (statusword, measured torque [N m]) of a TPDO1.
    """

def cia402_tpdo2(
    data: bytes,
    rad_per_count: typing.SupportsFloat | typing.SupportsIndex,
    rad_s_per_unit: typing.SupportsFloat | typing.SupportsIndex,
    zero_offset: typing.SupportsFloat | typing.SupportsIndex,
) -> tuple[float, float]:
    """
    (q [rad], qd [rad/s]) of a TPDO2.
    """

class ControlTick:
    """
    One control tick, the same in every loop: the reading -> the controller -> the
    SafetySupervisor -> the torque to send, or None: brake the arm (the supervisor is
    disabled; zero torque is never sent into an enabled drive). A non-finite reading
    never reaches the controller. The first tick's rate limit starts from the gravity
    torque at the first finite reading unless the supervisor has a reference. The
    controller and supervisor are referenced (kept alive), not copied.
    """
    @typing.overload
    def __init__(self, controller: ImpedanceController, supervisor: SafetySupervisor) -> None: ...
    @typing.overload
    def __init__(self, controller: GravityCompensation, supervisor: SafetySupervisor) -> None: ...
    @typing.overload
    def __init__(self, supervisor: SafetySupervisor) -> None:
        """
        No controller: supervise() only (a torque computed elsewhere).
        """
    def restart(
        self,
        q: typing.Any,
        qd: typing.Any,
        wrench_S: typing.Any,
        *,
        external: collections.abc.Sequence[str] = [],
        feedback_age: int = 0,
        sensor_age: int = 0,
    ) -> bool:
        """
        After a stop, the arm enabled again: the reading checked, the supervisor reset if it
        shows no fault, the rate limit started from the gravity torque at q. False while a
        stopping fault is active (nothing reset); True at once if there was no stop.
        """
    def set_reference(self, tau: typing.Any) -> None:
        """
        The torque (dof,) [N m] the rate limit starts from (the brakes holding it).
        """
    def step(
        self,
        q: typing.Any,
        qd: typing.Any,
        wrench_S: typing.Any,
        X_WT0: typing.Any = None,
        V_WT0: typing.Any = None,
        A_WT0: typing.Any = None,
        q_joint0: typing.SupportsFloat | typing.SupportsIndex = 0.0,
        qd_joint0: typing.SupportsFloat | typing.SupportsIndex = 0.0,
        *,
        external: collections.abc.Sequence[str] = [],
        feedback_age: int = 0,
        sensor_age: int = 0,
    ) -> numpy.typing.NDArray[numpy.float64] | None:
        """
        One tick from the reading q, qd (dof,) [rad, rad/s], wrench_S (6,) [N; N m] (sensor axes)
        towards the target (as ImpedanceController.step_from_sensor; ignored by gravity
        compensation). external: fault names from the bus or loop; feedback_age, sensor_age as
        in SafetySupervisor.check. Returns the torque (dof,) [N m] to send, or None: brake.
        """
    def summary(self) -> dict:
        """
        What the supervisor did: {state, latched (fault names), events (the first latch of
        each, as SafetySupervisor.events), rate_limited_ticks, clamped_ticks}.
        """
    def supervise(
        self,
        q: typing.Any,
        qd: typing.Any,
        tau: typing.Any,
        F_ext_WT: typing.Any,
        *,
        external: collections.abc.Sequence[str] = [],
        feedback_age: int = 0,
        sensor_age: int = 0,
    ) -> numpy.typing.NDArray[numpy.float64] | None:
        """
        The tick's second half for a torque tau (dof,) [N m] computed elsewhere, with the
        wrench F_ext_WT (6,) [N; N m] (W) it measured: the torque to send, or None: brake.
        """
    @property
    def clamped_ticks(self) -> int:
        """
        Ticks whose command the supervisor clamped to the torque limits.
        """
    @property
    def last(self) -> TickResult: ...
    @property
    def rate_limited_ticks(self) -> int:
        """
        Ticks whose command the supervisor rate-limited (torque_rate_max).
        """
    @property
    def ticks(self) -> int:
        """
        step() and supervise() calls since construction.
        """

def damiao_decode_feedback(
    data: bytes,
    p_max: typing.SupportsFloat | typing.SupportsIndex,
    v_max: typing.SupportsFloat | typing.SupportsIndex,
    t_max: typing.SupportsFloat | typing.SupportsIndex,
) -> tuple[int, int, float, float, float, int, int]:
    """
    (motor_id, state, p [rad], v [rad/s], tau [N m], t_mos, t_rotor [degC]) of a feedback frame.
    """

def damiao_decode_mit(
    data: bytes,
    p_max: typing.SupportsFloat | typing.SupportsIndex,
    v_max: typing.SupportsFloat | typing.SupportsIndex,
    t_max: typing.SupportsFloat | typing.SupportsIndex,
) -> tuple[float, float, float, float, float]:
    """
    (p [rad], v [rad/s], kp, kd, tau [N m]) of a MIT command as the motor reads it.
    """

def damiao_drive_fault(state: int, expect_enabled: bool) -> bool:
    """
    A motor fault in its state: a fault code (>= 0x8), or, expect_enabled, not enabled.
    """

def damiao_encode_mit(
    p: typing.SupportsFloat | typing.SupportsIndex,
    v: typing.SupportsFloat | typing.SupportsIndex,
    kp: typing.SupportsFloat | typing.SupportsIndex,
    kd: typing.SupportsFloat | typing.SupportsIndex,
    tau: typing.SupportsFloat | typing.SupportsIndex,
    p_max: typing.SupportsFloat | typing.SupportsIndex,
    v_max: typing.SupportsFloat | typing.SupportsIndex,
    t_max: typing.SupportsFloat | typing.SupportsIndex,
) -> bytes:
    """
    A MIT command's 8 bytes (each value clamped to its range and truncated).
    """

def damiao_encode_torque(
    tau: typing.SupportsFloat | typing.SupportsIndex,
    p_max: typing.SupportsFloat | typing.SupportsIndex,
    v_max: typing.SupportsFloat | typing.SupportsIndex,
    t_max: typing.SupportsFloat | typing.SupportsIndex,
) -> bytes:
    """
    A pure-torque MIT command: p = v = kp = kd = 0, t_ff the grid point nearest tau [N m].
    """

def damiao_float_to_uint(
    x: typing.SupportsFloat | typing.SupportsIndex,
    x_min: typing.SupportsFloat | typing.SupportsIndex,
    x_max: typing.SupportsFloat | typing.SupportsIndex,
    bits: int,
) -> int:
    """
    The host's map: x clamped to [x_min, x_max], scaled to 2^bits - 1, truncated.
    """

def damiao_torque_code(
    tau: typing.SupportsFloat | typing.SupportsIndex,
    p_max: typing.SupportsFloat | typing.SupportsIndex,
    v_max: typing.SupportsFloat | typing.SupportsIndex,
    t_max: typing.SupportsFloat | typing.SupportsIndex,
) -> int:
    """
    The 12-bit code of the torque grid point nearest tau [N m] (clamped to +-t_max).
    """

def damiao_uint_to_float(
    u: int,
    x_min: typing.SupportsFloat | typing.SupportsIndex,
    x_max: typing.SupportsFloat | typing.SupportsIndex,
    bits: int,
) -> float:
    """
    The inverse map: u / (2^bits - 1) of the range.
    """

def encode_ft_frame(counts: collections.abc.Sequence[int], big_endian: bool) -> bytes:
    """
    An F/T frame of 3 int16 counts.
    """

def ft_frame(
    data: bytes, scale: typing.SupportsFloat | typing.SupportsIndex, big_endian: bool
) -> numpy.typing.NDArray[numpy.float64]:
    """
    (3,) the frame's 3 int16 counts times scale [N or N m per count].
    """

def grasp_wrench(
    K: typing.SupportsFloat | typing.SupportsIndex,
    B: typing.SupportsFloat | typing.SupportsIndex,
    K_rot: typing.SupportsFloat | typing.SupportsIndex,
    B_rot: typing.SupportsFloat | typing.SupportsIndex,
    X_intended: typing.Any,
    V_intended: typing.Any,
    X_handle: typing.Any,
    V_handle: typing.Any,
) -> numpy.typing.NDArray[numpy.float64]:
    """
    (6,) [N; N m about the handle point] the grasp's wrench on the handle, world: a spring K and
    damper B toward the intended pose and twist, K_rot, B_rot in rotation (the simulated operator's).
    """

class GravityCompensation:
    """
    Hand guiding: gravity torques less joint damping, clamped to the torque limits;
    the wrist sensor's external wrench (hand removed) for the supervisor.
    """
    def __init__(self, arm: ArmModel, damping: typing.SupportsFloat | typing.SupportsIndex) -> None:
        """
        damping [N m s/rad]: finite and >= 0 (ValueError otherwise).
        """
    def set_wrist_sensor(self, sensor: WristSensor) -> None: ...
    def step_from_sensor(
        self, q: typing.Any, qd: typing.Any, wrench_S: typing.Any
    ) -> numpy.typing.NDArray[numpy.float64]:
        """
        tau (dof,) [N m] from q, qd (dof,) and the raw wrist reading wrench_S (6,) [N; N m].
        """
    @property
    def damping(self) -> float:
        """
        [N m s/rad]
        """
    @property
    def has_wrist_sensor(self) -> bool: ...
    @property
    def last(self) -> GravityStep: ...

class GravityStep:
    """
    What one gravity-compensation tick computed (a copy).
    """
    @property
    def F_ext_WT(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        (6,) [N; N m about the tool] in W: the measured external wrench (zero without a sensor)
        """
    @property
    def finite(self) -> bool: ...
    @property
    def saturated(self) -> numpy.typing.NDArray[numpy.bool]:
        """
        (dof,) bool: clamped to the torque limit
        """
    @property
    def tau(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        (dof,) [N m]
        """

class Link:
    """
    One link of a serial arm and the hinge joint that moves it (SI units).
    """

    joint_name: str
    def __getstate__(
        self,
    ) -> tuple[
        str,
        typing.Annotated[numpy.typing.NDArray[numpy.float64], "[4, 4]"],
        typing.Annotated[numpy.typing.NDArray[numpy.float64], "[3, 1]"],
        typing.Annotated[numpy.typing.NDArray[numpy.float64], "[3, 1]"],
        float,
        float,
        typing.Annotated[numpy.typing.NDArray[numpy.float64], "[3, 1]"],
        typing.Annotated[numpy.typing.NDArray[numpy.float64], "[3, 3]"],
        float,
        float,
        float,
        float,
        float,
        float,
    ]: ...
    def __init__(self) -> None: ...
    def __setstate__(self, arg0: tuple) -> None: ...
    @property
    def I_com_B(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[3, 3]"]:
        """
        (3, 3) [kg m^2] inertia about the com, body axes
        """
    @I_com_B.setter
    def I_com_B(
        self, arg0: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[3, 3]"]
    ) -> None: ...
    @property
    def X_PB(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[4, 4]"]:
        """
        (4, 4) pose of the body frame in its parent's frame at q = q_ref
        """
    @X_PB.setter
    def X_PB(self, arg1: typing.Any) -> None: ...
    @property
    def anchor_B(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[3, 1]"]:
        """
        (3,) [m] joint position in the body frame
        """
    @anchor_B.setter
    def anchor_B(
        self, arg0: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[3, 1]"]
    ) -> None: ...
    @property
    def armature(self) -> float:
        """
        [kg m^2] reflected rotor inertia
        """
    @armature.setter
    def armature(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None: ...
    @property
    def axis_B(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[3, 1]"]:
        """
        (3,) joint axis in the body frame
        """
    @axis_B.setter
    def axis_B(
        self, arg0: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[3, 1]"]
    ) -> None: ...
    @property
    def com_B(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[3, 1]"]:
        """
        (3,) [m] centre of mass in the body frame
        """
    @com_B.setter
    def com_B(
        self, arg0: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[3, 1]"]
    ) -> None: ...
    @property
    def damping(self) -> float:
        """
        [N m s/rad] viscous friction
        """
    @damping.setter
    def damping(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None: ...
    @property
    def friction_loss(self) -> float:
        """
        [N m] Coulomb friction
        """
    @friction_loss.setter
    def friction_loss(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None: ...
    @property
    def mass(self) -> float:
        """
        [kg]
        """
    @mass.setter
    def mass(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None: ...
    @property
    def q_max(self) -> float:
        """
        [rad]
        """
    @q_max.setter
    def q_max(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None: ...
    @property
    def q_min(self) -> float:
        """
        [rad]
        """
    @q_min.setter
    def q_min(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None: ...
    @property
    def q_ref(self) -> float:
        """
        [rad] joint angle at which the body is at X_PB
        """
    @q_ref.setter
    def q_ref(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None: ...
    @property
    def tau_max(self) -> float:
        """
        [N m] torque bound |tau| <= tau_max
        """
    @tau_max.setter
    def tau_max(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None: ...

class ArmModel:
    """
    A serial arm of hinge joints: the C++ ArmModel (its constants) together with its own
    ArmData (the workspace its methods write).
    """
    def __getstate__(
        self,
    ) -> tuple[
        list[Link],
        int,
        typing.Annotated[numpy.typing.NDArray[numpy.float64], "[4, 4]"],
        numpy.typing.NDArray[numpy.float64],
    ]: ...
    def __init__(
        self,
        links: collections.abc.Sequence[Link],
        tool_link: int,
        X_BT: typing.Any,
        gravity: typing.Any,
    ) -> None: ...
    def __setstate__(self, arg0: tuple) -> None: ...
    def gravity_torques(self, q: typing.Any) -> numpy.typing.NDArray[numpy.float64]:
        """
        G(q) (dof,) [N m]: torques that hold the arm still against gravity.
        """
    def inverse_dynamics(
        self, q: typing.Any, qd: typing.Any, qdd: typing.Any, F_ext_WT: typing.Any = None
    ) -> numpy.typing.NDArray[numpy.float64]:
        """
        tau (dof,) [N m] = M(q) qdd + V(q, qd) + G(q) + armature qdd - J_WT^T F_ext_WT (eq. 1);
        F_ext_WT (6,): [force [N]; torque [N m] about the tool origin] in W, on the tool.
        """
    def jacobian(self, q: typing.Any) -> numpy.typing.NDArray[numpy.float64]:
        """
        J_WT (6, dof): maps qd to [tool-point velocity [m/s]; angular velocity [rad/s]] in W.
        """
    def jacobian_dot_qdot(
        self, q: typing.Any, qd: typing.Any
    ) -> numpy.typing.NDArray[numpy.float64]:
        """
        (dJ_WT/dt) qd (6,) [m/s^2; rad/s^2]: tool acceleration = J qdd + Jdot qd (classical).
        """
    def link_poses(self, q: typing.Any) -> numpy.typing.NDArray[numpy.float64]:
        """
        X_WB (dof, 4, 4): pose of every link's body frame in the world for q (dof,) [rad].
        """
    def mass_matrix(self, q: typing.Any) -> numpy.typing.NDArray[numpy.float64]:
        """
        M(q) + diag(armature) (dof, dof) [kg m^2], as MuJoCo's mj_fullM.
        """
    def save(self, path: str) -> None:
        """
        Writes the model as a text file that C++ programs load (telesar/model_io.hpp).
        """
    def tool_pose(self, q: typing.Any) -> numpy.typing.NDArray[numpy.float64]:
        """
        X_WT (4, 4): homogeneous pose of the tool in the world for q (dof,) [rad].
        """
    def tool_twist(self, q: typing.Any, qd: typing.Any) -> numpy.typing.NDArray[numpy.float64]:
        """
        V_WT = J_WT qd (6,) [m/s; rad/s]: the tool's twist in W (the C++ loops' product).
        """
    @property
    def X_BT(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[4, 4]"]: ...
    @property
    def armature(self) -> numpy.typing.NDArray[numpy.float64]: ...
    @property
    def damping(self) -> numpy.typing.NDArray[numpy.float64]: ...
    @property
    def dof(self) -> int: ...
    @property
    def friction_loss(self) -> numpy.typing.NDArray[numpy.float64]: ...
    @property
    def gravity(self) -> numpy.typing.NDArray[numpy.float64]: ...
    @property
    def joint_names(self) -> list[str]: ...
    @property
    def links(self) -> list[Link]: ...
    @property
    def lower_limits(self) -> numpy.typing.NDArray[numpy.float64]: ...
    @property
    def tool_link(self) -> int: ...
    @property
    def torque_limits(self) -> numpy.typing.NDArray[numpy.float64]: ...
    @property
    def upper_limits(self) -> numpy.typing.NDArray[numpy.float64]: ...

class PassiveReference:
    """
    The slave's position-modulating passivity controller (telesar/passive_reference.hpp): its
    reference follows the master's position but pushes only as far as the port's budget pays.
    """
    def __init__(
        self,
        dt: typing.SupportsFloat | typing.SupportsIndex,
        stiffness: typing.SupportsFloat | typing.SupportsIndex = 1500.0,
        energy_ref: typing.SupportsFloat | typing.SupportsIndex = 0.003,
        drift_gain: typing.SupportsFloat | typing.SupportsIndex = 5.0,
    ) -> None:
        """
        dt [s]; stiffness the slave's Kd [N/m]; energy_ref [J] the budget over which the push is
        scaled down; drift_gain [1/s] the drift's give-back rate.
        """
    def reset(self) -> None:
        """
        Restart at the master's next position.
        """
    def step(
        self,
        p_m: typing.Any,
        v_m: typing.Any,
        F: typing.Any,
        p_s: typing.Any,
        E_obs: typing.SupportsFloat | typing.SupportsIndex,
    ) -> None:
        """
        One tick: the master's position p_m (3,) [m] and velocity v_m (3,) [m/s] as received, the
        measured contact force F (3,) [N] on the tool, the tool's position p_s (3,) [m], the port's
        E_obs [J] (non-finite input: the reference NaN).
        """
    @property
    def drift(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        (3,) [m] the master's received position less the reference.
        """
    @property
    def position(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        (3,) [m] the modulated reference.
        """
    @property
    def scale(self) -> float:
        """
        The last tick's push factor.
        """
    @property
    def velocity(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        (3,) [m/s] its velocity.
        """

class PassivityPort:
    """
    One side's passivity observer and controller of the delayed link, one 3-D port
    (telesar/passivity.hpp: Ryu and Hannaford; Artigas et al.'s time-delay power network).
    """
    def __init__(
        self,
        dt: typing.SupportsFloat | typing.SupportsIndex,
        alpha_max: typing.SupportsFloat | typing.SupportsIndex = ...,
        v_min: typing.SupportsFloat | typing.SupportsIndex = 1e-05,
        admittance: bool = False,
        band: typing.SupportsFloat | typing.SupportsIndex = 0.0,
        reserve: typing.SupportsFloat | typing.SupportsIndex = ...,
        scale_energy: typing.SupportsFloat | typing.SupportsIndex = 0.001,
        scale_tau: typing.SupportsFloat | typing.SupportsIndex = 0.005,
    ) -> None:
        """
        dt [s]; alpha_max the largest damping [N s/m or N m s/rad]; v_min [m/s or rad/s] below which
        nothing is dissipated; admittance: the port's force measured, the damping acting a tick late
        (E_out counts the measured power, the deficit is damped; unbounded: the largest deficit);
        band [J] the observers' dead band on the net energy; reserve [J] the budget kept (beyond it
        handed back to the other side); scale_energy [J] the budget below which scale_force scales
        down; scale_tau [s] the low-pass on the velocity it judges the force's work by.
        """
    def observed(self, E_in_other: typing.SupportsFloat | typing.SupportsIndex) -> float:
        """
        E_obs [J] against E_in_other.
        """
    def scale_force(self, F: typing.Any, V: typing.Any) -> numpy.typing.NDArray[numpy.float64]:
        """
        A rendered force F (3,) at the arm's velocity V (3,): scaled by clamp(E_obs / scale_energy,
        0, 1) where it works along V (low-passed), as it is elsewhere; once per tick.
        """
    def step(
        self,
        F_ch: typing.Any,
        V: typing.Any,
        E_in_other: typing.SupportsFloat | typing.SupportsIndex,
    ) -> numpy.typing.NDArray[numpy.float64]:
        """
        The force (3,) to apply for the link's F_ch (3,) at the arm's velocity V (3,) and the other
        side's E_in [J] as received (non-finite input: NaN out).
        """
    @property
    def alpha(self) -> float: ...
    @property
    def budget(self) -> float:
        """
        E_obs [J] after the last step (the largest E_in_other received).
        """
    @property
    def credited(self) -> float:
        """
        [J] entered at this port while in deficit: kept to pay it, not sent.
        """
    @property
    def dissipated(self) -> float: ...
    @property
    def energy_in(self) -> float: ...
    @property
    def energy_out(self) -> float: ...
    @property
    def returned(self) -> float: ...
    @property
    def scale(self) -> float:
        """
        scale_force's last factor.
        """
    @property
    def unbounded(self) -> float: ...

class SimulatedOperator:
    """
    The operator on the master's handle (cpp/sim/simulated_operator.hpp), the one
    implementation: telesar.bilateral.operator.SimulatedOperator wraps it.
    """
    def __init__(
        self,
        geometry: SwivelGeometry,
        site: ArmModel,
        settings: dict,
        x: typing.Any,
        v: typing.Any,
        swivel: typing.Any,
        q0: typing.Any,
    ) -> None: ...
    def intended(
        self, k: int
    ) -> tuple[numpy.typing.NDArray[numpy.float64], numpy.typing.NDArray[numpy.float64]]:
        """
        The intended handle pose (4, 4) and twist (6,) [m/s; rad/s] at tick k.
        """
    def observe(
        self, k: int, X_handle: typing.Any, noise: typing.Any
    ) -> numpy.typing.NDArray[numpy.float64]:
        """
        The arm at tick k (the next) with the hand at X_handle (4, 4); the reading (3,) [m/s^2],
        new (with the noise sample (3,)) when sample_due(k), else held.
        """
    def sample_due(self, k: int) -> bool: ...
    def swivel(self, k: int) -> float:
        """
        [rad] the intended elbow swivel at tick k.
        """
    def with_noise(self, noise: typing.Any) -> SimulatedOperator:
        """
        A copy reading its noise from a (samples, 3) table.
        """
    def wrench(
        self,
        k: int,
        X_handle: typing.Any,
        V_handle: typing.Any,
    ) -> numpy.typing.NDArray[numpy.float64]:
        """
        (6,) [N; N m] the hand's wrench on the handle at tick k (the grasp's less the hand's weight).
        """
    @property
    def q(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        (dof,) [rad] the arm's posture (set: the next IK's warm start).
        """
    @q.setter
    def q(self, arg1: typing.Any) -> None: ...
    @property
    def reading(self) -> numpy.typing.NDArray[numpy.float64]: ...
    @property
    def tick(self) -> int: ...

class TickResult:
    """
    What one ControlTick decided (a copy).
    """
    @property
    def F_ext_WT(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        (6,) [N; N m] in W: the wrench the supervisor checked (NaN for a non-finite reading)
        """
    @property
    def brake(self) -> bool:
        """
        The supervisor is disabled: the arm is braked.
        """
    @property
    def command_finite(self) -> bool: ...
    @property
    def reading_finite(self) -> bool: ...
    @property
    def tau(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        (dof,) [N m] the supervisor's torque (finite, within the limits; not sent when brake)
        """

class WavePort:
    """
    One 3-D port's wave transforms with wave integrals and energy-bounded
    reconstruction (telesar/wave.hpp; Niemeyer and Slotine).
    """
    def __init__(
        self,
        dt: typing.SupportsFloat | typing.SupportsIndex,
        b: typing.SupportsFloat | typing.SupportsIndex,
        energy_limit: bool = True,
    ) -> None:
        """
        dt [s]; b the wave impedance [N s/m or N m s/rad]; energy_limit: the received wave never
        uses more energy than was received.
        """
    def master(
        self,
        V: typing.Any,
        W_received: typing.Any,
        E_received: typing.SupportsFloat | typing.SupportsIndex,
    ) -> numpy.typing.NDArray[numpy.float64]:
        """
        F_m (3,): the link's force against the handle's velocity V (3,), from the slave's wave
        integral W_received (3,) and energy E_received [J] as last received.
        """
    def slave(
        self,
        e: typing.Any,
        V_s: typing.Any,
        K: typing.SupportsFloat | typing.SupportsIndex,
        B: typing.SupportsFloat | typing.SupportsIndex,
        W_received: typing.Any,
        E_received: typing.SupportsFloat | typing.SupportsIndex,
        d: typing.Any = None,
        drift_gain: typing.SupportsFloat | typing.SupportsIndex = 0.0,
    ) -> numpy.typing.NDArray[numpy.float64]:
        """
        V_sd (3,): the target's velocity, from its offset e = x_sd - x_s (3,) from the tool, the tool's
        velocity V_s (3,), the local coupling K, B, the master's W_received (3,), E_received [J] and
        the target's drift d = x_m - x_sd (3,) (None: zeros) corrected at drift_gain [1/s] within the
        reserve.
        """
    @property
    def b(self) -> float: ...
    @property
    def corrected(self) -> float: ...
    @property
    def force(self) -> numpy.typing.NDArray[numpy.float64]: ...
    @property
    def limited(self) -> float: ...
    @property
    def sent_energy(self) -> float: ...
    @property
    def sent_integral(self) -> numpy.typing.NDArray[numpy.float64]: ...
    @property
    def used_energy(self) -> float: ...

class WaveSide:
    """
    One side's wave transforms, translation and rotation, and the playout of
    the other side's waves (telesar/wave.hpp).
    """
    def __init__(
        self,
        dt: typing.SupportsFloat | typing.SupportsIndex,
        b: typing.SupportsFloat | typing.SupportsIndex,
        b_rot: typing.SupportsFloat | typing.SupportsIndex,
        energy_limit: bool = True,
        drift_gain: typing.SupportsFloat | typing.SupportsIndex = 2.0,
        playout: typing.SupportsFloat | typing.SupportsIndex = 0.0,
    ) -> None:
        """
        dt [s]; b [N s/m], b_rot [N m s/rad] the wave impedances; drift_gain [1/s] the slave's drift
        correction toward the master's pose, paid from the energy held back; playout [s] the jitter
        margin of the constant-delay playout.
        """
    def master(self, V_WM: typing.Any) -> numpy.typing.NDArray[numpy.float64]:
        """
        The link's wrench (6,) [N; N m] on the handle, world frame, at its twist V_WM (6,).
        """
    def play(self, now: typing.SupportsFloat | typing.SupportsIndex) -> None:
        """
        This tick's playout at now [s] with no new packet.
        """
    def port(self, k: int) -> WavePort:
        """
        Port 0 (translation) or 1 (rotation).
        """
    def receive(
        self,
        t_sent: typing.SupportsFloat | typing.SupportsIndex,
        W: typing.Any,
        E: typing.Any,
        now: typing.SupportsFloat | typing.SupportsIndex,
    ) -> None:
        """
        The other side's newest packet (sent at t_sent [s], W (6,), E (2,) [J]) at now [s], before
        master() or slave(); the tick uses the playout's W and E for now.
        """
    def slave(
        self, X_WT: typing.Any, V_WT: typing.Any, K: typing.Any, B: typing.Any, X_WM: typing.Any
    ) -> tuple[numpy.typing.NDArray[numpy.float64], numpy.typing.NDArray[numpy.float64]]:
        """
        (X_WT0 (4, 4), V_WT0 (6,)): the target moved by the master's wave, from the tool's pose X_WT and
        twist V_WT (6,), the local coupling K (2,) [N/m, N m/rad], B (2,) [N s/m, N m s/rad] and the
        master's pose X_WM (4, 4) as received.
        """
    def start(self, X_WT0: typing.Any) -> None:
        """
        The slave's target pose (4, 4) to start from.
        """
    @property
    def sent_energy(self) -> numpy.typing.NDArray[numpy.float64]: ...
    @property
    def sent_integral(self) -> numpy.typing.NDArray[numpy.float64]: ...

class WristSensor:
    """
    A wrist force/torque sensor and the rigid hand beyond it.
    """
    def __init__(self) -> None: ...
    def external_wrench(
        self, arm: ArmModel, q: typing.Any, qd: typing.Any, qdd: typing.Any, wrench_S: typing.Any
    ) -> numpy.typing.NDArray[numpy.float64]:
        """
        F_ext_WT (6,) [N; N m about the tool] in W on the tool, from wrench_S (6,) [f; t] in S
        with the hand's weight and inertia (at joint accelerations qdd) removed.
        """
    @property
    def X_BS(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[4, 4]"]:
        """
        (4, 4) sensor frame in the tool link's body frame
        """
    @X_BS.setter
    def X_BS(self, arg1: typing.Any) -> None: ...
    @property
    def hand_I_com_S(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        (3, 3) [kg m^2] its inertia about the com
        """
    @hand_I_com_S.setter
    def hand_I_com_S(self, arg1: typing.Any) -> None: ...
    @property
    def hand_com_S(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        (3,) [m] its com in the sensor frame
        """
    @hand_com_S.setter
    def hand_com_S(self, arg1: typing.Any) -> None: ...
    @property
    def hand_mass(self) -> float:
        """
        [kg] mass beyond the sensor
        """
    @hand_mass.setter
    def hand_mass(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None: ...

class Redundancy:
    """
    Members:

      JOINT_PD

      PSEUDO_INVERSE
    """

    JOINT_PD: typing.ClassVar[Redundancy]
    PSEUDO_INVERSE: typing.ClassVar[Redundancy]
    __members__: typing.ClassVar[dict[str, Redundancy]]
    @typing.overload
    def __eq__(self, other: Redundancy) -> bool: ...
    @typing.overload
    def __eq__(self, other: typing.Any) -> bool: ...
    def __getstate__(self) -> int: ...
    def __hash__(self) -> int: ...
    def __index__(self) -> int: ...
    def __init__(self, value: int) -> None: ...
    def __int__(self) -> int: ...
    @typing.overload
    def __ne__(self, other: Redundancy) -> bool: ...
    @typing.overload
    def __ne__(self, other: typing.Any) -> bool: ...
    def __repr__(self) -> str: ...
    def __setstate__(self, state: int) -> None: ...
    def __str__(self) -> str: ...
    @property
    def name(self) -> str: ...
    @property
    def value(self) -> int: ...

class ImpedanceStep:
    """
    What one control tick computed (a copy).
    """
    @property
    def F_ext_WT(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        external wrench used (6,) [N; N m about the tool] in W, on the tool
        """
    @property
    def V_WT(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        measured tool twist J qd (6,) [m/s; rad/s] in W
        """
    @property
    def damping(self) -> float: ...
    @property
    def error_WT(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        e = [p_WT - p_WT0; rotation vector of R_WT R_WT0^T] (6,) [m; rad]
        """
    @property
    def finite(self) -> bool: ...
    @property
    def qdd_star(self) -> numpy.typing.NDArray[numpy.float64]: ...
    @property
    def saturated(self) -> numpy.typing.NDArray[numpy.bool]: ...
    @property
    def sigma_min(self) -> float: ...
    @property
    def tau(self) -> numpy.typing.NDArray[numpy.float64]: ...
    @property
    def tau_disturbance(self) -> numpy.typing.NDArray[numpy.float64]: ...
    @property
    def tau_request(self) -> numpy.typing.NDArray[numpy.float64]: ...
    @property
    def xdd_star(self) -> numpy.typing.NDArray[numpy.float64]: ...

class ImpedanceController:
    def __init__(
        self,
        arm: ArmModel,
        redundancy: Redundancy,
        joint: int,
        singular_threshold: typing.SupportsFloat | typing.SupportsIndex = 0.02,
        max_damping: typing.SupportsFloat | typing.SupportsIndex = 0.05,
    ) -> None: ...
    def disable_disturbance_observer(self) -> None: ...
    def set_disturbance_limits(self, limit: typing.Any) -> None:
        """
        Per-joint bound [N m] of the observer's compensation.
        """
    def set_disturbance_observer(
        self,
        gain: typing.SupportsFloat | typing.SupportsIndex,
        dt: typing.SupportsFloat | typing.SupportsIndex,
        torque_delay: int = 0,
    ) -> None:
        """
        Compensate friction and model errors with a momentum observer of bandwidth gain [1/s];
        dt [s]: control period; torque_delay: ticks by which readings lag the torque sent.
        """
    def set_impedance(
        self,
        Md: typing.Any = None,
        Bd: typing.Any = None,
        Kd: typing.Any = None,
        Md_rot: typing.Any = None,
        Bd_rot: typing.Any = None,
        Kd_rot: typing.Any = None,
    ) -> None: ...
    def set_joint_pd(
        self,
        kp: typing.SupportsFloat | typing.SupportsIndex,
        kd: typing.SupportsFloat | typing.SupportsIndex,
    ) -> None: ...
    def set_redundancy(self, redundancy: Redundancy) -> None:
        """
        Switches the redundancy resolution (the PD joint stays the constructor's); ValueError,
        unchanged, for JOINT_PD on a controller built without a PD joint.
        """
    def set_wrist_sensor(self, sensor: WristSensor) -> None: ...
    def step(
        self,
        q: typing.Any,
        qd: typing.Any,
        F_ext_WT: typing.Any,
        X_WT0: typing.Any,
        V_WT0: typing.Any = None,
        A_WT0: typing.Any = None,
        q_joint0: typing.SupportsFloat | typing.SupportsIndex = 0.0,
        qd_joint0: typing.SupportsFloat | typing.SupportsIndex = 0.0,
        F_WT0: typing.Any = None,
    ) -> numpy.typing.NDArray[numpy.float64]:
        """
        One tick: tau (dof,) [N m] from q, qd (dof,) [rad, rad/s], the measured wrench
        F_ext_WT (6,) [N; N m about the tool] in W (None: zero) and the target: pose X_WT0 (4, 4),
        twist V_WT0 (6,) [m/s; rad/s], acceleration A_WT0 (6,) [m/s^2; rad/s^2] (None: zero),
        PD-joint q_joint0 [rad], qd_joint0 [rad/s], target wrench F_WT0 (6,) [N; N m] (in eq. (2)
        only, not on the tool: bilateral control's other arm; None: zero).
        """
    def step_from_sensor(
        self,
        q: typing.Any,
        qd: typing.Any,
        wrench_S: typing.Any,
        X_WT0: typing.Any,
        V_WT0: typing.Any = None,
        A_WT0: typing.Any = None,
        q_joint0: typing.SupportsFloat | typing.SupportsIndex = 0.0,
        qd_joint0: typing.SupportsFloat | typing.SupportsIndex = 0.0,
        F_WT0: typing.Any = None,
    ) -> numpy.typing.NDArray[numpy.float64]:
        """
        The tick of step with F_ext_WT estimated from the raw wrist reading wrench_S (6,)
        [N; N m] in the sensor's axes (the hand's weight and inertia removed).
        """
    @property
    def Bd(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[3, 3]"]: ...
    @property
    def Bd_rot(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[3, 3]"]: ...
    @property
    def Kd(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[3, 3]"]: ...
    @property
    def Kd_rot(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[3, 3]"]: ...
    @property
    def Md(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[3, 3]"]: ...
    @property
    def Md_rot(self) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[3, 3]"]: ...
    @property
    def disturbance_limits(self) -> numpy.typing.NDArray[numpy.float64]: ...
    @property
    def has_disturbance_observer(self) -> bool: ...
    @property
    def has_wrist_sensor(self) -> bool: ...
    @property
    def joint(self) -> int: ...
    @property
    def joint_pd(self) -> tuple[float, float]: ...
    @property
    def last(self) -> ImpedanceStep: ...
    @property
    def max_damping(self) -> float: ...
    @property
    def redundancy(self) -> Redundancy: ...
    @property
    def singular_threshold(self) -> float: ...

class SafetyLimits:
    """
    The safety supervisor's limits; SafetyLimits(arm): the defaults for that arm.
    Per joint (dof,) arrays: q_min, q_max [rad] (default: the model's joint limits; may only
    narrow them), qd_max [rad/s] (2.0), stop_damping [N m s/rad] (2.0).
    torque_rate_max [N m/s] (1000.0), force_transient [N] (280.0),
    force_quasi_static [N] (140.0) for quasi_static_time [s] (0.5),
    stale_time [s] (0.003: drive feedback), ft_stale_time [s] (0.003: wrist F/T frames),
    stop_time [s] (0.5: the controlled stop), overrun_time [s] (0.01: the loops' overrun
    threshold). Validated when a SafetySupervisor is built from them.
    """
    def __init__(self, arm: ArmModel) -> None: ...
    def __repr__(self) -> str: ...
    @property
    def dof(self) -> int:
        """
        Number of joints the limits are for.
        """
    @property
    def force_quasi_static(self) -> float: ...
    @force_quasi_static.setter
    def force_quasi_static(self, arg1: typing.SupportsFloat | typing.SupportsIndex) -> None: ...
    @property
    def force_transient(self) -> float: ...
    @force_transient.setter
    def force_transient(self, arg1: typing.SupportsFloat | typing.SupportsIndex) -> None: ...
    @property
    def ft_stale_time(self) -> float: ...
    @ft_stale_time.setter
    def ft_stale_time(self, arg1: typing.SupportsFloat | typing.SupportsIndex) -> None: ...
    @property
    def overrun_time(self) -> float: ...
    @overrun_time.setter
    def overrun_time(self, arg1: typing.SupportsFloat | typing.SupportsIndex) -> None: ...
    @property
    def q_max(self) -> numpy.typing.NDArray[numpy.float64]: ...
    @q_max.setter
    def q_max(self, arg1: typing.Any) -> None: ...
    @property
    def q_min(self) -> numpy.typing.NDArray[numpy.float64]: ...
    @q_min.setter
    def q_min(self, arg1: typing.Any) -> None: ...
    @property
    def qd_max(self) -> numpy.typing.NDArray[numpy.float64]: ...
    @qd_max.setter
    def qd_max(self, arg1: typing.Any) -> None: ...
    @property
    def quasi_static_time(self) -> float: ...
    @quasi_static_time.setter
    def quasi_static_time(self, arg1: typing.SupportsFloat | typing.SupportsIndex) -> None: ...
    @property
    def stale_time(self) -> float: ...
    @stale_time.setter
    def stale_time(self, arg1: typing.SupportsFloat | typing.SupportsIndex) -> None: ...
    @property
    def stop_damping(self) -> numpy.typing.NDArray[numpy.float64]: ...
    @stop_damping.setter
    def stop_damping(self, arg1: typing.Any) -> None: ...
    @property
    def stop_time(self) -> float: ...
    @stop_time.setter
    def stop_time(self, arg1: typing.SupportsFloat | typing.SupportsIndex) -> None: ...
    @property
    def torque_rate_max(self) -> float: ...
    @torque_rate_max.setter
    def torque_rate_max(self, arg1: typing.SupportsFloat | typing.SupportsIndex) -> None: ...

class SafetySupervisor:
    """
    Last stage of the tick: faults latch a controlled stop, then disable.
    state 'disabled' means zero torque: the host must then take the drives out of
    'operation enabled' (brakes); zero torque is never sent into an enabled drive.
    """
    def __init__(
        self,
        arm: ArmModel,
        dt: typing.SupportsFloat | typing.SupportsIndex,
        limits: SafetyLimits | None = None,
        *,
        qd_max: typing.Any = None,
        q_min: typing.Any = None,
        q_max: typing.Any = None,
        torque_rate_max: typing.SupportsFloat | typing.SupportsIndex | None = None,
        force_transient: typing.SupportsFloat | typing.SupportsIndex | None = None,
        force_quasi_static: typing.SupportsFloat | typing.SupportsIndex | None = None,
        quasi_static_time: typing.SupportsFloat | typing.SupportsIndex | None = None,
        stale_time: typing.SupportsFloat | typing.SupportsIndex | None = None,
        ft_stale_time: typing.SupportsFloat | typing.SupportsIndex | None = None,
        stop_damping: typing.Any = None,
        stop_time: typing.SupportsFloat | typing.SupportsIndex | None = None,
        overrun_time: typing.SupportsFloat | typing.SupportsIndex | None = None,
    ) -> None:
        """
        dt [s]: the control period. limits: a SafetyLimits (default: SafetyLimits(arm)); the
        keywords override its fields (units as in SafetyLimits). Invalid limits raise ValueError.
        """
    def check(
        self,
        q: typing.Any,
        qd: typing.Any,
        tau: typing.Any,
        F_ext_WT: typing.Any = None,
        external: collections.abc.Sequence[str] = [],
        feedback_age: int = 0,
        sensor_age: int = 0,
    ) -> numpy.typing.NDArray[numpy.float64]:
        """
        One tick: the torque (dof,) [N m] that may be sent, from q, qd, tau (dof,) and the
        measured wrench F_ext_WT (6,) [N; N m] in W (None: zero). external: names of faults the
        bus or loop reports ('heartbeat_lost', 'emergency', 'drive_fault', 'master_stale',
        'overrun', 'node_state', 'stop_requested'). feedback_age, sensor_age: ticks since the
        drive feedback and the newest wrist F/T frames arrived (0: this tick; sensor_age < 0:
        no F/T sensor, never stale).
        """
    def reset(self) -> bool:
        """
        Re-enable after a stop, clearing the latched faults and the events; False while a
        stopping fault is active.
        """
    def set_reference(self, tau: typing.Any) -> None:
        """
        The torque (dof,) [N m] the rate limit starts from (brakes holding it).
        """
    @property
    def active(self) -> list[str]: ...
    @property
    def dt(self) -> float:
        """
        [s] the control period.
        """
    @property
    def events(self) -> list[dict]:
        """
        The first latch of each stopping fault since construction or reset(), in latch order: dicts
        {'fault': name, 'tick': check() call from 0, 'time': tick * dt [s], 'joint': index or None,
        'value': measured, 'limit': bound crossed}.
        """
    @property
    def ft_stale_ticks(self) -> int:
        """
        F/T frames older than this many ticks are 'ft_stale'.
        """
    @property
    def latched(self) -> list[str]: ...
    @property
    def limits(self) -> SafetyLimits:
        """
        A copy of the limits in use (SafetyLimits).
        """
    @property
    def stale_ticks(self) -> int:
        """
        Drive feedback older than this many ticks is 'feedback_stale'.
        """
    @property
    def state(self) -> str: ...
    @property
    def stop_elapsed(self) -> float:
        """
        [s] in the current stop.
        """
    @property
    def stop_ticks(self) -> int:
        """
        Ticks of a controlled stop before 'disabled'.
        """
    @property
    def ticks(self) -> int:
        """
        check() calls since construction.
        """

class Channel:
    """
    One direction of a network between the link's ends: delay, jitter, loss,
    duplication, rate mismatch; seeded (telesar/link_channel.hpp).
    """
    def __init__(
        self,
        delay: typing.SupportsFloat | typing.SupportsIndex = 0.0,
        jitter: typing.SupportsFloat | typing.SupportsIndex = 0.0,
        loss: typing.SupportsFloat | typing.SupportsIndex = 0.0,
        duplicate: typing.SupportsFloat | typing.SupportsIndex = 0.0,
        rate: typing.SupportsFloat | typing.SupportsIndex = 1.0,
        seed: int = 0,
        capacity: int = 4096,
    ) -> None:
        """
        delay [s] one way, jitter [s] (latency uniform within delay +- jitter, >= 0), loss and
        duplicate probabilities in [0, 1), rate in (0, 1] of the offered datagrams sent.
        """
    def receive(self, t: typing.SupportsFloat | typing.SupportsIndex) -> typing.Any:
        """
        The next datagram arrived by t [s], or None.
        """
    def send(self, datagram: bytes, t: typing.SupportsFloat | typing.SupportsIndex) -> None:
        """
        Offers one datagram (<= 512 bytes) sent at t [s].
        """
    @property
    def in_flight(self) -> int: ...
    @property
    def stats(self) -> dict: ...

class CanHost:
    """
    The real-time CAN host (C++): one tick = drain, decode, controller, supervisor,
    RPDO1s, heartbeat, SYNC. Built by telesar.hw.cpp_host.CppHost.
    """
    def __init__(
        self,
        ports: collections.abc.Sequence[tuple[int, bool]],
        drives: collections.abc.Sequence[
            tuple[
                int,
                int,
                typing.SupportsFloat | typing.SupportsIndex,
                typing.SupportsFloat | typing.SupportsIndex,
                typing.SupportsFloat | typing.SupportsIndex,
                typing.SupportsFloat | typing.SupportsIndex,
            ]
        ],
        ft: tuple[
            int,
            int,
            int,
            typing.SupportsFloat | typing.SupportsIndex,
            typing.SupportsFloat | typing.SupportsIndex,
            bool,
        ]
        | None,
        host_node_id: int,
        heartbeat_every: int,
        heartbeat_lost_ticks: int,
        dt: typing.SupportsFloat | typing.SupportsIndex,
        first_cycle: int,
        ring_capacity: int,
        arm: ArmModel,
        supervisor: SafetySupervisor,
        controller: ImpedanceController,
        sensor: WristSensor,
        damping: typing.SupportsFloat | typing.SupportsIndex,
        motors: collections.abc.Sequence[
            tuple[
                int,
                int,
                int,
                int,
                typing.SupportsFloat | typing.SupportsIndex,
                typing.SupportsFloat | typing.SupportsIndex,
                typing.SupportsFloat | typing.SupportsIndex,
                typing.SupportsFloat | typing.SupportsIndex,
                typing.SupportsFloat | typing.SupportsIndex,
            ]
        ] = [],
        hold_deflection: typing.SupportsFloat | typing.SupportsIndex = 0.0,
    ) -> None:
        """
        ports: [(fd, fd_frames)]; drives: [(port, node_id, rad_per_count, rad_s_per_unit, nm_per_mille,
        zero_offset [rad])] in joint order; ft: (port, force_id, torque_id, N per count, N m per count,
        big_endian) or None; supervisor: its limits are used; controller: an ImpedanceController (copied,
        with a wrist sensor) or None for gravity compensation with sensor and damping [N m s/rad];
        motors: Damiao joints [(joint, port, can_id, master_id, p_max [rad], v_max [rad/s], t_max [N m],
        direction, zero_offset [rad])] (drives then lists the other joints); hold_deflection [rad]: the
        brakeless joints' hold once disabled (HostConfig::hold_deflection).
        """
    def drives(self) -> list:
        """
        Per drive: {statusword, nmt, emergency (active), emergency_code (last)}.
        """
    def enable_bilateral(
        self,
        link_fd: int,
        stale_after: typing.SupportsFloat | typing.SupportsIndex,
        grace: typing.SupportsFloat | typing.SupportsIndex,
        X_world_master: typing.Any,
        engage_time: typing.SupportsFloat | typing.SupportsIndex,
        feedforward_hz: typing.SupportsFloat | typing.SupportsIndex,
        yaw_filter_hz: typing.SupportsFloat | typing.SupportsIndex,
        sensor_period: typing.SupportsFloat | typing.SupportsIndex,
        X_start: typing.Any,
        yaw_start: typing.SupportsFloat | typing.SupportsIndex,
        estimator: ...,
        mapping: ...,
        twist_gain: typing.Any,
        wrench_gain: typing.SupportsFloat | typing.SupportsIndex,
        limits: dict = {},
        tdpa: typing.Any = None,
        wave: typing.Any = None,
    ) -> None:
        """
        Bilateral teleoperation: each tick reads the master's link packets on link_fd (a bound,
        non-blocking UDP socket connected to the master), sets the target through the C++ teleop tick
        with the packet's twist (times twist_gain) and wrench (times wrench_gain), and sends the
        slave's packet back (impedance control only); tdpa: {alpha_max (2,), band, reserve, stiffness,
        reference_energy, drift_gain} the passivity approach at its port; wave:
        {b, K, B (2,), drift_gain [1/s], playout [s]} wave variables move the target once engaged.
        """
    def enable_teleop(
        self,
        udp_fd: int,
        stale_after: typing.SupportsFloat | typing.SupportsIndex,
        grace: typing.SupportsFloat | typing.SupportsIndex,
        X_world_master: typing.Any,
        engage_time: typing.SupportsFloat | typing.SupportsIndex,
        feedforward_hz: typing.SupportsFloat | typing.SupportsIndex,
        yaw_filter_hz: typing.SupportsFloat | typing.SupportsIndex,
        sensor_period: typing.SupportsFloat | typing.SupportsIndex,
        X_start: typing.Any,
        yaw_start: typing.SupportsFloat | typing.SupportsIndex,
        estimator: ...,
        mapping: ...,
        limits: dict = {},
    ) -> None:
        """
        Teleoperation: each tick reads the master's UDP stream on udp_fd (a bound non-blocking socket)
        and sets the target through the C++ teleop tick (impedance control only).
        """
    def monitor_only(self) -> None:
        """
        Every cycle keeps the drives switched on (controlword 0x0007, zero torque, brakes
        closed) while the host reads them (telesar hw check). Not while running; no way back.
        """
    def pop_records(self) -> dict:
        """
        Every record since the last call, as columns {name: array}.
        """
    def post(
        self,
        X_WT0: typing.Any = None,
        V_WT0: typing.Any = None,
        A_WT0: typing.Any = None,
        q_joint0: typing.Any = None,
        qd_joint0: typing.Any = None,
        gains: dict = {},
        stop: bool = False,
    ) -> None:
        """
        Posts to the loop (applied at the next tick): target pose X_WT0 (4, 4), twist V_WT0 (6,)
        [m/s; rad/s], acceleration A_WT0 (6,) [m/s^2; rad/s^2], q_joint0 [rad], qd_joint0 [rad/s],
        gains {name: (3, 3) or scalar}, stop (sticky). What is not given keeps its last posted
        value. ValueError: nothing posted.
        """
    def safety(self) -> dict:
        """
        What the supervisor did (as ControlTick.summary()); not while the thread runs.
        """
    def seed(self, q: typing.Any, qd: typing.Any) -> None:
        """
        The joint state measured before the host took over.
        """
    def set_reference(self, tau: typing.Any) -> None:
        """
        The torque (dof,) [N m] the supervisor's rate limit starts from (not while running).
        """
    def start(
        self,
        rate_hz: typing.SupportsFloat | typing.SupportsIndex,
        priority: int = 0,
        cpu: int = -1,
        lock_memory: bool = False,
    ) -> None: ...
    def stats(self) -> dict: ...
    def stop(self) -> None: ...
    def tick(self) -> None:
        """
        One cycle now (lockstep; the GIL is released). RuntimeError while the thread runs.
        """
    @property
    def braked(self) -> bool: ...
    @property
    def cycle(self) -> int: ...
    @property
    def impedance(self) -> bool: ...
    @property
    def latched_bits(self) -> int: ...
    @property
    def link(self) -> typing.Any: ...
    @property
    def master(self) -> typing.Any: ...
    @property
    def monitoring(self) -> bool: ...
    @property
    def realtime(self) -> dict:
        """
        What the last start() asked and got: {priority|cpu|lock_memory: {asked, granted,
        value, error}}.
        """
    @property
    def running(self) -> bool: ...
    @property
    def state(self) -> str: ...

class PushingHand:
    """
    A simulated hand: pushes the tool, holds it, lets go (Fig. 4).
    """

    DAMPING: typing.ClassVar[float] = 40.0
    STIFFNESS: typing.ClassVar[float] = 2000.0
    def __init__(
        self,
        axis: typing.Any,
        p_rest: typing.Any,
        distance: typing.SupportsFloat | typing.SupportsIndex = 0.03,
        speed: typing.SupportsFloat | typing.SupportsIndex = 0.05,
        hold: typing.SupportsFloat | typing.SupportsIndex = 1.0,
    ) -> None:
        """
        axis (3,) in W: the push direction (normalised); p_rest (3,) [m]: the tool's rest
        position the distance [m] is measured from; speed [m/s]; hold [s]. ValueError on bad
        values.
        """
    def force(
        self, t: typing.SupportsFloat | typing.SupportsIndex, p_tool: typing.Any, v_tool: typing.Any
    ) -> numpy.typing.NDArray[numpy.float64]:
        """
        (3,) [N] force on the tool at time t [s], tool position (3,) [m], velocity (3,) [m/s].
        """
    @property
    def axis(self) -> numpy.typing.NDArray[numpy.float64]: ...
    @property
    def distance(self) -> float: ...
    @property
    def hold(self) -> float: ...
    @property
    def p_rest(self) -> numpy.typing.NDArray[numpy.float64]: ...
    @property
    def phase(self) -> str: ...
    @property
    def release_time(self) -> typing.Any: ...
    @property
    def speed(self) -> float: ...

class SensorModel:
    """
    Encoders, velocity filter, F/T noise and delay of the simulated arm.
    """
    def __init__(
        self,
        dof: int,
        encoder_counts_per_rev: int,
        velocity_from_encoders: bool,
        velocity_alpha: typing.SupportsFloat | typing.SupportsIndex,
        delay_ticks: int,
        dt: typing.SupportsFloat | typing.SupportsIndex,
    ) -> None: ...
    def reset(self, q: typing.Any, qd: typing.Any) -> None:
        """
        Starts over from the true state q, qd (dof,).
        """
    def sense(
        self,
        t: typing.SupportsFloat | typing.SupportsIndex,
        q: typing.Any,
        qd: typing.Any,
        wrench_S: typing.Any,
        noise: typing.Any,
        tau: typing.Any,
    ) -> tuple[
        float,
        numpy.typing.NDArray[numpy.float64],
        numpy.typing.NDArray[numpy.float64],
        numpy.typing.NDArray[numpy.float64],
        numpy.typing.NDArray[numpy.float64],
    ]:
        """
        (t, q, qd, wrench_S, tau) delay_ticks old, after a reading of the true state now.
        """

class _MujocoRollout:
    """
    Private: the closed loop in C++ on one mjData (use telesar.sim.rollout).
    """
    def __init__(
        self,
        model: typing.Any,
        data: typing.Any,
        noise: typing.Any,
        substeps: int,
        tool_site: int,
        hand_body: int,
        force_adr: int,
        torque_adr: int,
        sensors: SensorModel,
        brakes: typing.Any,
    ) -> None: ...
    def push(
        self,
        tick: ControlTick,
        X_WT0: typing.Any,
        hand: PushingHand,
        record: typing.SupportsFloat | typing.SupportsIndex,
        timeout: typing.SupportsFloat | typing.SupportsIndex,
    ) -> dict: ...
    def run_until(
        self,
        tick: ControlTick,
        X_WT0: typing.Any,
        t_end: typing.SupportsFloat | typing.SupportsIndex,
    ) -> int: ...
    def snapshot(self) -> dict:
        """
        {t [s], ticks, q (nv,) [rad], qd (nv,) [rad/s], X_WT (4, 4)}: the state at the last tick's read.
        """
    @property
    def braked(self) -> bool:
        """
        The supervisor braked the arm in a run (its brakes grip from then on).
        """
    @property
    def noise_used(self) -> int: ...
    @property
    def pace(self) -> float:
        """
        Simulated seconds per wall-clock second of the runs (0: as fast as possible, the default).
        """
    @pace.setter
    def pace(self, arg1: typing.SupportsFloat | typing.SupportsIndex) -> None: ...
    @property
    def running(self) -> typing.Any: ...
    @property
    def time(self) -> float:
        """
        [s] the mjData's time as the loop counts it; set it where something else advanced the mjData.
        """
    @time.setter
    def time(self, arg1: typing.SupportsFloat | typing.SupportsIndex) -> None: ...

class LinkReceiver:
    """
    Decodes and checks the bilateral link's packets (no socket).
    """
    def __init__(self, side: int, limits: dict = {}) -> None:
        """
        side: the direction it receives, 0 (master to slave) or 1 (slave to master); limits: any of
        workspace_centre (3,) [m], workspace_radius [m], max_jump [m], max_speed [m/s] (unbounded by
        default), resync_after, max_per_poll.
        """
    def consider(
        self, packet: bytes, now: typing.SupportsFloat | typing.SupportsIndex = 0.0
    ) -> bool:
        """
        One datagram received at now [s]; True if accepted.
        """
    @property
    def accepted(self) -> int: ...
    @property
    def resyncs(self) -> int: ...
    @property
    def latest(self) -> typing.Any: ...
    @property
    def rejected(self) -> dict: ...

class MasterReceiver:
    """
    Decodes and checks the master's UDP packets (no socket).
    """
    def __init__(
        self,
        workspace_radius: typing.SupportsFloat | typing.SupportsIndex = 1.0,
        max_jump: typing.SupportsFloat | typing.SupportsIndex = 0.5,
        max_speed: typing.SupportsFloat | typing.SupportsIndex = 3.0,
        resync_after: int = 5,
        max_per_poll: int = 16,
    ) -> None: ...
    def consider(self, packet: bytes, now: typing.SupportsFloat | typing.SupportsIndex) -> bool:
        """
        One datagram received at now [s]; True if accepted.
        """
    def poll(
        self,
        fd: int,
        now: typing.SupportsFloat | typing.SupportsIndex,
    ) -> int:
        """
        Reads at most max_per_poll datagrams from a non-blocking socket.
        """
    def stale(
        self,
        now: typing.SupportsFloat | typing.SupportsIndex,
        stale_after: typing.SupportsFloat | typing.SupportsIndex,
    ) -> bool: ...
    @property
    def accepted(self) -> int: ...
    @property
    def latest(self) -> typing.Any: ...
    @property
    def max_per_poll(self) -> int: ...
    @property
    def rejected(self) -> dict: ...
    @property
    def resyncs(self) -> int: ...

class SwivelGeometry:
    """
    An arm's hand, elbow and wrist models for the swivel angle.
    """
    def __init__(
        self, hand: ArmModel, elbow: ArmModel, wrist: ArmModel, shoulder: typing.Any = None
    ) -> None:
        """
        shoulder (3,) [m]: the shoulder centre (on joint 0's axis); None: link 0's frame origin.
        """
    def points(
        self, q: typing.Any
    ) -> tuple[
        numpy.typing.NDArray[numpy.float64],
        numpy.typing.NDArray[numpy.float64],
        numpy.typing.NDArray[numpy.float64],
    ]:
        """
        Shoulder, elbow and wrist centres (3,) [m] at q (dof,) [rad].
        """
    def solve_ik(
        self,
        X_target: typing.Any,
        psi: typing.SupportsFloat | typing.SupportsIndex,
        q0: typing.Any,
        tolerance: typing.SupportsFloat | typing.SupportsIndex = 1e-10,
        iterations: int = 30,
    ) -> tuple[numpy.typing.NDArray[numpy.float64], bool]:
        """
        (q (dof,) [rad], converged): the hand at X_target (4, 4), swivel psi [rad].
        """
    def swivel(self, q: typing.Any) -> float:
        """
        psi [rad] at q (dof,) [rad].
        """
    def swivel_gradient(
        self, q: typing.Any, h: typing.SupportsFloat | typing.SupportsIndex = 1e-07
    ) -> numpy.typing.NDArray[numpy.float64]:
        """
        d psi / dq (dof,) at q (dof,) [rad].
        """
    def wrist_from_hand(self, X_hand: typing.Any) -> numpy.typing.NDArray[numpy.float64]:
        """
        (3,) [m] the wrist centre of a hand pose (4, 4).
        """
    @property
    def dof(self) -> int: ...
    @property
    def forearm_length(self) -> float: ...
    @property
    def shoulder(self) -> numpy.typing.NDArray[numpy.float64]: ...
    @property
    def upper_arm_length(self) -> float: ...
    @property
    def wrist_offset(self) -> float:
        """
        [m] the wrist centre's largest distance from the hand-side wrist axes (0: spherical).
        """
    @property
    def wrist_in_hand(self) -> numpy.typing.NDArray[numpy.float64]: ...

class SwivelEstimator:
    """
    The operator's swivel from the upper-arm accelerometer.
    """

    GRAVITY: typing.ClassVar[float] = 9.81
    def __init__(
        self,
        geometry: SwivelGeometry,
        min_sensitivity: typing.SupportsFloat | typing.SupportsIndex = 0.15,
        full_sensitivity: typing.SupportsFloat | typing.SupportsIndex = 0.35,
        accel_tolerance: typing.SupportsFloat | typing.SupportsIndex = 1.5,
        filter_hz: typing.SupportsFloat | typing.SupportsIndex = 8.0,
        psi0: typing.SupportsFloat | typing.SupportsIndex = 0.0,
    ) -> None: ...
    def predicted(
        self, X_hand: typing.Any, psi: typing.SupportsFloat | typing.SupportsIndex
    ) -> typing.Any:
        """
        Unit (3,) direction of -g in the upper-arm frame; None if undefined.
        """
    def update(
        self, X_hand: typing.Any, f_S: typing.Any, dt: typing.SupportsFloat | typing.SupportsIndex
    ) -> tuple:
        """
        (psi [rad], weight, observable) after one update.
        """
    @property
    def psi(self) -> float: ...
    @property
    def raw(self) -> float: ...

class YawMapping:
    """
    Operator's swivel -> the slave's shoulder-yaw target.
    """
    def yaw(
        self, psi: typing.SupportsFloat | typing.SupportsIndex, X_target: typing.Any, q: typing.Any
    ) -> float:
        """
        Shoulder-yaw target [rad].
        """

class PaperMapping(YawMapping):
    """
    The paper's one-to-one swivel -> yaw mapping.
    """
    def __init__(
        self,
        geometry: SwivelGeometry,
        joint: int,
        q_ref: typing.Any,
        psi_ref: typing.SupportsFloat | typing.SupportsIndex = 0.0,
    ) -> None: ...
    @property
    def psi_ref(self) -> float: ...
    @property
    def q_ref(self) -> float: ...
    @property
    def sign(self) -> float: ...

class SwivelMapping(YawMapping):
    """
    The slave's swivel set to the operator's (IK, limits).
    """
    def __init__(
        self,
        geometry: SwivelGeometry,
        joint: int,
        limit_margin: typing.SupportsFloat | typing.SupportsIndex = 0.05,
        bisections: int = 8,
        ik_iterations: int = 30,
        tolerance: typing.SupportsFloat | typing.SupportsIndex = 1e-10,
    ) -> None: ...
    @property
    def clamped(self) -> bool: ...
    @property
    def lower(self) -> numpy.typing.NDArray[numpy.float64]: ...
    @property
    def solution(self) -> typing.Any: ...
    @property
    def upper(self) -> numpy.typing.NDArray[numpy.float64]: ...

class TrackingFilter:
    """
    Critically damped second-order tracking filter (1 to 6 channels).
    """
    def __init__(
        self,
        value: typing.Any,
        hz: typing.SupportsFloat | typing.SupportsIndex,
        dt: typing.SupportsFloat | typing.SupportsIndex,
    ) -> None: ...
    def update(self, target: typing.Any) -> None: ...
    @property
    def acceleration(self) -> numpy.typing.NDArray[numpy.float64]: ...
    @property
    def dt(self) -> float: ...
    @property
    def rate(self) -> numpy.typing.NDArray[numpy.float64]: ...
    @property
    def value(self) -> numpy.typing.NDArray[numpy.float64]: ...
    @property
    def w(self) -> float: ...

class TeleopTick:
    """
    The slave side of one teleoperation tick (telesar/teleop.hpp).
    """
    def __init__(
        self,
        dt: typing.SupportsFloat | typing.SupportsIndex,
        engage_time: typing.SupportsFloat | typing.SupportsIndex,
        feedforward_hz: typing.SupportsFloat | typing.SupportsIndex,
        yaw_filter_hz: typing.SupportsFloat | typing.SupportsIndex,
        sensor_period: typing.SupportsFloat | typing.SupportsIndex,
        X_start: typing.Any,
        yaw_start: typing.SupportsFloat | typing.SupportsIndex,
        X_operator_master: typing.Any,
        master_scale: typing.SupportsFloat | typing.SupportsIndex,
        estimator: SwivelEstimator,
        mapping: YawMapping,
    ) -> None: ...
    def disengage(self) -> None:
        """
        The master was lost: the next tick engages again, blending from the target as it is now.
        """
    @property
    def engaged(self) -> bool:
        """
        Whether a tick engaged the master (the blend runs from that tick's time).
        """
    def sensor_due(self, t: typing.SupportsFloat | typing.SupportsIndex) -> bool:
        """
        True if the tick at t [s] reads the sensor.
        """
    def tick(
        self,
        t: typing.SupportsFloat | typing.SupportsIndex,
        X_M: typing.Any,
        f_S: typing.Any,
        q_measured: typing.Any,
    ) -> tuple[
        numpy.typing.NDArray[numpy.float64],
        numpy.typing.NDArray[numpy.float64],
        numpy.typing.NDArray[numpy.float64],
        float,
        float,
        float,
        bool,
    ]:
        """
        (X_WT0 (4, 4), V_WT0 (6,), A_WT0 (6,), yaw [rad], yaw rate [rad/s], estimated psi [rad], sensed).
        """

def elbow_on_circle(
    S: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[3, 1]"],
    W: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[3, 1]"],
    psi: typing.SupportsFloat | typing.SupportsIndex,
    l_upper: typing.SupportsFloat | typing.SupportsIndex,
    l_fore: typing.SupportsFloat | typing.SupportsIndex,
) -> typing.Any:
    """
    Elbow (3,) [m] at swivel psi [rad]; None where psi is undefined.
    """

def encode_link_packet(
    side: int,
    seq: int,
    timestamp: typing.SupportsFloat | typing.SupportsIndex,
    X: typing.Any,
    V: typing.Any,
    F: typing.Any,
    f_elbow: typing.Any,
    E_in: typing.Any,
    W: typing.Any = None,
) -> bytes:
    """
    One 264-byte packet: side 0 (master to slave) or 1, pose X (4, 4), twist V (6,) [m/s; rad/s],
    wrench F (6,) [N; N m], elbow accelerometer f_elbow (3,) [m/s^2], energy put into the link
    E_in (2,) [J] (translation, rotation), the waves' integral W (6,) (None: zeros), finite (checked).
    """

def encode_master_packet(
    seq: int,
    timestamp: typing.SupportsFloat | typing.SupportsIndex,
    position: typing.Any,
    quaternion: typing.Any,
    elbow_accel: typing.Any,
) -> bytes:
    """
    One 104-byte packet: position (3,) [m], quaternion (4,) (w, x, y, z), elbow_accel (3,) [m/s^2].
    """

def minimum_jerk(s: typing.SupportsFloat | typing.SupportsIndex) -> float:
    """
    10 s^3 - 15 s^4 + 6 s^5 for s clipped to [0, 1].
    """

def open_socketcan(ifname: str, fd_frames: bool = False) -> int:
    """
    A raw SocketCAN socket bound to ifname (non-blocking, error frames on); returns the fd.
    RuntimeError saying which call failed (e.g. no AF_CAN in the kernel).
    """

def real_array(
    value: typing.Any,
    name: str,
    shape: collections.abc.Sequence[int] | None = None,
    finite: bool = True,
) -> numpy.typing.NDArray[numpy.float64]:
    """
    value as a float64 array, checked as every argument of the core is: TypeError for a dtype that is not a
    real number (complex, str, datetime, structured, object), ValueError for None, masked entries, another
    shape than shape (a tuple; None: any) or, with finite, a non-finite entry; each message names name.
    """

def read_arm_file(
    path: str,
) -> tuple[
    list[Link],
    int,
    typing.Annotated[numpy.typing.NDArray[numpy.float64], "[4, 4]"],
    numpy.typing.NDArray[numpy.float64],
]:
    """
    (links, tool_link, X_BT, gravity) of an arm file written by ArmModel.save.
    """

def rotation_vector(R: typing.Any) -> numpy.typing.NDArray[numpy.float64]:
    """
    Rotation vector (3,) [rad] (axis * angle, angle in [0, pi]) of R (3, 3): log of SO(3).
    """

def run_teleop(
    rollout: _MujocoRollout,
    tick: ControlTick,
    teleop: TeleopTick,
    slave: SwivelGeometry,
    site_xmat: typing.Any,
    end: typing.SupportsFloat | typing.SupportsIndex,
    q0: typing.Any,
    X_M: typing.Any,
    f_S: typing.Any,
    out: dict,
) -> dict:
    """
    The teleoperation loop in C++ while the time < end [s]; rows into `out` (see rollout.teleop).
    """

def slerp_blend(
    X_a: typing.Any, X_b: typing.Any, s: typing.SupportsFloat | typing.SupportsIndex
) -> numpy.typing.NDArray[numpy.float64]:
    """
    Pose (4, 4) s of the way from X_a to X_b (position linear, rotation geodesic).
    """

def swivel_angle(
    S: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[3, 1]"],
    E: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[3, 1]"],
    W: typing.Annotated[numpy.typing.ArrayLike, numpy.float64, "[3, 1]"],
) -> tuple[float, float]:
    """
    (psi [rad], sin of the shoulder-wrist axis's angle to the vertical) of S, E, W (3,) [m].
    """

CIA402_DISABLE_OPERATION: int = 7
CIA402_ENABLE_OPERATION: int = 15
DAMIAO_BITS: tuple = (16, 12, 12, 12, 12)
DAMIAO_KD_MAX: float = 5.0
DAMIAO_KP_MAX: float = 500.0
FAULTS: dict = {
    "non_finite_input": 1,
    "non_finite_torque": 2,
    "position_limit": 4,
    "velocity_limit": 8,
    "force_transient": 16,
    "force_quasi_static": 32,
    "heartbeat_lost": 64,
    "emergency": 128,
    "drive_fault": 256,
    "feedback_stale": 512,
    "master_stale": 1024,
    "overrun": 2048,
    "ft_stale": 4096,
    "node_state": 8192,
    "stop_requested": 16384,
    "torque_clamped": 65536,
    "torque_rate_limited": 131072,
}
IMPEDANCE_DEFAULTS: dict = {
    "Md": 1.5,
    "Bd": 30.0,
    "Kd": 300.0,
    "Md_rot": 0.02,
    "Bd_rot": 1.0,
    "Kd_rot": 10.0,
}
LINK_PACKET_SIZE: int = 264
LINK_REJECTS: tuple = ("malformed", "corrupt", "invalid", "wrong_side", "duplicate", "out_of_order")
MASTER_PACKET_SIZE: int = 104
MASTER_REJECTS: tuple = (
    "malformed",
    "corrupt",
    "invalid",
    "outside",
    "duplicate",
    "out_of_order",
    "jump",
    "speed",
)
MAX_DOF: int = 16

class _LiveChannel:
    """
    Commands to and state from a live C++ run (telesar.sim.LiveRun).
    """
    def __init__(
        self,
        controller: ImpedanceController,
        X_WT0: typing.Any,
        nbody: int,
        ring_capacity: int,
    ) -> None:
        """
        The first command: target X_WT0 (4, 4), the controller's gains and strategy, no observer,
        pace 1, no gate. The controller is copied to validate the gains posted later.
        """
    def pop_records(self) -> dict:
        """
        Every tick's record since the last call, as columns {name: array}, and 'dropped'.
        """
    def post(
        self,
        X_WT0: typing.Any = None,
        V_WT0: typing.Any = None,
        A_WT0: typing.Any = None,
        q_joint0: typing.Any = None,
        qd_joint0: typing.Any = None,
        gains: dict = {},
        redundancy: typing.Any = None,
        observer_gain: typing.Any = None,
        observer_delay: typing.Any = None,
        perturb_body: typing.Any = None,
        perturb_wrench: typing.Any = None,
        pace: typing.Any = None,
        until: typing.Any = None,
        resync_theory: bool = False,
        stop: bool = False,
    ) -> int:
        """
        Posts to the loop (applied at the next tick); what is not given keeps its last posted value.
        Returns the command's serial number. ValueError / TypeError: nothing posted.
        """
    def state(self) -> dict:
        """
        The state after the last tick (see telesar.sim.LiveState).
        """

def _run_live(rollout: _MujocoRollout, tick: ControlTick, channel: _LiveChannel) -> int:
    """
    Runs the live loop until a command says stop (the GIL released); returns the ticks run.
    """

def _run_bilateral(
    master: _MujocoRollout,
    slave: _MujocoRollout,
    master_side: BilateralSide,
    slave_side: BilateralSide,
    master_tick: ControlTick,
    slave_tick: ControlTick,
    operator: SimulatedOperator,
    teleop: TeleopTick,
    slave_geometry: SwivelGeometry,
    to_slave: Channel,
    to_master: Channel,
    X_start: typing.Any,
    ticks: int,
    contact_body: int,
    cfrc_ext: typing.Any,
    out: dict,
) -> int:
    """
    Private: the bilateral loop in C++ for `ticks` periods; rows into `out` (telesar.bilateral.cpp_loop).
    """

TELEOP_DEFAULTS: dict = {"engage_time": 1.0, "feedforward_hz": 15.0, "yaw_filter_hz": 10.0}
