"""``telesar stability-map``: the bilateral wall (press, hold, release; realistic profile) over
a grid of round-trip delay x environment stiffness x jitter x loss x method (none, tdpa, wave),
on the sweep engine (telesar.experiments.sweep: local processes, a Dask scheduler's cluster,
or any executor).

The default system is force reflection with a stiff following slave (Kd = SLAVE_STIFFNESS,
telesar.bilateral.control.follower_gains): the position-forward, force-back teleoperator of the
delay literature, the one delay destabilises against a stiff wall. (With the paper's compliant
300 N/m slave the master renders less than the operator's grasp stiffness, 744 N/m, and force
reflection stays stable at every delay of the grid; impedance_bilateral, heavily damped, too:
``--architecture`` maps them.)

Per cell (``stability_map.json``, ``{"cells": [...]}``): ``stable`` and ``energy_generated_j``
(telesar.bilateral.stability: no divergence or growing/sustained oscillation while held; the
most the two-port gave out beyond what it took in), ``max_drift_m`` (the largest master-slave
separation of the run) and ``final_drift_m`` (at its end), ``force_error_rel`` (held),
``peak_force_n`` and ``perceived_stiffness_n_per_m`` (telesar.bilateral.metrics). A cell that
failed is kept with its parameters and the error. Heat maps per method: stable, energy and
drift over delay x stiffness, one row per (jitter, loss); the perceived stiffness over delay
per method (transparency); summary.md, the whole map as a table.
"""

from __future__ import annotations

import functools
import itertools
from collections.abc import Callable
from pathlib import Path

import numpy as np

import telesar.jsonio as jsonio
from telesar.bilateral.channel import Network
from telesar.bilateral.metrics import metrics
from telesar.bilateral.passivity import METHODS
from telesar.bilateral.session import run
from telesar.experiments.cells import ExecutorSpec, run_cells

PROFILE, SCENARIO = "realistic", "wall"
ARCHITECTURE = "force_reflecting"
SLAVE_STIFFNESS = 1500.0  # [N/m] the following slave's Kd (twice the operator's grasp, 744 N/m)
GRID = {
    "rtt_s": (0.0, 0.01, 0.025, 0.05, 0.1, 0.2, 0.5),  # [s] the issue's
    "env_stiffness_n_per_m": (500.0, 5e3, 50e3),
    "jitter_rel": (0.0, 0.3),
    "loss": (0.0, 0.1),
    "method": METHODS,
}
QUICK = {"rtt_s": (0.0, 0.1, 0.5), "env_stiffness_n_per_m": (50e3,), "jitter_rel": (0.3,),
         "loss": (0.1,), "method": METHODS}  # fmt: skip
KEYS = tuple(GRID)
# The loop's engine (telesar.bilateral.session.ENGINES): the C++ loop, the Python loop's numbers
# bit for bit (tests/test_bilateral_rollout.py) and about seven times faster.
ENGINE = "cpp"


def cells(grid: dict, architecture: str = ARCHITECTURE) -> list[dict]:
    """Every combination of ``grid``'s values (its keys: KEYS), with the architecture and its
    slave's stiffness (a following slave's: SLAVE_STIFFNESS; None in impedance_bilateral); the
    wave method only where it applies (force_reflecting)."""
    if set(grid) != set(KEYS):
        raise ValueError(f"a grid has the keys {KEYS}, got {tuple(grid)}")
    follower = architecture != "impedance_bilateral"
    fixed = {"architecture": architecture,
             "slave_stiffness_n_per_m": SLAVE_STIFFNESS if follower else None}  # fmt: skip
    every = (dict(zip(KEYS, values, strict=True), **fixed)
             for values in itertools.product(*(grid[k] for k in KEYS)))  # fmt: skip
    return [c for c in every if c["method"] != "wave" or architecture == "force_reflecting"]


def run_cell(cell: dict, engine: str = ENGINE) -> dict:
    """One cell's run (on ``engine``'s loop) and its row."""
    network = Network(cell["rtt_s"], cell["jitter_rel"], cell["loss"])
    arch = cell["architecture"]
    log = run(SCENARIO, arch, PROFILE, stiffness=cell["env_stiffness_n_per_m"], network=network,
              method=cell["method"], slave_stiffness=cell["slave_stiffness_n_per_m"],
              engine=engine)  # fmt: skip
    m = metrics(log, SCENARIO, arch, PROFILE)
    d = np.linalg.norm(log.xm - log.xs, axis=1)
    return cell | {
        "stable": m["stable"], "energy_generated_j": m["energy_generated_j"],
        "max_drift_m": float(d.max()), "final_drift_m": float(d[-1]),
        "force_error_rel": m["force_error_steady_rel"], "peak_force_n": m["peak_contact_force_n"],
        "perceived_stiffness_n_per_m": m["perceived_stiffness_n_per_m"],
        "stopped_by": m["stopped_by"],
    }  # fmt: skip


def run_map(out: Path | str, grid: dict = GRID, architecture: str = ARCHITECTURE,
            executor: ExecutorSpec = None,
            progress: Callable[[int, int, str], None] | None = None,
            engine: str = ENGINE) -> list[dict]:  # fmt: skip
    """The map of ``grid`` into ``out`` (each cell on ``engine``'s loop): stability_map.json,
    the heat maps, the transparency figure and summary.md; the rows (a failed cell's: its
    parameters and ``error``)."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    cell_run = functools.partial(run_cell, engine=engine)
    results = run_cells(cell_run, cells(grid, architecture), executor, progress, _label)
    rows = [r.value if r.ok else r.cell | {"error": f"{r.error.type}: {r.error.message}"}
            for r in results]  # fmt: skip
    jsonio.write(out / "stability_map.json", {"cells": rows}, indent=1)
    methods = [m for m in grid["method"] if any(r["method"] == m for r in rows)]
    for method in methods:
        chosen = [r for r in rows if r["method"] == method]
        _heat_maps(chosen, grid, out / f"stability_{method}.png")
    _transparency(rows, grid, methods, out / "stability_transparency.png")
    (out / "summary.md").write_text(summary(rows))
    return rows


TABLE = (("method", "method", "{}"), ("rtt [ms]", "rtt_s", "{:.0f}", 1e3),
         ("wall [kN/m]", "env_stiffness_n_per_m", "{:g}", 1e-3), ("jitter", "jitter_rel", "{:g}"),
         ("loss", "loss", "{:g}"), ("stable", "stable", "{}"),
         ("energy gen. [mJ]", "energy_generated_j", "{:.3f}", 1e3),
         ("max drift [mm]", "max_drift_m", "{:.1f}", 1e3),
         ("final drift [mm]", "final_drift_m", "{:.2f}", 1e3),
         ("force err", "force_error_rel", "{:.3f}"), ("peak F [N]", "peak_force_n", "{:.1f}"),
         ("K felt [N/m]", "perceived_stiffness_n_per_m", "{:.0f}"))  # fmt: skip


def summary(rows: list[dict]) -> str:
    """The map as a markdown table, a row per cell (a failed cell: its error)."""
    first = rows[0] if rows else {}
    lines = [f"# Stability map: {SCENARIO}, {PROFILE} profile, {first.get('architecture')} "
             f"(slave Kd {first.get('slave_stiffness_n_per_m')} N/m)", "",
             "| " + " | ".join(c[0] for c in TABLE) + " |",
             "|" + "---|" * len(TABLE)]  # fmt: skip
    for r in rows:
        cells_ = []
        for _, key, fmt, *scale in TABLE:
            value = r.get(key)
            if value is None or (key == "stable" and "error" in r):
                cells_.append(r.get("error", "-") if key == "stable" else "-")
            else:
                cells_.append(fmt.format(value * scale[0] if scale else value))
        lines.append("| " + " | ".join(cells_) + " |")
    return "\n".join(lines) + "\n"


def _transparency(rows: list[dict], grid: dict, methods: list[str], path: Path) -> None:
    """The perceived stiffness over round-trip delay per method, a panel per wall stiffness
    (no jitter or loss where the grid has them; an unstable cell hollow)."""
    from telesar.plots import _save, plt

    jitter, loss = min(grid["jitter_rel"]), min(grid["loss"])
    walls = grid["env_stiffness_n_per_m"]
    fig, axes = plt.subplots(1, len(walls), figsize=(4.2 * len(walls), 3.4), squeeze=False)
    for ax, k in zip(axes[0], walls, strict=True):
        for method in methods:
            chosen = sorted((r for r in rows if r["method"] == method and "error" not in r
                             and r["env_stiffness_n_per_m"] == k and r["jitter_rel"] == jitter
                             and r["loss"] == loss), key=lambda r: r["rtt_s"])  # fmt: skip
            if not chosen:
                continue
            rtt = np.array([1e3 * r["rtt_s"] for r in chosen])
            felt = np.array([r["perceived_stiffness_n_per_m"] or np.nan for r in chosen])
            ok = np.array([bool(r["stable"]) for r in chosen])
            (line,) = ax.plot(rtt, felt, "-", lw=1.0, label=method)
            ax.plot(rtt[ok], felt[ok], "o", color=line.get_color())
            ax.plot(rtt[~ok], felt[~ok], "o", mfc="none", color=line.get_color())
        ax.set_xscale("symlog", linthresh=10.0)
        ax.set_title(f"wall {k / 1e3:g} kN/m (jitter {jitter:g}, loss {loss:g})", fontsize=9)
        ax.set_xlabel("round trip [ms]")
    axes[0][0].set_ylabel("perceived stiffness [N/m]\n(hollow: unstable)")
    if axes[0][0].get_legend_handles_labels()[0]:
        axes[0][0].legend(fontsize=8)
    _save(fig, path)


def _label(cell: dict) -> str:
    return (f"{cell['method']} rtt {cell['rtt_s']:g} s k {cell['env_stiffness_n_per_m']:g} "
            f"jitter {cell['jitter_rel']:g} loss {cell['loss']:g}")  # fmt: skip


def _heat_maps(rows: list[dict], grid: dict, path: Path) -> None:
    """stable / log10 energy generated / max drift over (delay, stiffness), a row of panels per
    (jitter, loss)."""
    from telesar.plots import _save, plt

    combos = list(itertools.product(grid["jitter_rel"], grid["loss"]))
    delays, stiffness = grid["rtt_s"], grid["env_stiffness_n_per_m"]
    shown = (("stable", "stable", lambda v: float(v)),
             ("energy generated [log10 J]", "energy_generated_j",
              lambda v: np.log10(max(v, 1e-9))),
             ("max drift [mm]", "max_drift_m", lambda v: 1e3 * v))  # fmt: skip
    fig, axes = plt.subplots(len(combos), 3, figsize=(12, 2.6 * len(combos)), squeeze=False)
    for row, (jitter, loss) in zip(axes, combos, strict=True):
        for ax, (title, key, f) in zip(row, shown, strict=True):
            z = np.full((len(stiffness), len(delays)), np.nan)
            for r in rows:
                if r["jitter_rel"] == jitter and r["loss"] == loss and r.get(key) is not None:
                    i, j = stiffness.index(r["env_stiffness_n_per_m"]), delays.index(r["rtt_s"])
                    z[i, j] = f(r[key])
            ax.imshow(z, origin="lower", aspect="auto", cmap="viridis")
            for (i, j), v in np.ndenumerate(z):
                ax.text(j, i, "-" if np.isnan(v) else f"{v:.2g}", ha="center", va="center",
                        fontsize=7, color="w")  # fmt: skip
            ax.set_xticks(range(len(delays)), [f"{1e3 * d:g}" for d in delays], fontsize=7)
            ax.set_yticks(range(len(stiffness)), [f"{k / 1e3:g}" for k in stiffness], fontsize=7)
            ax.set_title(f"{title}; jitter {jitter:g}, loss {loss:g}", fontsize=8)
            ax.set_xlabel("round trip [ms]", fontsize=7)
            ax.set_ylabel("wall [kN/m]", fontsize=7)
    _save(fig, path)
