"""``telesar log plot``: PNG figures of a run log or an experiment CSV (matplotlib, Agg).

A run log gives tracking.png (tool and target [mm], their distance), torques.png (commanded
and measured [N m]), wrench.png (F_ext_WT [N, N m]), supervisor.png (state, active and latched
faults) and timing.png (lateness, work, io [us]); a fig5 or fig7 CSV gives tracking.png.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from telesar._core import FAULTS  # noqa: E402
from telesar.logs import STATES, Log  # noqa: E402


def _save(fig, out: Path, name: str) -> Path:
    for ax in fig.axes:
        ax.grid(alpha=0.3)
    fig.axes[-1].set_xlabel("t [s]")
    fig.tight_layout()
    path = out / name
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def _run_figures(log: Log, out: Path) -> list[Path]:
    d, t, dof = log.data, log.data["t"], log.dof
    paths = []
    # Tracking: the tool against its target, per axis, and their distance.
    fig, axes = plt.subplots(4, 1, figsize=(8, 9), sharex=True)
    tool, target = 1e3 * log.stack("p_WT_", "xyz"), 1e3 * log.stack("p_WT0_", "xyz")
    for i, axis in enumerate("xyz"):
        axes[i].plot(t, tool[:, i], label="tool p_WT")
        axes[i].plot(t, target[:, i], "--", label="target p_WT0")
        axes[i].set_ylabel(f"{axis} [mm]")
    axes[0].legend(loc="best")
    axes[3].plot(t, np.linalg.norm(tool - target, axis=1), color="k")
    axes[3].set_ylabel("|p_WT - p_WT0| [mm]")
    paths.append(_save(fig, out, "tracking.png"))
    # Torques: commanded (solid) and measured (dashed), one colour per joint.
    fig, ax = plt.subplots(figsize=(8, 5))
    for i in range(dof):
        (line,) = ax.plot(t, d[f"tau{i}"], label=f"joint {i}")
        ax.plot(t, d[f"tau_measured{i}"], "--", color=line.get_color())
    ax.set_ylabel("tau [N m] (dashed: measured)")
    ax.legend(loc="best", ncol=4, fontsize="small")
    paths.append(_save(fig, out, "torques.png"))
    # Wrench: force and torque on the tool, in W.
    fig, axes = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
    for c in ("fx", "fy", "fz"):
        axes[0].plot(t, d[f"F_ext_WT_{c}"], label=c)
    for c in ("tx", "ty", "tz"):
        axes[1].plot(t, d[f"F_ext_WT_{c}"], label=c)
    axes[0].set_ylabel("force [N]")
    axes[1].set_ylabel("torque [N m]")
    for ax in axes:
        ax.legend(loc="best")
    paths.append(_save(fig, out, "wrench.png"))
    # Supervisor: the state, and each fault bit active (thin) and latched (thick).
    fig, axes = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
    axes[0].step(t, d["state"], where="post")
    axes[0].set_yticks(range(len(STATES)), STATES)
    for k, bit in enumerate(FAULTS.values()):
        for column, width in (("active", 1), ("latched", 4)):
            on = (d[column].astype(np.int64) & bit) != 0
            axes[1].plot(t[on], np.full(on.sum(), k), "|", markersize=width * 3)
    axes[1].set_yticks(range(len(FAULTS)), list(FAULTS), fontsize="small")
    axes[1].set_ylabel("faults")
    paths.append(_save(fig, out, "supervisor.png"))
    # Timing: lateness, work and io per tick [us].
    fig, ax = plt.subplots(figsize=(8, 4))
    for column in ("lateness", "work", "io"):
        if np.isfinite(d[column]).any():
            ax.plot(t, 1e6 * d[column], label=column, linewidth=0.8)
    ax.set_ylabel("[us]")
    ax.legend(loc="best")
    paths.append(_save(fig, out, "timing.png"))
    return paths


def _bilateral_figures(log: Log, out: Path) -> list[Path]:
    """A bilateral CSV: master and slave along each axis with their separation; the
    operator's force beside the environment's (reversed); the two-port's energy."""
    d, t = log.data, log.data["t"]
    fig, axes = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
    for a in "xyz":
        axes[0].plot(t, 1e3 * d[f"xm_{a}"], label=f"master {a}")
        axes[0].plot(t, 1e3 * d[f"xs_{a}"], "--", label=f"slave {a}")
        axes[1].plot(t, 1e3 * (d[f"xs_{a}"] - d[f"xm_{a}"]), label=a)
    axes[0].set_ylabel("position [mm]")
    axes[1].set_ylabel("slave - master [mm]")
    for ax in axes:
        ax.legend(loc="best", fontsize="small")
    paths = [_save(fig, out, "tracking.png")]
    fig, axes = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
    for a in "xyz":
        axes[0].plot(t, d[f"fh_{a}"], label=f"operator on handle {a}")
        axes[0].plot(t, -d[f"fe_{a}"], "--", label=f"-(environment on tool) {a}")
    axes[0].set_ylabel("force [N]")
    axes[0].legend(loc="best", fontsize="small")
    if "E_port" in d.dtype.names:
        axes[1].plot(t, 1e3 * d["E_port"], color="k")
    axes[1].set_ylabel("energy into the two-port [mJ]")
    paths.append(_save(fig, out, "forces.png"))
    return paths


def plot_log(log: Log, out: Path | str) -> list[Path]:
    """Writes the figures of ``log`` into the folder ``out`` (created); returns their paths."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    if log.kind == "run":
        return _run_figures(log, out)
    if log.kind == "bilateral":
        return _bilateral_figures(log, out)
    d, t = log.data, log.data["t"]
    pairs = {"fig5": ("x_measured", "x_theory"), "fig7": ("x_slave", "x_master")}[log.kind]
    fig, axes = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
    for name in pairs:
        axes[0].plot(t, 1e3 * d[name], label=name)
    axes[0].set_ylabel("x [mm]")
    axes[0].legend(loc="best")
    axes[1].plot(t, 1e3 * (d[pairs[0]] - d[pairs[1]]), color="k")
    axes[1].set_ylabel(f"{pairs[0]} - {pairs[1]} [mm]")
    return [_save(fig, out, "tracking.png")]
