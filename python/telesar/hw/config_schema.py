"""Typed look-ups for the robot TOML (telesar.hw.config): every error names its key.

``get`` reads one value with its type and range; ``check_keys`` refuses unknown keys
with the nearest known one suggested; ``whole_ms`` is the check of a period that goes
on the wire as a u16 count of milliseconds; ``get_eds`` a drive's EDS/DCF file.
"""

from __future__ import annotations

import difflib
from collections.abc import Callable, Iterable
from pathlib import Path
from typing import Any

import numpy as np

MS_PER_S = 1000.0  # [ms/s]
U16_MAX = 0xFFFF  # largest u16: longest period of a u16 ms object [ms]
MS_TOLERANCE = 1e-9  # [ms] a period within this of a whole millisecond is one

Kind = type | tuple[type, ...]
NUMBER: tuple[type, ...] = (int, float)


def check_keys(table: dict, known: Iterable[str], where: str) -> None:
    """Raises ValueError for the first key of ``table`` not in ``known``, with a suggestion."""
    known = list(known)
    for key in table:
        if key in known:
            continue
        close = difflib.get_close_matches(key, known, n=1)
        hint = f"did you mean '{close[0]}'?" if close else f"known keys: {', '.join(known)}"
        raise ValueError(f"{where}: unknown key '{key}'; {hint}")


def get(
    table: dict,
    key: str,
    where: str,
    kind: Kind,
    check: Callable[[Any], bool] | None = None,
    default: Any = None,
    what: str = "",
) -> Any:
    """``table[key]`` if of ``kind`` (finite, for numbers) and passing ``check``.

    A missing key gives ``default``, or an error when the default is None. Errors read
    ``where.key: must be <what>, got <value>``.
    """
    if key not in table:
        if default is not None:
            return default
        raise ValueError(f"{where}.{key}: missing")
    value = table[key]
    numeric = kind in (int, float, NUMBER)
    ok = isinstance(value, kind) and not (numeric and isinstance(value, bool))
    if ok and numeric:
        ok = bool(np.isfinite(value))
    if not ok or (check is not None and not check(value)):
        raise ValueError(f"{where}.{key}: must be {what or kind}, got {value!r}")
    return value


def get_table(table: dict, key: str, where: str, known: Iterable[str]) -> dict | None:
    """The sub-table ``table[key]`` (None if absent), its keys checked against ``known``."""
    if key not in table:
        return None
    sub = get(table, key, where, dict, what="a table")
    check_keys(sub, known, key if where == "config" else f"{where}.{key}")
    return sub


def whole_ms(seconds: float) -> bool:
    """True if ``seconds`` is a whole number of ms that fits a u16 ms object (1..65535 ms)."""
    ms = seconds * MS_PER_S
    return abs(ms - round(ms)) < MS_TOLERANCE and 1 <= round(ms) <= U16_MAX


def get_ms(table: dict, key: str, where: str, default: float, wire: str) -> float:
    """A period [s] written to the u16 ms object ``wire`` (e.g. "0x1017")."""
    return float(
        get(
            table,
            key,
            where,
            NUMBER,
            whole_ms,
            default,
            what=f"whole milliseconds in [0.001, {U16_MAX / MS_PER_S:g}] s "
            f"({wire} is a u16 count of ms)",
        )
    )


def get_eds(t: dict, where: str, folder: Path) -> tuple[Path | None, frozenset[int]]:
    """The absolute path of ``t["eds"]`` (relative to ``folder``), checked to parse as
    an EDS/DCF with canopen, and the indices of the objects it defines; (None, {}) if
    absent."""
    if "eds" not in t:
        return None, frozenset()
    path = (folder / get(t, "eds", where, str, what="a path to an EDS/DCF file")).resolve()
    if not path.is_file():
        raise ValueError(f"{where}.eds: no such file: {path}")
    try:
        import canopen  # only needed with EDS files
    except ImportError as error:
        raise ValueError(f"{where}.eds: reading {path} needs the canopen package") from error
    try:
        od = canopen.objectdictionary.import_od(str(path))
    except Exception as error:  # canopen raises many kinds on a malformed file
        raise ValueError(f"{where}.eds: cannot parse {path} as an EDS/DCF: {error}") from error
    if len(od) == 0:
        raise ValueError(f"{where}.eds: {path} defines no object")
    return path, frozenset(obj.index for obj in od.values())
