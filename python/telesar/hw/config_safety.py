"""The [safety] table of the robot TOML (telesar.hw.config): the supervisor's limits.

No default is written here: every value not in the file is the C++ core's
(``telesar._core.SafetyLimits(arm)``), so that the TOML, the simulation and the
benchmarks share one set of defaults.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

import telesar._core as _core
from telesar.hw.config_schema import NUMBER, get
from telesar.model import ArmModel

# [safety] key -> (telesar._core.SafetyLimits attribute, unit).
SAFETY_KEYS = {
    "force_transient": ("force_transient", "N"),
    "force_quasi_static": ("force_quasi_static", "N"),
    "quasi_static_time": ("quasi_static_time", "s"),
    "torque_rate_max": ("torque_rate_max", "N m/s"),
    "stop_time": ("stop_time", "s"),
    "stop_damping": ("stop_damping", "N m s/rad"),
    "feedback_stale_time": ("stale_time", "s"),
    "ft_stale_time": ("ft_stale_time", "s"),
    "overrun_time": ("overrun_time", "s"),
}


@dataclass(frozen=True)
class SafetyConfig:
    """The supervisor's limits as loaded ([safety], else the C++ core's defaults)."""

    force_transient: float  # [N] transient contact force that stops the arm
    force_quasi_static: float  # [N] quasi-static contact force ...
    quasi_static_time: float  # [s] ... held this long stops the arm
    torque_rate_max: float  # [N m/s]
    stop_time: float  # [s] the controlled stop, then disabled
    stop_damping: tuple[float, ...]  # [N m s/rad] per joint, in the controlled stop
    feedback_stale_time: float  # [s] drive feedback older than this stops the arm
    ft_stale_time: float  # [s] F/T frames older than this stop the arm
    overrun_time: float  # [s] a tick this late stops the arm


def _damping_ok(value: float | list, n: int) -> bool:
    """A finite number >= 0, or a list of n of them."""
    if isinstance(value, list) and len(value) != n:
        return False
    return all(
        isinstance(x, NUMBER) and not isinstance(x, bool) and np.isfinite(x) and x >= 0
        for x in (value if isinstance(value, list) else [value])
    )


def parse_safety(t: dict, arm: ArmModel) -> SafetyConfig:
    """[safety] values (keys already checked), the core's defaults for the ones not given."""
    core, n, values = _core.SafetyLimits(arm), arm.dof, {}
    for key, (attr, unit) in SAFETY_KEYS.items():
        default = getattr(core, attr)
        if key == "stop_damping":
            value = get(t, key, "safety", (*NUMBER, list), lambda v: _damping_ok(v, n),
                        list(default), what=f"a number >= 0 {unit}, or an array of {n} "
                        "(one per joint)")  # fmt: skip
            values[key] = tuple(float(x) for x in np.broadcast_to(np.asarray(value, float), n))
        else:
            values[key] = float(get(t, key, "safety", NUMBER, lambda v: v > 0, float(default),
                                    what=f"> 0 {unit}"))  # fmt: skip
    if values["force_quasi_static"] > values["force_transient"]:
        raise ValueError(
            f"safety.force_quasi_static: must be <= force_transient "
            f"({values['force_transient']:g} N), got {values['force_quasi_static']:g}"
        )
    return SafetyConfig(**values)


def core_limits(
    safety: SafetyConfig, arm: ArmModel, q_min: list, q_max: list, qd_max: list
) -> _core.SafetyLimits:
    """``_core.SafetyLimits(arm)`` with the joints' limits (q_min, q_max [rad], qd_max
    [rad/s], one per joint) and ``safety``'s values."""
    limits = _core.SafetyLimits(arm)
    limits.q_min = np.asarray(q_min, float)
    limits.q_max = np.asarray(q_max, float)
    limits.qd_max = np.asarray(qd_max, float)
    for key, (attr, _) in SAFETY_KEYS.items():
        value = getattr(safety, key)
        setattr(limits, attr, np.asarray(value, float) if isinstance(value, tuple) else value)
    return limits
