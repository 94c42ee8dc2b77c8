"""The set-up checks of :class:`telesar.hw.damiao_arm.DamiaoArm` and what they say.

Each refusal names the joint, what was read and what to do: a motor that does not answer (its
power, ids, bit rate), a motor of another model (its PMAX/VMAX/TMAX registers), a first position
outside the joint's limits (a stale zero, or a turn lost while unpowered: the motors count one
turn about their saved zero at power-up [M4310 "输出轴单圈绝对位置"]).
"""

from __future__ import annotations

import numpy as np

from telesar.hw import damiao as dm
from telesar.hw.config_damiao import DamiaoJointConfig
from telesar.hw.config_types import BusConfig

ZERO_MARGIN = 0.05  # [rad] the first position may lie this far beyond a limit (the stops)
REGISTER_TOLERANCE = 1e-4  # relative: float32 registers against the catalogue's ranges


class MotorError(RuntimeError):
    """A motor's set-up was refused (it says which joint and what to do)."""


def silent(j: DamiaoJointConfig, bus: BusConfig, what: str) -> MotorError:
    """No answer to ``what`` from the motor of joint j."""
    code = dm.can_br_code(bus.bitrate, bus.data_bitrate if bus.fd else None)
    return MotorError(
        f"{j.name}: no answer to {what} from the motor at CAN id {j.can_id:#04x} on {j.bus} "
        f"(expected on master id {j.master_id:#05x}): is it powered and wired, are its ESC_ID "
        f"and MST_ID these (OpenArm's set-up: docs '1. Motor ID'), and is its CAN_BR "
        f"(register 35) {code}, this bus's rate?"
    )


def check_model(j: DamiaoJointConfig, ranges: tuple[float, float, float]) -> None:
    """Refuses a motor whose PMAX [rad], VMAX [rad/s], TMAX [N m] are not j.motor's."""
    L, tol = j.limits, REGISTER_TOLERANCE
    if np.allclose(ranges, (L.p_max, L.v_max, L.t_max), rtol=tol):
        return
    found = [name for name, M in dm.CATALOGUE.items()
             if np.allclose(ranges, (M.p_max, M.v_max, M.t_max), rtol=tol)]  # fmt: skip
    model = found[0] if found else "no catalogue model"
    raise MotorError(
        f"{j.name}: the motor at CAN id {j.can_id:#04x} reads PMAX {ranges[0]:g} rad, VMAX "
        f"{ranges[1]:g} rad/s, TMAX {ranges[2]:g} N m: {model}'s ranges, not the "
        f"{j.motor}'s the configuration names (motor = ...): fix the configuration, or the "
        "motor's PMAX/VMAX/TMAX registers"
    )


def check_zero(j: DamiaoJointConfig, q: float, config_name: str) -> None:
    """Refuses a first position q [rad] outside j's limits (and ZERO_MARGIN)."""
    if j.lower - ZERO_MARGIN <= q <= j.upper + ZERO_MARGIN:
        return
    raise MotorError(
        f"{j.name}: reads {q:.3f} rad at start, outside its limits [{j.lower:.3f}, "
        f"{j.upper:.3f}] rad (+-{ZERO_MARGIN} rad): the motor's zero is stale, or the joint was "
        "turned more than half a turn from its zero while unpowered (the motor counts one turn "
        "about its saved zero). Torque from this reading could drive the joint into its stop. "
        "Re-zero: move the arm to OpenArm's zero position and set the motor's zero "
        "(openarm-can-set-zero, or the 0xFE frame with the motor disabled), or correct "
        f"zero_offset in {config_name}"
    )
