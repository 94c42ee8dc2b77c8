"""Figures of theory against measurement, laid out like the paper's."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

THEORY_COLOR = "tab:blue"
MEASURED_COLOR = "tab:red"


def plot_fig5(cases: Sequence, path: Path | str) -> Path:
    """Fig. 5: displacement from the rest position [mm] against time [s], theory blue, measured red.

    One row per (profile, Bd), one column per pushed axis; ``cases`` are
    :class:`telesar.experiments.fig5.Fig5Case`.
    """
    rows = list(dict.fromkeys((c.profile, c.Bd) for c in cases))
    cols = list(dict.fromkeys(c.axis for c in cases))
    fig, axes = plt.subplots(
        len(rows), len(cols), figsize=(4.2 * len(cols), 2.8 * len(rows)), sharex=True, squeeze=False
    )
    for case in cases:
        ax = axes[rows.index((case.profile, case.Bd))][cols.index(case.axis)]
        ax.plot(case.t, case.x_theory * 1e3, color=THEORY_COLOR, lw=1.5, label="theory")
        ax.plot(case.t, case.x_measured * 1e3, color=MEASURED_COLOR, lw=1.2, label="measured")
        ax.axhline(0.0, color="0.6", lw=0.6)
        m = case.metrics
        ax.set_title(
            f"{case.axis}, Bd = {case.Bd:g} N s/m, {case.profile}\n"
            f"overshoot {m['overshoot_measured']:.2f} (theory {m['overshoot_theory']:.2f}), "
            f"rms {m['rms_error_vs_theory']:.3f}",
            fontsize=9,
        )
        ax.grid(alpha=0.3)
    for ax in axes[-1]:
        ax.set_xlabel("time after release [s]")
    for row in axes:
        row[0].set_ylabel("displacement [mm]")
    axes[0][0].legend(loc="upper right", fontsize=8)
    case = cases[0]
    fig.suptitle(
        f"Step response of the target impedance (Md = {case.metrics['Md']:g} kg, "
        f"Kd = {case.metrics['Kd']:g} N/m)"
    )
    return _save(fig, path)


VARIANT_COLORS = {"ours": "tab:red", "paper": "tab:orange", "pseudo_inverse": "tab:green"}


def _profile_grid(runs: Sequence):
    """Profiles of the runs, and a figure with a tall and a short panel per profile."""
    profiles = list(dict.fromkeys(r.profile for r in runs))
    fig, axes = plt.subplots(
        2,
        len(profiles),
        figsize=(6.5 * len(profiles), 6.0),
        sharex=True,
        squeeze=False,
        gridspec_kw={"height_ratios": [2, 1]},
    )
    return profiles, fig, axes


def _save(fig, path: Path | str) -> Path:
    """Lays out, writes and closes the figure."""
    fig.tight_layout()
    path = Path(path)
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def plot_fig7(runs: Sequence, path: Path | str) -> Path:
    """Fig. 7: master's hand x (blue) and the slave's (red) against time; below, the error."""
    profiles, fig, axes = _profile_grid(runs)
    for col, profile in enumerate(profiles):
        top, bottom = axes[0][col], axes[1][col]
        mine = [r for r in runs if r.profile == profile]
        main = next((r for r in mine if r.variant == "ours"), mine[0])
        s = main.series
        x_ref = s["x_master"][0]
        top.plot(s["t"], (s["x_master"] - x_ref) * 1e3, color=THEORY_COLOR, lw=1.5, label="master")
        top.plot(
            s["t"],
            (s["x_slave"] - x_ref) * 1e3,
            color=MEASURED_COLOR,
            lw=1.0,
            label=f"slave ({main.variant})",
        )
        top.set_ylabel("hand x [mm]")
        top.set_title(
            f"{profile}: max error {main.metrics['max_error_m'] * 1e3:.2f} mm, "
            f"steady state {main.metrics['steady_state_error_m'] * 1e3:.2f} mm",
            fontsize=9,
        )
        top.legend(fontsize=8, loc="upper right")
        for r in mine:
            bottom.plot(
                r.series["t"],
                r.series["error"] * 1e3,
                lw=0.9,
                color=VARIANT_COLORS.get(r.variant),
                label=r.variant,
            )
        bottom.set_ylabel("slave - master [mm]")
        bottom.set_xlabel("time [s]")
        bottom.legend(fontsize=8, loc="upper right")
        for ax in (top, bottom):
            ax.grid(alpha=0.3)
    m = runs[0].metrics
    fig.suptitle(
        "Unilateral master-slave: hand tracking along x "
        f"(Md {m['Md']:g} kg, Bd {m['Bd']:g} N s/m, Kd {m['Kd']:g} N/m)"
    )
    return _save(fig, path)


def plot_elbow(runs: Sequence, path: Path | str) -> Path:
    """Operator's and slave's swivel angles against time, and the slave's hand drift."""
    profiles, fig, axes = _profile_grid(runs)
    for col, profile in enumerate(profiles):
        top, bottom = axes[0][col], axes[1][col]
        mine = [r for r in runs if r.profile == profile]
        s0 = mine[0].series
        top.plot(s0["t"], np.degrees(s0["swivel_operator"]), color="k", lw=1.8, label="operator")
        top.plot(
            s0["t"],
            np.degrees(s0["swivel_estimated"]),
            color="0.5",
            lw=0.8,
            ls="--",
            label="elbow-sensor estimate",
        )
        for r in mine:
            color = VARIANT_COLORS.get(r.variant)
            top.plot(
                r.series["t"],
                np.degrees(r.series["swivel_slave"]),
                color=color,
                lw=1.0,
                label=f"slave: {r.variant}",
            )
            bottom.plot(
                r.series["t"], r.series["hand_drift"] * 1e3, color=color, lw=1.0, label=r.variant
            )
        top.set_ylabel("swivel angle [deg]")
        top.set_title(f"{profile}: the operator's hand held still, the elbow swinging", fontsize=9)
        top.legend(fontsize=8, loc="lower left")
        bottom.set_ylabel("slave hand drift [mm]")
        bottom.set_xlabel("time [s]")
        for ax in (top, bottom):
            ax.grid(alpha=0.3)
    return _save(fig, path)
