"""The Fig. 5 closed loop run in C++ (``telesar._core.MujocoRollout``), the GIL released.

MuJoCo is reached by its C functions, whose addresses come from the mujoco wheel's own
library through ctypes, and by views into the plant's ``mjData``: the extension needs no
MuJoCo headers and works with whatever mujoco version is installed. The C++ loop does what
:class:`telesar.sim.ClosedLoop` does with a :class:`telesar.sim.MujocoArm`, through the
plant's own sensor model (encoders, velocity filter, delay) and with the F/T noise drawn
beforehand from the plant's generator, one row per tick, in the order the Python loop draws it.
"""

from __future__ import annotations

import contextlib
import ctypes
import functools
import time
from pathlib import Path

import mujoco
import numpy as np

from telesar import _core
from telesar.sim.plant import MujocoArm


@functools.cache
def _library() -> ctypes.CDLL:
    """The MuJoCo library the mujoco package loaded."""
    folder = Path(mujoco.__file__).parent
    candidates = sorted(folder.glob("libmujoco.so*")) + sorted(folder.glob("libmujoco*.dylib"))
    candidates += sorted(folder.glob("mujoco*.dll"))
    if not candidates:
        raise RuntimeError(f"no MuJoCo library found beside the mujoco package in {folder}")
    return ctypes.CDLL(str(candidates[0]))


@contextlib.contextmanager
def without_profiling_timer():
    """MuJoCo's profiling timer (``mjcb_time``, which the mujoco bindings set) off meanwhile.

    It only fills ``mjData.timer`` (about 20 clock reads per step, 7 % of the C++ loop's
    time); no number of the simulation depends on it. Restored afterwards."""
    try:
        timer = ctypes.c_void_p.in_dll(_library(), "mjcb_time")
    except ValueError:  # a MuJoCo without the symbol: nothing to switch off
        yield
        return
    saved, timer.value = timer.value, None
    try:
        yield
    finally:
        timer.value = saved


@functools.cache
def mujoco_functions() -> dict[str, int]:
    """Addresses of mj_step, mj_forward and mj_jacSite in the loaded MuJoCo library."""
    lib = _library()
    return {
        name: ctypes.cast(getattr(lib, symbol), ctypes.c_void_p).value
        for name, symbol in (
            ("step", "mj_step"),
            ("forward", "mj_forward"),
            ("jac_site", "mj_jacSite"),
            ("forward_skip", "mj_forwardSkip"),
            ("euler", "mj_Euler"),
            ("implicit", "mj_implicit"),
        )
    }


def _functions_for(m: mujoco.MjModel) -> dict:
    """The function table for ``m``: a split step where its integrator allows one."""
    table = dict(mujoco_functions())
    integrator = {
        int(mujoco.mjtIntegrator.mjINT_EULER): table["euler"],
        int(mujoco.mjtIntegrator.mjINT_IMPLICIT): table["implicit"],
        int(mujoco.mjtIntegrator.mjINT_IMPLICITFAST): table["implicit"],
    }.get(int(m.opt.integrator))  # RK4: whole mj_step calls
    table["integrate"] = integrator
    table["stage_vel"] = int(mujoco.mjtStage.mjSTAGE_VEL)
    return table


def supports(plant: MujocoArm) -> bool:
    """True if the C++ loop can drive ``plant``: one motor per joint, drives enabled."""
    return plant.model.nu == plant.model.nv == plant.arm.dof and plant.enabled


def rollout(plant: MujocoArm, max_ticks: int) -> _core.MujocoRollout:
    """The C++ loop on ``plant``'s model and data (which it advances in place) for at most
    ``max_ticks`` control ticks: the plant's generator draws their F/T noise now."""
    if not supports(plant):
        raise ValueError("the C++ loop needs one motor per joint and the drives enabled")
    if max_ticks < 1:
        raise ValueError("max_ticks must be >= 1")
    m, d = plant.model, plant.data
    noise = np.ascontiguousarray(plant.draw_noise(max_ticks))
    views = {
        "qpos": d.qpos,
        "qvel": d.qvel,
        "ctrl": d.ctrl,
        "xfrc_applied": d.xfrc_applied,
        "xipos": d.xipos,
        "site_xpos": d.site_xpos,
        "sensordata": d.sensordata,
        "actuator_force": d.actuator_force,
        "noise": noise,
    }
    return _core.MujocoRollout(
        _functions_for(m),
        m._address,
        d._address,
        views,
        m.nv,
        m.opt.timestep,
        plant.substeps,
        plant._tool,
        plant._hand,
        plant._force.start,
        plant._torque.start,
        plant.sensors,
        float(d.time),
    )


def teleop(
    plant: MujocoArm,
    controller: _core.ImpedanceController,
    tick: _core.TeleopTick,
    slave: _core.SwivelGeometry,
    end: float,
    q0: np.ndarray,
    X_M: np.ndarray,
    f_S: np.ndarray,
) -> tuple[dict[str, np.ndarray], dict]:
    """The teleoperation loop in C++ on ``plant`` while its time is < ``end`` [s].

    ``X_M`` (ticks, 4, 4): the master's pose at every tick (slave world); ``f_S``
    (samples, 3) [m/s^2]: the elbow accelerometer's readings in the order the tick reads
    them; ``q0`` (dof,) [rad]: the joints the mapping starts from. Returns the rows (t,
    target, slave, slave_R (ticks, 3, 3), estimated_swivel, slave_swivel, yaw_target, tau,
    q; one per tick run) and {"ticks", "samples_used", "saturated_ticks", "wall_time"}, the
    wall time [s] being that of the ticks alone (the set-up excluded, as for the push)."""
    n, dof = len(X_M), plant.arm.dof
    loop = rollout(plant, max(n, 1))
    shapes = {
        "t": (n,),
        "target": (n, 3),
        "slave": (n, 3),
        "slave_R": (n, 3, 3),
        "estimated_swivel": (n,),
        "slave_swivel": (n,),
        "yaw_target": (n,),
        "tau": (n, dof),
        "q": (n, dof),
    }
    out = {k: np.empty(s) for k, s in shapes.items()}
    args = (
        np.asarray(q0, dtype=float),
        np.ascontiguousarray(X_M, dtype=float),
        np.ascontiguousarray(f_S, dtype=float).reshape(-1, 3),
    )
    with without_profiling_timer():
        start = time.perf_counter()
        result = _core.run_teleop(
            loop, controller, tick, slave, plant.data.site_xmat, end, *args, out
        )
        result["wall_time"] = time.perf_counter() - start
    return {k: v[: result["ticks"]] for k, v in out.items()}, result
