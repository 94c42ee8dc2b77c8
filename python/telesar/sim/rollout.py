"""The Fig. 5 closed loop run in C++ (``telesar._core.MujocoRollout``), the GIL released.

MuJoCo is reached by its C functions, whose addresses come from the mujoco wheel's own
library through ctypes, and by views into the plant's ``mjData``: the extension needs no
MuJoCo headers and works with whatever mujoco version is installed. The C++ loop does what
:class:`telesar.sim.ClosedLoop` does with a :class:`telesar.sim.MujocoArm` whose sensors are
exact and undelayed (the "ideal" profile); :func:`supports` says whether a plant qualifies.
"""

from __future__ import annotations

import ctypes
import functools
from pathlib import Path

import mujoco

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
    """True if the C++ loop reproduces ``plant``'s sensors (exact, no noise, no delay)."""
    p = plant.profile
    return (
        p.encoder_counts_per_rev == 0
        and not p.velocity_from_encoders
        and p.ft_force_noise == 0.0
        and p.ft_torque_noise == 0.0
        and p.delay_ticks == 0
        and plant.model.nu == plant.model.nv == plant.arm.dof
        and plant.enabled
    )


def rollout(plant: MujocoArm) -> _core.MujocoRollout:
    """The C++ loop on ``plant``'s model and data (which it advances in place)."""
    if not supports(plant):
        raise ValueError(
            f"the C++ loop needs exact, undelayed sensors; profile '{plant.profile.name}' has not"
        )
    m, d = plant.model, plant.data
    views = {
        "qpos": d.qpos,
        "qvel": d.qvel,
        "ctrl": d.ctrl,
        "xfrc_applied": d.xfrc_applied,
        "xipos": d.xipos,
        "site_xpos": d.site_xpos,
        "sensordata": d.sensordata,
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
        float(d.time),
    )
