"""The experiments' sweeps: the Fig. 5 push over a grid of gains, axes and profiles, on the
machinery of :mod:`telesar.experiments.cells` (its names are here too, where they were first).

    from telesar.experiments.sweep import sweep_fig5
    rows = sweep_fig5(Bd=[5, 10, 20, 30, 60], axes=["x", "z"], jobs=2)
"""

from __future__ import annotations

import itertools

from telesar.experiments.cells import (
    ADDRESS,
    CONNECT_TIMEOUT,
    CellError,
    CellResult,
    ExecutorSpec,
    LocalProcesses,
    Progress,
    SweepError,
    check_address,
    from_jobs,
    open_executor,
    run_cells,
    values,
)
from telesar.experiments.fig5 import run_cell


def sweep_fig5(
    Bd: list[float],
    axes: list[str] = ("x",),
    profiles: list[str] = ("ideal",),
    Md: float | None = None,
    Kd: float | None = None,
    jobs: int | None = None,
) -> list[dict]:
    """The Fig. 5 push for every (profile, Bd, axis): the metrics of each case, in that order.
    ``Md`` [kg], ``Kd`` [N/m]: the paper's where None. ``jobs`` processes (:func:`from_jobs`;
    None: one per core); elsewhere (a scheduler, an Executor): :func:`run_cells` of
    :func:`telesar.experiments.fig5.run_cell`."""
    gains = {k: float(v) for k, v in (("Md", Md), ("Kd", Kd)) if v is not None}
    cells = [dict(axis=a, Bd=float(b), profile=p, **gains)
             for p, b, a in itertools.product(profiles, Bd, axes)]  # fmt: skip
    return [case.metrics for case in values(run_cells(run_cell, cells, from_jobs(jobs)))]


__all__ = [
    "ADDRESS",
    "CONNECT_TIMEOUT",
    "CellError",
    "CellResult",
    "ExecutorSpec",
    "LocalProcesses",
    "Progress",
    "SweepError",
    "check_address",
    "from_jobs",
    "open_executor",
    "run_cells",
    "values",
    "sweep_fig5",
]
