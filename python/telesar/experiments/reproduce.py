"""Every experiment of the paper in both profiles, and a summary beside the paper's numbers."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import numpy as np

from telesar.analysis import SETTLING_BAND
from telesar.control import OBSERVER_GAIN
from telesar.experiments.bilateral import run_experiment as run_bilateral
from telesar.experiments.cells import ExecutorSpec, open_executor
from telesar.experiments.fig5 import KD, MD, RECORD, run_fig5
from telesar.experiments.teleop import STEADY_WINDOW, VARIANTS, run_experiment
from telesar.render import render_strip
from telesar.teleop.operator import scripted
from telesar.teleop.session import run

PROFILES = ["ideal", "realistic"]
STRIP_TIMES = {"elbow": (1.4, 2.6, 4.4, 5.5), "wave": (0.5, 2.0, 2.25, 2.5, 2.75)}  # [s]


def render_strips(out: Path) -> dict[str, str]:
    """The slave (ours, ideal profile) at a few instants of the elbow and waving scenarios."""
    status = {}
    strategy, mapping, gain = VARIANTS["ours"]
    for scenario, times in STRIP_TIMES.items():
        log, _ = run(scripted(scenario), "ideal", strategy, mapping, observer_gain=gain)
        a = log.arrays()
        rows = [int(np.searchsorted(a["t"], t)) for t in times]
        labels = [f"{scenario}, t = {t:g} s" for t in times]
        reason = render_strip(a["q"][rows], labels, out / f"strip_{scenario}.png")
        status[scenario] = reason or f"strip_{scenario}.png"
    return status


DEG = 180.0 / np.pi  # [deg/rad]
# The metric columns of each experiment's table, in summary.md and on the terminal:
# (title with its unit, metric key, scale from the metric's SI unit, decimals).
COLUMNS = {
    "fig5": (
        ("x(0) [mm]", "initial_displacement_m", 1e3, 2),
        ("overshoot", "overshoot_measured", 1.0, 3),
        ("theory", "overshoot_theory", 1.0, 3),
        ("rms error / x(0)", "rms_error_vs_theory", 1.0, 4),
        ("settling [s]", "settling_time_s", 1.0, 3),
        ("off-axis [mm]", "off_axis_drift_m", 1e3, 2),
    ),
    "fig7": (
        ("max error [mm]", "max_error_m", 1e3, 2),
        ("steady-state error [mm]", "steady_state_error_m", 1e3, 2),
        ("rms error [mm]", "rms_error_m", 1e3, 2),
    ),
    "elbow": (
        ("hand drift [mm]", "hand_position_drift_m", 1e3, 2),
        ("hand rotation [deg]", "hand_orientation_drift_rad", DEG, 2),
        ("operator swivel [deg]", "swivel_amplitude_rad", DEG, 1),
        ("swivel tracking rms [deg]", "swivel_tracking_rms_rad", DEG, 2),
    ),
    "bilateral": (
        ("pos. error max [mm]", "position_error_max_m", 1e3, 2),
        ("force error", "force_error_steady_rel", 1.0, 3),
        ("K felt [N/m]", "perceived_stiffness_n_per_m", 1.0, 0),
        ("K env [N/m]", "env_stiffness_n_per_m", 1.0, 0),
        ("peak force [N]", "peak_contact_force_n", 1.0, 2),
        ("losses", "contact_losses", 1.0, 0),
        ("effort rms [N]", "operator_effort_free_rms_n", 1.0, 2),
        ("Z_t dev [dB]", "transparency_db_max_dev", 1.0, 2),
        ("swivel rms [deg]", "swivel_error_rms_deg", 1.0, 2),
        ("energy gen. [mJ]", "energy_generated_j", 1e3, 3),
        ("stable", "stable", 1.0, 0),
    ),
}
# What the columns mean, printed under each table.
NOTES = {
    "fig5": "x(0): the hand's displacement from its rest position at release. overshoot: the "
    "largest excursion past the rest position, as a fraction of x(0) (theory: the target "
    "impedance's). rms error: RMS of measured minus theory, as a fraction of x(0). settling: "
    "time after release until |x| "
    f"stays within {SETTLING_BAND:.0%} of x(0); '-': not within the {RECORD:g} s recorded. "
    "off-axis: the largest displacement across the pushed axis.",
    "fig7": "Error: slave hand x minus master hand x, after engagement and the first dwell; "
    f"steady state: the worst dwell's mean |error| over its last {STEADY_WINDOW:g} s.",
    "elbow": "While the elbow swings: hand drift and rotation of the slave's hand from the start "
    "of the swing; operator swivel: the swing's amplitude; swivel tracking: RMS of the slave's "
    "swivel angle minus the operator's.",
    "bilateral": "Position error: |master handle - slave tool|. Force error: |F_h + F_e| / |F_e| "
    "held in contact. K felt: slope of the operator's force over the master's position while "
    "pressing (K env: the environment's). Losses: contact ending after the first touch before "
    "the release. Effort: rms |F_h| in free motion. Z_t dev: the largest |20 log10(|Z_t| / "
    "|Z_ideal|)| over 0.1-5 Hz, Z_ideal = Z_e + Md s^2 + Bd s. Swivel: rms of the slave's "
    "elbow swivel minus the operator's after the engagement (the elbow scenario swings it 30 "
    "deg). Energy generated: the most the two-port gave out beyond what it took in (> 0: not "
    "passive). Stable: no divergence, no growing or sustained oscillation while held still.",
}


def cell(metrics: dict, key: str, scale: float, digits: int) -> str:
    """One metric as shown in a table; '-' for a metric without a value (None)."""
    x = metrics[key]
    if isinstance(x, bool):
        return "yes" if x else "no"
    return "-" if x is None else f"{x * scale:.{digits}f}"


def cells(kind: str, metrics: dict) -> list[str]:
    """The metric cells of one row of ``kind``'s table (see COLUMNS)."""
    return [cell(metrics, key, scale, digits) for _, key, scale, digits in COLUMNS[kind]]


def _label(value: str | None) -> str:
    """A configuration name in a table: "none" where there is none (None)."""
    return "none" if value is None else str(value)


def _table(head: list[str], rows: list[list[str]]) -> list[str]:
    lines = [f"| {' | '.join(head)} |", "|" + "---|" * len(head)]
    return lines + [f"| {' | '.join(row)} |" for row in rows]


def summary(fig5, fig7, elbow, strips, bilateral: list[dict] | None = None) -> str:
    """summary.md: our numbers beside the paper's."""
    titles = {kind: [c[0] for c in columns] for kind, columns in COLUMNS.items()}
    lines = [
        "# telesar: the paper's experiments reproduced in MuJoCo",
        "",
        "Generated by `telesar reproduce`. Paper: Study on Teleexistence XL (impedance control "
        "of an anthropomorphic slave arm). Ours: the bundled 7-DOF arm, physics profiles "
        "`ideal` and `realistic` (friction, damping, 10 % mass / 5 mm com errors, sensor "
        "noise, one-tick delay).",
        "",
        f"## Fig. 5: push about 3 cm, let go (Md {MD:g} kg, Kd {KD:g} N/m)",
        "",
        "The paper: at Bd = 7.5 N s/m the tip overshoots as the theory says; at Bd = 30 the "
        "overshoot disappears; measured and theoretical curves differ by modelling errors.",
        "",
    ]
    rows = [
        [c.profile, c.metrics["compensation"], c.axis, f"{c.Bd:g}", *cells("fig5", c.metrics)]
        for c in fig5
    ]
    head = ["profile", "compensation", "axis", "Bd [N s/m]", *titles["fig5"]]
    lines += [*_table(head, rows), "", NOTES["fig5"], ""]
    lines += ["## Fig. 7: master-slave tracking along x (Bd 30 N s/m)", ""]
    paper = ["paper (real arm)", "-", "shoulder yaw PD", "elbow sensor 1:1", "none", "7", "3", "-"]
    rows = [paper] + [
        [r.profile, r.variant, r.metrics["strategy"], _label(r.metrics["mapping"]),
         r.metrics["compensation"], *cells("fig7", r.metrics)]
        for r in fig7
    ]  # fmt: skip
    head = ["profile", "variant", "strategy", "mapping", "compensation", *titles["fig7"]]
    lines += [*_table(head, rows), "", NOTES["fig7"], ""]
    lines += [
        "## The elbow experiment: hand still, elbow swinging 30 deg",
        "",
        "The paper: the slave follows the operator's elbow (with the pseudo-inverse it could "
        "not: the hand fixed freezes the arm).",
        "",
    ]
    rows = [
        [r.profile, r.variant, _label(r.metrics["mapping"]), *cells("elbow", r.metrics)]
        for r in elbow
    ]
    head = ["profile", "variant", "mapping", *titles["elbow"]]
    lines += [*_table(head, rows), "", NOTES["elbow"], ""]
    if bilateral:
        lines += [
            "## Bilateral: the operator feels what the slave touches (the paper's future work)",
            "",
            "docs/bilateral.md. Realistic profile; wall 10 kN/m, soft object 500 N/m, the "
            "operator pressing to about 10 N; `unilateral` is the paper's system.",
            "",
        ]
        rows = [[r["scenario"], r["architecture"], *cells("bilateral", r)] for r in bilateral]
        head = ["scenario", "architecture", *titles["bilateral"]]
        lines += [*_table(head, rows), "", NOTES["bilateral"], ""]
    lines += ["## Pictures", "", "`fig5.png`, `fig7.png`, `elbow.png`"]
    lines += [f"- {k}: {v}" for k, v in strips.items()]
    return "\n".join(lines) + "\n"


def reproduce(
    out: Path | str,
    progress: Callable[[int, int, str], None] | None = None,
    executor: ExecutorSpec = 0,
) -> Path:
    """Runs everything into ``out``; returns the path of summary.md. The Fig. 5 and bilateral
    sweeps on ``executor`` (:mod:`telesar.experiments.sweep`; 0: one local process per core,
    started once for both)."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    with open_executor(executor) as pool:
        fig5 = run_fig5(out, PROFILES, progress, executor=pool)
        fig5_observer = run_fig5(out / "fig5_observer", ["realistic"], progress, OBSERVER_GAIN,
                                 executor=pool)  # fmt: skip
        # Bilateral in the realistic profile only (the targets; `telesar bilateral`
        # runs both), on the C++ loop (5x faster; the same table as the Python reference's).
        bilateral = run_bilateral(out, ["realistic"], progress=progress, executor=pool,
                                  engine="cpp")  # fmt: skip
    fig7 = run_experiment("fig7", out, PROFILES, progress)
    elbow = run_experiment("elbow", out, PROFILES, progress)
    strips = render_strips(out)
    path = out / "summary.md"
    path.write_text(summary(fig5 + fig5_observer, fig7, elbow, strips, bilateral))
    return path
