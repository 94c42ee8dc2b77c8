"""``telesar stability-map``: the bilateral wall (press, hold, release; realistic profile) over
a grid of round-trip delay x environment stiffness x jitter x loss x passivity method, on the
sweep engine (telesar.experiments.sweep: a local Dask cluster, a scheduler's, or any executor).

Per cell (``stability_map.json``, ``{"cells": [...]}``): ``stable`` and ``energy_generated_j``
(telesar.bilateral.stability: no divergence or growing/sustained oscillation while held; the
most the two-port gave out beyond what it took in), ``max_drift_m`` (the largest master-slave
separation of the run) and ``final_drift_m`` (at its end), ``force_error_rel`` (held),
``peak_force_n`` and ``perceived_stiffness_n_per_m`` (telesar.bilateral.metrics). A cell that
failed is kept with its parameters and the error. Heat maps per method: stable, energy and
drift over delay x stiffness, one row per (jitter, loss).
"""

from __future__ import annotations

import itertools
import json
from collections.abc import Callable
from pathlib import Path

import numpy as np

from telesar.bilateral.channel import Network
from telesar.bilateral.metrics import metrics
from telesar.bilateral.passivity import METHODS
from telesar.bilateral.session import run
from telesar.experiments.sweep import ExecutorSpec, run_cells

PROFILE, SCENARIO = "realistic", "wall"
GRID = {
    "rtt_s": (0.0, 0.01, 0.025, 0.05, 0.1, 0.2, 0.5),  # [s] the issue's
    "env_stiffness_n_per_m": (500.0, 5e3, 50e3),
    "jitter_rel": (0.0, 0.3),
    "loss": (0.0, 0.1),
    "method": METHODS,
}
QUICK = {"rtt_s": (0.0, 0.1, 0.5), "env_stiffness_n_per_m": (5e3, 50e3), "jitter_rel": (0.3,),
         "loss": (0.1,), "method": METHODS}  # fmt: skip
KEYS = tuple(GRID)


def cells(grid: dict, architecture: str) -> list[dict]:
    """Every combination of ``grid``'s values (its keys: KEYS), with the architecture."""
    if set(grid) != set(KEYS):
        raise ValueError(f"a grid has the keys {KEYS}, got {tuple(grid)}")
    return [dict(zip(KEYS, values, strict=True), architecture=architecture)
            for values in itertools.product(*(grid[k] for k in KEYS))]  # fmt: skip


def run_cell(cell: dict) -> dict:
    """One cell's run and its row."""
    network = Network(cell["rtt_s"], cell["jitter_rel"], cell["loss"])
    arch = cell["architecture"]
    log = run(SCENARIO, arch, PROFILE, stiffness=cell["env_stiffness_n_per_m"], network=network,
              method=cell["method"])  # fmt: skip
    m = metrics(log, SCENARIO, arch, PROFILE)
    d = np.linalg.norm(log.xm - log.xs, axis=1)
    return cell | {
        "stable": m["stable"], "energy_generated_j": m["energy_generated_j"],
        "max_drift_m": float(d.max()), "final_drift_m": float(d[-1]),
        "force_error_rel": m["force_error_steady_rel"], "peak_force_n": m["peak_contact_force_n"],
        "perceived_stiffness_n_per_m": m["perceived_stiffness_n_per_m"],
    }  # fmt: skip


def run_map(out: Path | str, grid: dict = GRID, architecture: str = "impedance_bilateral",
            executor: ExecutorSpec = None,
            progress: Callable[[int, int, str], None] | None = None) -> list[dict]:  # fmt: skip
    """The map of ``grid`` into ``out``: stability_map.json and the heat maps; the rows (a
    failed cell's: its parameters and ``error``)."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    results = run_cells(run_cell, cells(grid, architecture), executor, progress, _label)
    rows = [r.value if r.ok else r.cell | {"error": f"{r.error.type}: {r.error.message}"}
            for r in results]  # fmt: skip
    (out / "stability_map.json").write_text(json.dumps({"cells": rows}, indent=1) + "\n")
    for method in grid["method"]:
        chosen = [r for r in rows if r["method"] == method]
        _heat_maps(chosen, grid, out / f"stability_{method}.png")
    return rows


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
