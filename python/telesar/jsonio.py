"""Strict JSON for every file and stream telesar writes: a value that is not finite (NaN, an
infinity: "not measured", "never settled") is written as null, never as the NaN or Infinity
that Python's json module writes by default and that no other JSON reader takes."""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any


def strict(value: Any) -> Any:
    """``value`` with every float that is not finite, at any depth, replaced by None (numpy
    numbers and arrays as their Python values)."""
    if isinstance(value, dict):
        return {k: strict(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [strict(v) for v in value]
    if hasattr(value, "tolist"):  # a numpy scalar or array
        return strict(value.tolist())
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def dumps(value: Any, indent: int | None = 2) -> str:
    """Strict JSON text of ``value`` (:func:`strict`), with a final newline."""
    return json.dumps(strict(value), indent=indent, allow_nan=False) + "\n"


def write(path: Path | str, value: Any, indent: int | None = 2) -> None:
    """Writes ``value`` to ``path`` as strict JSON (:func:`dumps`)."""
    Path(path).write_text(dumps(value, indent))
