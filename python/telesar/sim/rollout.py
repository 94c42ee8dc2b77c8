"""The Fig. 5 closed loop run in C++ (``telesar._core.MujocoRollout``), the GIL released.

MuJoCo is reached by its C functions, whose addresses come from the mujoco wheel's own
library through ctypes, and by views into the plant's ``mjData``: the extension needs no
MuJoCo headers and works with whatever mujoco version is installed. The C++ loop does what
:class:`telesar.sim.ClosedLoop` does with a :class:`telesar.sim.MujocoArm`, through the
plant's own sensor model (encoders, velocity filter, delay) and with the F/T noise drawn
beforehand from the plant's generator, one row per tick, in the order the Python loop draws it.
"""

from __future__ import annotations

import ctypes
import functools
from pathlib import Path

import mujoco
import numpy as np

from telesar import _core
from telesar.sim.plant import MujocoArm


@functools.cache
def mujoco_functions() -> dict[str, int]:
    """Addresses of mj_step, mj_forward and mj_jacSite in the loaded MuJoCo library."""
    folder = Path(mujoco.__file__).parent
    candidates = sorted(folder.glob("libmujoco.so*")) + sorted(folder.glob("libmujoco*.dylib"))
    candidates += sorted(folder.glob("mujoco*.dll"))
    if not candidates:
        raise RuntimeError(f"no MuJoCo library found beside the mujoco package in {folder}")
    lib = ctypes.CDLL(str(candidates[0]))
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
