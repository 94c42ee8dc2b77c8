"""Physics profiles of the MuJoCo plant ("ideal", "realistic"), read from config/profiles.toml."""

from __future__ import annotations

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


@dataclass(frozen=True)
class Profile:
    """One physics profile; see config/profiles.toml for the meaning and units of each field."""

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


def _check(name: str, values: dict) -> Profile:
    expected = {f.name: f.type for f in fields(Profile) if f.name != "name"}
    unknown = set(values) - set(expected)
    if unknown:
        raise ValueError(f"profile '{name}': unknown keys {sorted(unknown)}")
    missing = set(expected) - set(values)
    if missing:
        raise ValueError(f"profile '{name}': missing keys {sorted(missing)}")
    for key, kind in expected.items():
        value = values[key]
        ok = {
            "str": isinstance(value, str),
            "bool": isinstance(value, bool),
            "int": isinstance(value, int) and not isinstance(value, bool),
            "float": isinstance(value, (int, float)) and not isinstance(value, bool),
        }[kind]
        if not ok:
            raise ValueError(f"profile '{name}': {key} must be a {kind}, got {value!r}")
        if kind in ("int", "float") and not (np.isfinite(value) and value >= 0):
            raise ValueError(f"profile '{name}': {key} must be finite and >= 0, got {value!r}")
    if not values["physics_timestep"] > 0:
        raise ValueError(f"profile '{name}': physics_timestep must be > 0")
    return Profile(name=name, **values)


def load_profiles(path: Path | str = PROFILES_TOML) -> dict[str, Profile]:
    """Every profile of a TOML file, validated (ValueError naming the profile and key)."""
    try:
        with open(path, "rb") as f:
            table = tomllib.load(f)
    except (OSError, tomllib.TOMLDecodeError) as error:
        raise ValueError(f"cannot read profiles from '{path}': {error}") from error
    return {name: _check(name, values) for name, values in table.items()}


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
