"""Run logs and experiment CSVs opened anywhere: ``telesar log summary | plot | export``.

:func:`open_log` reads a file and tells its kind by the header line: ``"run"`` (the
``--log`` CSV of a ``telesar hw`` command, :func:`telesar.hw.report.log_columns`),
``"fig5"`` (t, x_measured, x_theory), ``"fig7"`` (t, x_master, x_slave, error) or
``"bilateral"`` (``telesar bilateral``'s: t, xm_*, xs_*, fh_*, fe_*, then E_port and the
swivels); any other file is refused with a ValueError naming what was expected.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from telesar.hw.runlog import load_log

RUN_COLUMNS = ("t", "wall", "lateness", "work", "io", "p_WT_x", "p_WT0_x", "state", "latched")
KINDS = {
    "fig5": ("t", "x_measured", "x_theory"),
    "fig7": ("t", "x_master", "x_slave", "error"),
    # `telesar bilateral`'s CSVs (telesar.experiments.bilateral): these columns first.
    "bilateral": ("t", *(f"{q}_{a}" for q in ("xm", "xs", "fh", "fe") for a in "xyz")),
}
STATES = ("running", "controlled_stop", "disabled")  # the run log's state column 0, 1, 2


@dataclass
class Log:
    """A file read by :func:`open_log`: its kind, its rows (a structured array, one field per
    column, SI units) and, for a run log, what its comment lines say (:func:`parse_comments`)."""

    path: Path
    kind: str
    data: np.ndarray
    meta: dict = field(default_factory=dict)

    @property
    def dof(self) -> int:
        """Joints of a run log (its q0, q1, ... columns); 0 for an experiment CSV."""
        return sum(1 for name in self.data.dtype.names if re.fullmatch(r"q\d+", name))

    def stack(self, prefix: str, suffixes) -> np.ndarray:
        """The columns ``prefix + s`` side by side, (ticks, len(suffixes))."""
        return np.column_stack([self.data[f"{prefix}{s}"] for s in suffixes])


def _rate(word: str) -> float | str:
    """The control rate a comment gives [Hz]; the word itself where it is no number (then
    refused by name with the log, :func:`_check_run`)."""
    try:
        return float(word)
    except ValueError:
        return word


def parse_comments(lines: list[str]) -> dict:
    """The comment lines of a run log (without their ``# ``) as a dict: version, command,
    sim, host, gains {name: value}, config (path), control_rate [Hz], safety {limit: value},
    start (ISO 8601 UTC);
    an unrecognised line is kept whole under ``comment<n>``."""
    meta: dict = {}
    for n, line in enumerate(lines):
        words = line.split()
        # "telesar 0.1.0 hw impedance sim=lockstep host=cpp Md=1.5 Bd=30 Kd=300"
        if len(words) >= 2 and words[0] == "telesar":
            meta["version"] = words[1]
            pairs = dict(w.split("=", 1) for w in words[2:] if "=" in w)
            meta["command"] = " ".join(w for w in words[2:] if "=" not in w)
            meta["sim"], meta["host"] = pairs.pop("sim", ""), pairs.pop("host", "")
            meta["gains"] = {k: float(v) for k, v in pairs.items()}
        # "config PATH control_rate 1000 Hz"
        elif len(words) == 5 and words[0] == "config" and words[2] == "control_rate":
            meta["config"], meta["control_rate"] = words[1], _rate(words[3])
        # "safety force_transient=280 ..."
        elif words and words[0] == "safety":
            meta["safety"] = {k: float(v) for k, v in (w.split("=", 1) for w in words[1:])}
        # "start 2026-12-15T05:50:00.123+00:00" (UTC, when the log was opened)
        elif len(words) == 2 and words[0] == "start":
            meta["start"] = words[1]
        else:
            meta[f"comment{n}"] = line
    return meta


def _check_run(path: Path, data: np.ndarray, meta: dict) -> None:
    """ValueError where a run log says what no run writes: a supervisor state other than
    0, 1, 2 (running, controlled stop, disabled) or a control rate that is not > 0."""
    bad = np.flatnonzero(~np.isin(data["state"], (0, 1, 2)))
    if bad.size:
        k = int(bad[0])
        raise ValueError(f"'{path}': column state is {data['state'][k]:g} at data line {k + 1}: "
                         "a supervisor state is 0 (running), 1 (controlled stop) or 2 "
                         "(disabled)")  # fmt: skip
    rate = meta.get("control_rate")
    if rate is not None and not (isinstance(rate, (int, float)) and 0 < rate < math.inf):
        raise ValueError(f"'{path}': its control_rate comment is {rate!r}: a rate is > 0 Hz")


def _is(kind: str, names: tuple[str, ...], columns: tuple[str, ...]) -> bool:
    """Whether a header is a ``kind``'s: exactly its columns; a bilateral CSV starts with them
    (the energy and swivel columns after, absent in older files)."""
    return names[: len(columns)] == columns if kind == "bilateral" else names == columns


def open_log(path: Path | str) -> Log:
    """Reads a run log or an experiment CSV; ValueError for a file that is neither (its header
    named), has no header or a broken data line (:func:`telesar.hw.runlog.load_log`)."""
    path = Path(path)
    if not path.is_file():  # a device or a pipe (/dev/zero) would be read without end
        what = "does not exist" if not path.exists() else "is not a regular file"
        raise ValueError(f"'{path}' {what}: a run log or an experiment's CSV is a file")
    try:
        data = load_log(path)
        with open(path) as f:
            comments = [ln[1:].strip() for ln in f if ln.startswith("#")]
    except UnicodeDecodeError:
        raise ValueError(f"'{path}' is not a text CSV (a run log or an experiment's CSV)") from None
    names = data.dtype.names
    kind = "run" if all(c in names for c in RUN_COLUMNS) else None
    kind = kind or next((k for k, columns in KINDS.items() if _is(k, names, columns)), None)
    if kind is not None and len(data) == 0:
        raise ValueError(f"'{path}' has a header line but no data line")
    if kind == "run":
        meta = parse_comments(comments)
        _check_run(path, data, meta)
        return Log(path, kind, data, meta)
    if kind is not None:
        return Log(path, kind, data, {})
    header = ",".join(names)
    header = header if len(header) <= 80 else header[:77] + "..."
    raise ValueError(
        f"'{path}' is neither a run log of `telesar hw --log` (columns {', '.join(RUN_COLUMNS)}, "
        f"...) nor a fig5, fig7 or bilateral CSV; its header is {header!r}"
    )


__all__ = ["KINDS", "STATES", "Log", "open_log", "parse_comments"]
