"""``telesar log summary``: what a run log or an experiment CSV says, in numbers.

:func:`summarize` gives a flat dict (keys carry their unit: ``_s``, ``_mm``, ``_us``), which
``--json`` prints as is and :func:`print_summary` as a table.
"""

from __future__ import annotations

import math

import numpy as np

import telesar.jsonio as jsonio
from telesar._core import FAULTS
from telesar.bilateral.stability import run_energy
from telesar.logs import STATES, Log


def _stats_mm(error_m: np.ndarray) -> dict:
    """max and rms [mm] of an error [m] (n,) or its norm per row (n, 3), over the rows where it
    is finite (both sides logged); none if there is no such row."""
    e = np.linalg.norm(error_m, axis=1) if error_m.ndim == 2 else np.abs(error_m)
    e = e[np.isfinite(e)]
    if e.size == 0:
        return {}
    return {"max_mm": float(1e3 * e.max()), "rms_mm": float(1e3 * np.sqrt(np.mean(e**2)))}


def _percentiles_us(x_s: np.ndarray, name: str, which=(50, 99.9)) -> dict:
    """Percentiles [us] of a time [s]; none where the column is NaN (the Python host's io)."""
    x = x_s[np.isfinite(x_s)]
    if x.size == 0:
        return {}
    out = {f"{name}_p{p:g}_us": float(1e6 * np.percentile(x, p)) for p in which}
    return out | {f"{name}_max_us": float(1e6 * x.max())}


def _faults(log: Log) -> list[dict]:
    """Each fault that latched: its name, the tick and time [s] it first latched."""
    latched = log.data["latched"].astype(np.int64)
    faults = []
    for name, bit in FAULTS.items():
        hit = np.flatnonzero(latched & bit)
        if hit.size:
            k = int(hit[0])
            faults.append({"fault": name, "tick": k, "t_s": float(log.data["t"][k])})
    return sorted(faults, key=lambda f: f["tick"])


def _run(log: Log) -> dict:
    d, t = log.data, log.data["t"]
    # The period [s]: the configured rate's, else the log's median step (NaN for one tick).
    rate = log.meta.get("control_rate")
    if rate:
        period = 1.0 / rate
    else:
        period = float(np.median(np.diff(t))) if len(t) > 1 else math.nan
    tool = log.stack("p_WT_", "xyz") - log.stack("p_WT0_", "xyz")
    out = {"command": log.meta.get("command", "unknown"), "ticks": len(d)}
    # The time the log spans, its last tick's period included (rows x period would miss the
    # records a full ring dropped).
    span = float(t[-1] - t[0]) + (period if math.isfinite(period) else 0.0)
    out |= {"duration_s": span, "state_final": STATES[int(d["state"][-1])]}
    out["faults"] = _faults(log)
    out |= {f"tracking_{k}": v for k, v in _stats_mm(tool).items()}
    out |= _percentiles_us(d["lateness"], "lateness") | _percentiles_us(d["work"], "work")
    out |= _percentiles_us(d["io"], "io")
    out["late_ticks"] = int(np.sum(d["lateness"] > period))  # started a period or more late
    if "link_accepted" in d.dtype.names:  # teleop: the master's packets over the run
        out |= {"link_accepted": int(d["link_accepted"][-1]),
                "link_rejected": int(d["link_rejected"][-1])}  # fmt: skip
    return out


def _bilateral(log: Log) -> dict:
    """A bilateral CSV: the slave against the master, the largest forces, the energy the
    two-port generated (from E_port; computed from the positions and forces in older files)
    and the swivel tracking where the file has the swivels."""
    d, t = log.data, log.data["t"]
    xm, xs = log.stack("xm_", "xyz"), log.stack("xs_", "xyz")
    fh, fe = log.stack("fh_", "xyz"), log.stack("fe_", "xyz")
    out = {f"tracking_{k}": v for k, v in _stats_mm(xs - xm).items()}
    out["operator_force_max_n"] = float(np.linalg.norm(fh, axis=1).max())
    out["contact_force_max_n"] = float(np.linalg.norm(fe, axis=1).max())
    if "E_port" in d.dtype.names:
        energy = d["E_port"]
    else:
        energy, _ = run_energy(t, xm, fh, xs, fe)
    out["energy_generated_mj"] = float(1e3 * max(0.0, -np.min(energy)))
    if "swivel_slave" in d.dtype.names:
        error = d["swivel_slave"] - d["swivel_operator"]
        out["swivel_error_rms_deg"] = float(np.degrees(np.sqrt(np.mean(error**2))))
    return out


def summarize(log: Log) -> dict:
    """The summary of a log: duration, ticks or samples, faults and when (run logs), tracking
    (the tool against its target, the slave against the master, the measured against the
    theory), loop timing (run logs); forces, energy and swivel (bilateral CSVs)."""
    d, t = log.data, log.data["t"]
    if log.kind == "run":
        return {"kind": "run"} | _run(log)
    out = {"kind": log.kind, "samples": len(d), "duration_s": float(t[-1] - t[0])}
    if log.kind == "bilateral":
        return out | _bilateral(log)
    error = d["x_measured"] - d["x_theory"] if log.kind == "fig5" else d["error"]
    return out | {f"tracking_{k}": v for k, v in _stats_mm(error).items()}


LABELS = {  # key: (label, unit) of the table
    "command": ("command", ""), "ticks": ("ticks", ""), "samples": ("samples", ""),
    "duration_s": ("duration", "s"), "state_final": ("supervisor at the end", ""),
    "tracking_max_mm": ("tracking error max", "mm"),
    "tracking_rms_mm": ("tracking error rms", "mm"),
    "late_ticks": ("late ticks (lateness > 1 period)", ""),
    "link_accepted": ("master packets accepted", ""),
    "link_rejected": ("master packets rejected", ""),
    "operator_force_max_n": ("operator's force max", "N"),
    "contact_force_max_n": ("contact force max", "N"),
    "energy_generated_mj": ("energy the two-port generated", "mJ"),
    "swivel_error_rms_deg": ("swivel error rms", "deg"),
}  # fmt: skip


def print_summary(log: Log, summary: dict, as_json: bool = False) -> None:
    """The summary as a table of label, value, unit (or as one JSON object)."""
    if as_json:
        print(jsonio.dumps(summary | {"path": str(log.path)}), end="")
        return
    what = {"run": "run log", "fig5": "Fig. 5 case", "fig7": "Fig. 7 run",
            "bilateral": "bilateral run"}[log.kind]  # fmt: skip
    print(f"{log.path}: {what}")
    rows = []
    for key, value in summary.items():
        if key == "kind":
            continue
        if key == "faults":
            text = ", ".join(f"{f['fault']} at tick {f['tick']} ({f['t_s']:.3f} s)" for f in value)
            rows.append(("faults (first latched)", text or "none", ""))
            continue
        label, unit = LABELS.get(key) or (key[:-3].replace("_", " "), "us")
        text = f"{value:.3f}" if isinstance(value, float) else str(value)
        rows.append((label, text, unit))
    width = max(len(r[0]) for r in rows)
    for label, text, unit in rows:
        print(f"  {label:<{width}}  {text:>10} {unit}".rstrip())
