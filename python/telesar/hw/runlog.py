"""Run logs that stream to disk as the run goes and survive the process being killed.

A log is a CSV file: optional comment lines (``# ...``: the configuration, gains
and version of the run), a header line of column names, then one line per tick.
Rows are buffered and written as whole lines whenever the buffered rows span
``flush_every`` seconds of the run's time (default 0.1 s), so a killed process
loses at most that much. ``load_log`` reads one into a numpy structured array
in one call (or use ``pandas.read_csv``), ignoring a torn last line.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np


class RunLog:
    """Append-only CSV log of named float columns; ``t`` [s] must be the first column."""

    def __init__(
        self,
        path: Path | str,
        columns: list[str],
        flush_every: float = 0.1,
        comment: str = "",
        overwrite: bool = False,
    ) -> None:
        if not columns or columns[0] != "t" or len(set(columns)) != len(columns):
            raise ValueError("columns must be unique and start with 't'")
        if not flush_every > 0:
            raise ValueError("flush_every must be > 0 s")
        self.path, self.columns, self.flush_every = Path(path), list(columns), flush_every
        if self.path.exists() and not overwrite:
            raise FileExistsError(f"run log '{self.path}' exists: choose another or overwrite")
        self._file = open(self.path, "w", buffering=1 << 20)
        for line in comment.splitlines():
            self._file.write(f"# {line}\n")
        self._file.write(",".join(columns) + "\n")
        self._file.flush()
        self._rows: list[str] = []
        self._first_t: float | None = None
        self.rows_written = 0

    def append(self, *values: float) -> None:
        """One row, in column order."""
        if len(values) != len(self.columns):
            raise ValueError(f"a row needs {len(self.columns)} values, got {len(values)}")
        self._rows.append(",".join(f"{v:.9g}" for v in values))
        t = float(values[0])
        if self._first_t is None:
            self._first_t = t
        if t - self._first_t >= self.flush_every:
            self.flush()

    def flush(self) -> None:
        """Writes the buffered rows to the operating system as whole lines."""
        if self._rows:
            self._file.write("\n".join(self._rows) + "\n")
            self._file.flush()
            self.rows_written += len(self._rows)
            self._rows.clear()
        self._first_t = None

    def close(self) -> None:
        self.flush()
        os.fsync(self._file.fileno())
        self._file.close()

    def __enter__(self) -> RunLog:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def load_log(path: Path | str) -> np.ndarray:
    """A run log as a structured array (one field per column); comment lines are skipped and
    a torn last line is dropped."""
    with open(path) as f:
        lines = [ln for ln in f.read().split("\n") if not ln.startswith("#")]
    header, body = lines[0], [ln for ln in lines[1:] if ln]
    n = len(header.split(","))
    if body and len(body[-1].split(",")) != n:
        body = body[:-1]
    data = np.array([[float(v) for v in ln.split(",")] for ln in body]).reshape(-1, n)
    return np.rec.fromarrays(data.T, names=header.split(","))
