"""Physics profiles of the MuJoCo plant ("ideal", "realistic"), read from config/profiles.toml."""

from __future__ import annotations

import math
import sys
from dataclasses import dataclass, fields
from pathlib import Path

import mujoco
import numpy as np

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

PROFILES_TOML = Path(__file__).resolve().parents[1] / "config" / "profiles.toml"


# Ranges of numeric keys beyond "finite and >= 0": (test, the range in words); the
# SensorModel's own limits for the sensor keys.
_MAX_DELAY = 15  # telesar::sim::SensorModel::kMaxDelay
_RANGES = {
    "physics_timestep": (lambda v: v > 0, "> 0"),
    "mass_perturbation": (lambda v: v < 1, "in [0, 1) (the mass scale 1 + U(-p, p) must stay > 0)"),
    "encoder_counts_per_rev": (lambda v: v < 2**31, "in [0, 2**31)"),
    "delay_ticks": (lambda v: v <= _MAX_DELAY, f"in [0, {_MAX_DELAY}]"),
    "seed": (lambda v: v < 2**63, "in [0, 2**63)"),
}


@dataclass(frozen=True)
class Profile:
    """One physics profile; see config/profiles.toml for the meaning and units of each field.

    Validated on construction: ValueError naming the profile and the field.
    """

    name: str
    description: str
    physics_timestep: float
    friction: bool
    damping: bool
    mass_perturbation: float
    com_perturbation: float
    encoder_counts_per_rev: int
    velocity_from_encoders: bool
    velocity_filter_hz: float
    ft_force_noise: float
    ft_torque_noise: float
    delay_ticks: int
    seed: int

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            ok = {
                "str": isinstance(value, str),
                "bool": isinstance(value, bool),
                "int": isinstance(value, int) and not isinstance(value, bool),
                "float": isinstance(value, (int, float)) and not isinstance(value, bool),
            }[f.type]
            where = f"profile '{self.name}': {f.name}"
            if not ok:
                article = "an" if f.type == "int" else "a"
                raise ValueError(f"{where} must be {article} {f.type}, got {value!r}")
            # math.isfinite: an int of any size (np.isfinite refuses those beyond 64 bits).
            if f.type in ("int", "float") and not (math.isfinite(value) and value >= 0):
                raise ValueError(f"{where} must be finite and >= 0, got {value!r}")
            if f.name in _RANGES and not _RANGES[f.name][0](value):
                raise ValueError(f"{where} must be {_RANGES[f.name][1]}, got {value!r}")


def _check(name: str, values: object, where: str) -> Profile:
    """One profile's table as a Profile; errors name the file ``where``, the profile and the key."""
    if not isinstance(values, dict):
        raise ValueError(f"{where}: '{name}' must be a table [{name}] of keys, got {values!r}")
    expected = {f.name for f in fields(Profile)} - {"name"}
    unknown = set(values) - expected
    if unknown:
        raise ValueError(f"{where}: profile '{name}': unknown keys {sorted(unknown)}")
    missing = expected - set(values)
    if missing:
        raise ValueError(f"{where}: profile '{name}': missing keys {sorted(missing)}")
    try:
        return Profile(name=name, **values)
    except ValueError as error:
        raise ValueError(f"{where}: {error}") from None


def load_profiles(path: Path | str = PROFILES_TOML) -> dict[str, Profile]:
    """Every profile of a TOML file, validated (ValueError naming the file, profile and key)."""
    try:
        with open(path, "rb") as f:
            table = tomllib.load(f)
    except (OSError, tomllib.TOMLDecodeError) as error:
        raise ValueError(f"cannot read profiles from '{path}': {error}") from error
    if not table:
        raise ValueError(f"{path}: no profiles (expected tables such as [ideal])")
    return {name: _check(name, values, str(path)) for name, values in table.items()}


def get_profile(profile: str | Profile) -> Profile:
    """A profile by name ("ideal", "realistic") or as given."""
    if isinstance(profile, Profile):
        return profile
    profiles = load_profiles()
    if profile not in profiles:
        raise ValueError(f"unknown profile '{profile}'; choose one of {list(profiles)}")
    return profiles[profile]


def apply_profile(model: mujoco.MjModel, profile: Profile) -> None:
    """Turns a nominal model into the plant of ``profile``, in place (seeded)."""
    rng = np.random.default_rng(profile.seed)
    model.opt.timestep = profile.physics_timestep
    if not profile.friction:
        model.dof_frictionloss[:] = 0.0
    if not profile.damping:
        model.dof_damping[:] = 0.0
    moving = np.flatnonzero(model.body_weldid != 0)
    scale = 1.0 + rng.uniform(-profile.mass_perturbation, profile.mass_perturbation, moving.size)
    model.body_mass[moving] *= scale
    model.body_inertia[moving] *= scale[:, None]
    shift = rng.uniform(-profile.com_perturbation, profile.com_perturbation, (moving.size, 3))
    model.body_ipos[moving] += shift
    mujoco.mj_setConst(model, mujoco.MjData(model))
