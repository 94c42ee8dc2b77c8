"""Validation of the physics profiles (telesar.sim.profiles): values, types, files."""

from __future__ import annotations

import dataclasses
import re

import mujoco
import numpy as np
import pytest

import telesar
from telesar.sim.profiles import PROFILES_TOML, apply_profile, get_profile, load_profiles


def _edited(tmp_path, old: str, new: str):
    """A copy of the bundled profiles file with one line of [realistic] edited."""
    text = PROFILES_TOML.read_text()
    head, realistic = text.split("[realistic]")
    assert old in realistic
    path = tmp_path / "profiles.toml"
    path.write_text(head + "[realistic]" + realistic.replace(old, new, 1))
    return path


@pytest.mark.parametrize(
    ("old", "new", "message"),
    [
        (
            "mass_perturbation = 0.10",
            "mass_perturbation = 1.0",
            "mass_perturbation must be in [0, 1) (the mass scale 1 + U(-p, p) must stay > 0), "
            "got 1.0",
        ),
        (
            "mass_perturbation = 0.10",
            "mass_perturbation = 1.5",
            "mass_perturbation must be in [0, 1)",
        ),
        (
            "mass_perturbation = 0.10",
            "mass_perturbation = -0.1",
            "must be finite and >= 0, got -0.1",
        ),
        ("com_perturbation = 0.005", "com_perturbation = inf", "com_perturbation must be finite"),
        ("delay_ticks = 1", "delay_ticks = 16", "delay_ticks must be in [0, 15], got 16"),
        ("delay_ticks = 1", "delay_ticks = 1.5", "delay_ticks must be an int, got 1.5"),
        ("physics_timestep = 0.0005", "physics_timestep = 0.0", "physics_timestep must be > 0"),
        ("physics_timestep = 0.0005", 'physics_timestep = "fast"', "must be a float, got 'fast'"),
        ("friction = true", "friction = 1", "friction must be a bool, got 1"),
        ("seed = 1", "seed = -1", "seed must be finite and >= 0, got -1"),
        ("seed = 1", "seed = 1180591620717411303424", "seed must be in [0, 2**63), got 1180"),
        (
            "encoder_counts_per_rev = 524288",
            "encoder_counts_per_rev = 4294967296",
            "encoder_counts_per_rev must be in [0, 2**31)",
        ),
        ("velocity_filter_hz = 200.0", "velocity_filter_hz = nan", "velocity_filter_hz must be"),
    ],
)
def test_bad_values_name_the_file_profile_and_key(tmp_path, old, new, message):
    path = _edited(tmp_path, old, new)
    with pytest.raises(ValueError) as info:
        load_profiles(path)
    assert str(info.value).startswith(f"{path}: profile 'realistic': ")
    assert message in str(info.value)


def test_empty_file_and_non_table_entries(tmp_path):
    empty = tmp_path / "empty.toml"
    empty.write_text("# nothing here\n")
    with pytest.raises(ValueError, match=re.escape(f"{empty}: no profiles")):
        load_profiles(empty)
    flat = tmp_path / "flat.toml"
    flat.write_text("ideal = 3\n")
    with pytest.raises(ValueError, match=re.escape(f"{flat}: 'ideal' must be a table [ideal]")):
        load_profiles(flat)


def test_profiles_built_in_python_are_validated_too():
    realistic = get_profile("realistic")
    with pytest.raises(ValueError, match="profile 'realistic': mass_perturbation must be in"):
        dataclasses.replace(realistic, mass_perturbation=1.0)
    with pytest.raises(ValueError, match="profile 'x': delay_ticks must be an int"):
        dataclasses.replace(realistic, name="x", delay_ticks=2.0)


def test_largest_mass_perturbation_keeps_masses_positive():
    # The bound is strict: p just below 1 scales every moving mass by more than 0.
    profile = dataclasses.replace(get_profile("realistic"), mass_perturbation=0.999, seed=3)
    model = mujoco.MjModel.from_xml_path(str(telesar.ARM_XML))
    apply_profile(model, profile)
    moving = np.flatnonzero(model.body_weldid != 0)
    assert np.all(model.body_mass[moving] > 0) and np.all(model.body_inertia[moving] > 0)
