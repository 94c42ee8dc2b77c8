"""Figures of theory against measurement, laid out like the paper's."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

THEORY_COLOR = "tab:blue"
MEASURED_COLOR = "tab:red"


def plot_fig5(cases: Sequence, path: Path | str) -> Path:
    """Fig. 5: displacement from x0 [mm] against time [s], theory blue, measured red.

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
    fig.tight_layout()
    path = Path(path)
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path
