"""Run logs that stream to disk as the run goes and survive the process being killed.

A log is a CSV file: optional comment lines (``# ...``: the configuration, gains
and version of the run), a header line of column names, then one line per tick.
Rows are buffered and written as whole lines whenever the buffer holds
``flush_rows`` rows (default 100), or its rows span ``flush_every`` seconds of the
run's time ``t`` or of the wall clock (default 0.1 s), whichever comes first: a
killed process loses at most that much, whatever ``t`` holds (NaN, repeated or
going back). ``load_log`` reads one into a numpy structured array in one call (or
use ``pandas.read_csv(path, comment="#")``), dropping a torn last line.
"""

from __future__ import annotations

import math
import os
import time
from pathlib import Path

import numpy as np

FORBIDDEN = (",", "\n", "\r", '"')  # would split or quote the header line


def _check_columns(columns: list[str]) -> None:
    """Column names that make a one-line CSV header: unique, 't' first, no separators."""
    for name in columns:
        if not isinstance(name, str):
            raise TypeError(f"column names must be str, got {type(name).__name__} {name!r}")
        if not name or any(c in name for c in FORBIDDEN):
            raise ValueError(
                f"column name {name!r} must be non-empty and hold no comma, newline or quote"
            )
    if not columns or columns[0] != "t" or len(set(columns)) != len(columns):
        raise ValueError(f"columns must be unique and start with 't', got {columns}")


class RunLog:
    """Append-only CSV log of named float columns; ``t`` [s] must be the first column."""

    def __init__(
        self,
        path: Path | str,
        columns: list[str],
        flush_every: float = 0.1,
        comment: str = "",
        overwrite: bool = False,
        flush_rows: int = 100,
    ) -> None:
        _check_columns(list(columns))
        if not flush_every > 0:
            raise ValueError(f"flush_every must be > 0 s, got {flush_every}")
        if int(flush_rows) != flush_rows or flush_rows < 1:
            raise ValueError(f"flush_rows must be an integer >= 1, got {flush_rows}")
        self.path, self.columns, self.flush_every = Path(path), list(columns), flush_every
        self.flush_rows = int(flush_rows)
        if self.path.exists() and not overwrite:
            raise FileExistsError(f"run log '{self.path}' exists: choose another or overwrite")
        self._file = open(self.path, "w", buffering=1 << 20)
        for line in comment.splitlines():
            self._file.write(f"# {line}\n")
        self._file.write(",".join(columns) + "\n")
        self._file.flush()
        self._rows: list[str] = []
        self._first_t = math.nan  # run time [s] of the first finite t in the buffer
        self._since = time.monotonic()  # wall time [s] of the last flush
        self.rows_written = 0

    def append(self, *values: float) -> None:
        """One row, in column order."""
        if len(values) != len(self.columns):
            raise ValueError(f"a row needs {len(self.columns)} values, got {len(values)}")
        self._rows.append(",".join(f"{v:.9g}" for v in values))
        # Flush on rows, on the run's time (when t is finite) and on the wall clock.
        t = float(values[0])
        if math.isnan(self._first_t) and math.isfinite(t):
            self._first_t = t
        if (
            len(self._rows) >= self.flush_rows
            or t - self._first_t >= self.flush_every
            or time.monotonic() - self._since >= self.flush_every
        ):
            self.flush()

    def flush(self) -> None:
        """Writes the buffered rows to the operating system as whole lines."""
        if self._rows:
            self._file.write("\n".join(self._rows) + "\n")
            self._file.flush()
            self.rows_written += len(self._rows)
            self._rows.clear()
        self._first_t = math.nan
        self._since = time.monotonic()

    def close(self) -> None:
        self.flush()
        os.fsync(self._file.fileno())
        self._file.close()

    def __enter__(self) -> RunLog:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


HEADER_LIMIT = 2**20  # [bytes] within which a log's first line must end


def load_log(path: Path | str) -> np.ndarray:
    """A run log as a structured array (one field per column); comment lines are skipped and
    a torn last line (one without its newline: the writer was killed inside it) is dropped."""
    with open(path) as f:
        # The header within its first MiB (a run log's is a few kB): a huge file of anything
        # else is refused before it is read whole.
        head = f.read(HEADER_LIMIT)
        if "\n" not in head and len(head) == HEADER_LIMIT:
            raise ValueError(f"run log '{path}' has no header line in its first "
                             f"{HEADER_LIMIT // 2**20} MiB")  # fmt: skip
        text = head + f.read()
    # Every line a writer finished ends with a newline; what follows the last one is torn.
    lines = [ln for ln in text[: text.rfind("\n") + 1].split("\n") if not ln.startswith("#")]
    if not lines or not lines[0]:
        raise ValueError(f"run log '{path}' has no header line")
    names = lines[0].split(",")
    body = [ln for ln in lines[1:] if ln]
    rows = []
    for k, line in enumerate(body):
        try:
            row = [float(v) for v in line.split(",")]
        except ValueError:
            row = []
        if len(row) != len(names):
            raise ValueError(
                f"run log '{path}': data line {k + 1} must hold {len(names)} numbers, got {line!r}"
            )
        rows.append(row)
    data = np.array(rows, dtype=float).reshape(-1, len(names))
    return np.rec.fromarrays(data.T, names=names)
