"""Bilateral teleoperation beside the paper's unilateral system (issue 13, docs/bilateral.md).

Scenarios (telesar.bilateral.scenarios): free motion (the Fig. 7 profile), the wall (pressed
to about 10 N, held, released), the soft object (500 N/m, the same), the transparency sweep
(a chirp against the soft object) and the elbow (the hand still, the elbow swinging: the slave's
7th DOF from the elbow sensor); architectures: unilateral, force_reflecting,
impedance_bilateral; physics profiles ideal and realistic. Outputs in ``out``: a figure per
scenario, ``bilateral_transparency.png``, ``bilateral_elbow_swivel.png`` (the operator's,
the estimated and the slave's swivel), ``bilateral_<scenario>_<architecture>_<profile>.csv``
(t, xm_x..z, xs_x..z, fh_x..z, fe_x..z: master handle and slave tool positions [m], the force
the operator applies to the handle and the environment to the tool [N], world frame; E_port:
the energy into the two-port [J]; swivel_operator, swivel_estimated, swivel_slave [rad]: a
``telesar log`` of kind "bilateral") and
``bilateral_metrics.json`` ({"runs": [...]}, telesar.bilateral.metrics).
"""

from __future__ import annotations

import csv
from collections.abc import Callable
from pathlib import Path

import numpy as np

import telesar.jsonio as jsonio
from telesar.analysis import warn_stopped
from telesar.bilateral.channel import Network
from telesar.bilateral.control import ARCHITECTURES
from telesar.bilateral.metrics import metrics, transparency
from telesar.bilateral.scenarios import SCENARIOS
from telesar.bilateral.session import run
from telesar.bilateral.stability import run_energy
from telesar.experiments.cells import ExecutorSpec, run_cells, values

WALL_STIFFNESS = 10e3  # [N/m] the wall for the force-error target
COLUMNS = [f"{q}_{a}" for q in ("xm", "xs", "fh", "fe") for a in "xyz"]
COLUMNS += ["E_port", "swivel_operator", "swivel_estimated", "swivel_slave"]


def _write_csv(log, path: Path) -> None:
    """One row per tick: the positions and forces, the two-port's energy E_port [J]
    (telesar.bilateral.stability.run_energy: < 0 where it gave out more than it took in)
    and the operator's, the estimated and the slave's elbow swivel [rad]."""
    energy, _ = run_energy(log.t, log.xm, log.fh, log.xs, log.fe)
    swivels = (log.operator_swivel, log.estimated_swivel, log.slave_swivel)
    with open(path, "w", newline="") as f:
        writer = csv.writer(f)
        writer.writerow(["t", *COLUMNS])
        rows = np.column_stack([log.t, log.xm, log.xs, log.fh, log.fe, energy, *swivels])
        writer.writerows([[f"{v:.9g}" for v in row] for row in rows])


def _plot(runs: list, scenario: str, path: Path) -> None:
    """Master and slave x, and the operator's force beside the environment's, per run."""
    from telesar.plots import _save, plt

    chosen = [r for r in runs if r[0] == scenario]
    fig, axes = plt.subplots(2, len(chosen), figsize=(3.6 * len(chosen), 5.0), squeeze=False,
                             sharex=True)  # fmt: skip
    for col, (_, arch, profile, log, _) in enumerate(chosen):
        top, bottom = axes[0][col], axes[1][col]
        top.plot(log.t, log.xm[:, 0] * 1e3, label="master", lw=1.2)
        top.plot(log.t, log.xs[:, 0] * 1e3, label="slave", lw=1.0, ls="--")
        top.set_title(f"{arch}\n{profile}", fontsize=9)
        bottom.plot(log.t, log.fh[:, 0], label="operator on handle", lw=1.2)
        bottom.plot(log.t, -log.fe[:, 0], label="-(environment on tool)", lw=1.0, ls="--")
        bottom.set_xlabel("time [s]")
    axes[0][0].set_ylabel("x [mm]")
    axes[1][0].set_ylabel("force along x [N]")
    axes[0][0].legend(fontsize=8)
    axes[1][0].legend(fontsize=8)
    fig.suptitle(f"bilateral: {scenario}", fontsize=10)
    _save(fig, path)


def _plot_transparency(runs: list, path: Path) -> None:
    from telesar.plots import _save, plt

    fig, ax = plt.subplots(figsize=(6.0, 4.0))
    shown = False
    for scenario, arch, profile, log, _ in runs:
        if scenario != "chirp":
            continue
        z = transparency(log)
        if not shown:
            ax.loglog(z["f_hz"], z["Z_ideal"], "k-", lw=2, label="|Z_ideal| = |Z_e + Md s² + Bd s|")
            ax.loglog(z["f_hz"], z["Z_e"], "k:", lw=1.5, label="|Z_e|")
            shown = True
        ax.loglog(z["f_hz"], z["Zt"], "o-", ms=3, lw=1, label=f"|Z_t| {arch}, {profile}")
    ax.set_xlabel("frequency [Hz]")
    ax.set_ylabel("impedance [N/m]")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7)
    _save(fig, path)


def _plot_swivel(runs: list, path: Path) -> None:
    """The operator's elbow swivel, the slave's estimate of it and the slave's own, per run of
    the elbow scenario."""
    from telesar.plots import _save, plt

    chosen = [r for r in runs if r[0] == "elbow"]
    fig, axes = plt.subplots(1, len(chosen), figsize=(3.6 * len(chosen), 3.2), squeeze=False,
                             sharey=True)  # fmt: skip
    for ax, (_, arch, profile, log, row) in zip(axes[0], chosen, strict=True):
        ax.plot(log.t, np.degrees(log.operator_swivel), "k-", lw=1.5, label="operator")
        ax.plot(log.t, np.degrees(log.estimated_swivel), lw=1.0, label="estimated (elbow sensor)")
        ax.plot(log.t, np.degrees(log.slave_swivel), lw=1.0, ls="--", label="slave")
        ax.set_title(f"{arch}, {profile}\nrms error {row['swivel_error_rms_deg']:.2f} deg",
                     fontsize=9)  # fmt: skip
        ax.set_xlabel("time [s]")
    axes[0][0].set_ylabel("swivel [deg]")
    axes[0][0].legend(fontsize=8)
    _save(fig, path)


def _run(task: tuple[str, str, str, Network | None, str, float | None, str]):
    """One (profile, scenario, architecture, network, method, slave stiffness, engine) run, the
    wall at WALL_STIFFNESS."""
    profile, scenario, arch, network, method, slave_stiffness, engine = task
    stiffness = WALL_STIFFNESS if scenario == "wall" else None
    return run(scenario, arch, profile, stiffness=stiffness, network=network, method=method,
               slave_stiffness=slave_stiffness, engine=engine)  # fmt: skip


def _label(task: tuple) -> str:
    return "bilateral " + " ".join(task[:3])


def run_experiment(
    out: Path | str,
    profiles: list[str],
    architectures: tuple[str, ...] = ARCHITECTURES,
    scenarios: tuple[str, ...] = SCENARIOS,
    progress: Callable[[int, int, str], None] | None = None,
    executor: ExecutorSpec = None,
    network: Network | None = None,
    method: str = "none",
    slave_stiffness: float | None = None,
    engine: str = "python",
) -> list[dict]:
    """Every (profile, scenario, architecture): CSVs, figures, the metrics JSON; the rows.
    The runs on ``executor`` (None: in this process; :mod:`telesar.experiments.sweep`; the
    same numbers anywhere: each run is deterministic and independent); ``network``: the link's
    channels (None: no delay), its round trip, jitter and loss in every row; ``method`` and
    ``slave_stiffness`` [N/m] (a following slave's Kd; None: the paper's) and ``engine`` (the
    loop's: the Python reference, or "cpp") as in telesar.bilateral.session.run."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    todo = [(p, s, a, network, method, slave_stiffness, engine) for p in profiles
            for s in scenarios for a in architectures]  # fmt: skip
    logs = values(run_cells(_run, todo, executor, progress, _label))
    runs = []
    net = network or Network()
    link = {"method": method, "rtt_s": net.rtt, "jitter_rel": net.jitter_rel, "loss": net.loss,
            "slave_stiffness_n_per_m": slave_stiffness}  # fmt: skip
    for (profile, scenario, arch, *_), log in zip(todo, logs, strict=True):
        _write_csv(log, out / f"bilateral_{scenario}_{arch}_{profile}.csv")
        runs.append((scenario, arch, profile, log, metrics(log, scenario, arch, profile) | link))
    for scenario in scenarios:
        _plot(runs, scenario, out / f"bilateral_{scenario}.png")
    if "chirp" in scenarios:
        _plot_transparency(runs, out / "bilateral_transparency.png")
    if "elbow" in scenarios:
        _plot_swivel(runs, out / "bilateral_elbow_swivel.png")
    rows = [r[4] for r in runs]
    jsonio.write(out / "bilateral_metrics.json", {"runs": rows})
    warn_stopped([(" ".join(r[:3]), r[4]["stopped_by"]) for r in runs], "bilateral")
    return rows


__all__ = ["COLUMNS", "WALL_STIFFNESS", "run_experiment"]
