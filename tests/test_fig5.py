"""The Fig. 5 experiment end to end: `telesar fig5`, its files and the numbers that must hold."""

from __future__ import annotations

import contextlib
import csv
import io
import json
import re

import numpy as np
import pytest

from telesar.cli import main


@pytest.fixture(scope="module")
def fig5_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("fig5")
    summary = io.StringIO()
    with contextlib.redirect_stdout(summary), contextlib.redirect_stderr(io.StringIO()):
        assert main(["fig5", "--out", str(out), "--profile", "all"]) == 0
    return out, json.loads((out / "fig5_metrics.json").read_text()), summary.getvalue()


def _ideal(metrics):
    return [c for c in metrics["cases"] if c["profile"] == "ideal"]


def test_files_written(fig5_run):
    out, metrics, summary = fig5_run
    assert (out / "fig5.png").stat().st_size > 20_000
    assert len(metrics["cases"]) == 12
    keys = {
        "axis",
        "Md",
        "Bd",
        "Kd",
        "profile",
        "initial_displacement_m",
        "overshoot_measured",
        "overshoot_theory",
        "rms_error_vs_theory",
        "settling_time_s",
    }
    for case in metrics["cases"]:
        assert keys <= set(case)
        path = out / f"fig5_{case['axis']}_Bd{case['Bd']:g}_{case['profile']}.csv"
        with open(path) as f:
            rows = list(csv.reader(f))
        assert rows[0] == ["t", "x_measured", "x_theory"]
        data = np.array(rows[1:], dtype=float)
        assert data[0, 0] == 0.0 and data[-1, 0] == pytest.approx(2.0)
        assert data[0, 1] == pytest.approx(case["initial_displacement_m"])
    assert "real-time factor" in summary and summary.count("ideal") >= 6


def test_ideal_profile_matches_theory(fig5_run):
    _, metrics, _ = fig5_run
    for case in _ideal(metrics):
        label = f"{case['axis']} Bd={case['Bd']}"
        assert 0.028 < case["initial_displacement_m"] < 0.034, label
        assert case["rms_error_vs_theory"] <= 0.02, label
        assert abs(case["overshoot_measured"] - case["overshoot_theory"]) <= 0.03, label
        assert case["off_axis_drift_m"] < 1e-3, label
        assert case["saturated_ticks"] == 0, label
        expected = 0.57 if case["Bd"] == 7.5 else 0.04
        assert case["overshoot_theory"] == pytest.approx(expected, abs=0.01), label


def test_realistic_profile_runs_and_deviates(fig5_run):
    _, metrics, _ = fig5_run
    real = [c for c in metrics["cases"] if c["profile"] == "realistic"]
    assert len(real) == 6
    for case, ideal in zip(real, _ideal(metrics), strict=True):
        assert np.isfinite(case["rms_error_vs_theory"])
        assert case["rms_error_vs_theory"] > ideal["rms_error_vs_theory"]  # friction shows


def test_observer_brings_the_realistic_response_towards_theory(fig5_run, tmp_path):
    from telesar.control import OBSERVER_GAIN
    from telesar.experiments.fig5 import run_case

    _, metrics, _ = fig5_run
    plain = next(
        c
        for c in metrics["cases"]
        if c["profile"] == "realistic" and c["axis"] == "x" and c["Bd"] == 30.0
    )
    compensated = run_case("x", 30.0, "realistic", observer_gain=OBSERVER_GAIN).metrics
    assert compensated["compensation"] == "momentum_observer"
    assert compensated["rms_error_vs_theory"] < 0.5 * plain["rms_error_vs_theory"]


def test_sweep_results_do_not_depend_on_the_number_of_processes():
    from telesar.experiments.sweep import sweep_fig5

    one = sweep_fig5([10.0, 30.0], axes=["x"], jobs=1)
    two = sweep_fig5([10.0, 30.0], axes=["x"], jobs=2)
    assert one == two and [m["Bd"] for m in one] == [10.0, 30.0]
    with pytest.raises(ValueError, match="jobs"):
        sweep_fig5([10.0], jobs=0)


@pytest.mark.parametrize(
    ("gains", "problem", "settles"),
    [
        # Held from tick 0, the arm rests at its target until the push excites the mode.
        ({"Kd": 1e5, "Bd": 1.0}, "omega_n*dt = sqrt(Kd/Md)*dt = 0.258 exceeds 0.2", True),
        ({"Md": 1e-3, "Bd": 30.0}, "Bd/Md*dt = 30 exceeds 0.25", False),
        ({"Kd": 1e4, "Bd": 1.0}, "rendered damping ratio -0.0163 <= 0", True),
    ],
)
def test_gains_the_control_rate_cannot_render_warn_and_are_stopped(gains, problem, settles):
    """The run goes unstable; the supervisor stops it as it would stop the real arm, and says
    so: before the push (no case to measure: an error) or during it (flagged metrics)."""
    from telesar.analysis import SupervisorStopWarning, UnrenderableImpedanceWarning
    from telesar.experiments.fig5 import run_case

    with pytest.warns(UnrenderableImpedanceWarning, match=re.escape(problem)):
        if not settles:
            with pytest.raises(RuntimeError, match="supervisor stopped the arm while it settled"):
                run_case("x", **gains)
            return
        with pytest.warns(SupervisorStopWarning, match="the push along x was stopped by the "
                          "safety supervisor"):  # fmt: skip
            metrics = run_case("x", **gains).metrics
    assert metrics["renderable"] is False and metrics["stopped_by"] is not None
    assert metrics["safety"]["state"] == "disabled" and metrics["safety"]["latched"]
    assert any(problem in p for p in metrics["problems"])


def test_papers_gains_run_without_a_warning():
    import warnings

    from telesar.experiments.fig5 import run_case

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        metrics = run_case("x", 30.0).metrics
    assert metrics["renderable"] is True and metrics["diverged"] is False
    assert metrics["peak_displacement_m"] <= metrics["energy_bound_m"] + 1e-9


def test_a_bad_model_is_refused_once_before_any_case_runs(tmp_path, capsys):
    from telesar.cli import main

    model = tmp_path / "arm.xml"
    model.write_text('<mujoco><custom><text name="telesar_redundant_joint" data="j"/></custom>'
                     '<worldbody><body name="b"><joint name="j" type="hinge"/><geom size="0.1"/>'
                     "</body></worldbody></mujoco>")  # fmt: skip
    out = tmp_path / "out"
    assert main(["fig5", "--model", str(model), "--out", str(out), "--profile", "ideal"]) == 2
    captured = capsys.readouterr()
    assert captured.err == "telesar fig5: unknown site 'tool'; the model has []\n"
    assert "cells" not in captured.err and not out.exists()
