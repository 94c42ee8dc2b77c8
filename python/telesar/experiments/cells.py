"""Sweeps: many independent runs (cells), here, in local processes, on a Dask cluster or on any
Executor.

    from telesar.experiments.cells import run_cells, values
    results = run_cells(fn, cells, executor=2, progress=progress)  # 2 local processes
    rows = values(results)  # the values in the cells' order, or SweepError naming the failures

``fn`` is a picklable top-level function of one cell (a dict or tuple of parameters); each cell
builds what it needs (its own MuJoCo plant and controller), so the cells share nothing and
their results do not depend on where or on how many workers they ran (tested, to the bit).
``executor``: None runs the cells in this process, one after the other; an int n starts n
worker processes on this machine (a :class:`concurrent.futures.ProcessPoolExecutor`, spawned:
each a fresh interpreter; 0 or "all": one per core) and shuts them down afterwards; an address
("tcp://host:8786") connects to a running Dask scheduler; a :class:`distributed.Client` or any
:class:`concurrent.futures.Executor` (process or thread pool) is used as it is and left open.
One machine needs nothing beyond the standard library; Dask, for a cluster of machines, is the
``dask`` extra (``pip install 'telesar[dask]'``). The experiments' own sweeps, on top of this:
:mod:`telesar.experiments.sweep`.
"""

from __future__ import annotations

import contextlib
import multiprocessing
import os
import re
import sys
import traceback
import warnings
from collections.abc import Callable, Iterable, Iterator
from concurrent.futures import Executor, ProcessPoolExecutor, as_completed
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING, Any, TypeAlias

from telesar.optional import require

if TYPE_CHECKING:
    import distributed

# Where cells run: see the module's docstring.
ExecutorSpec: TypeAlias = "int | str | Executor | distributed.Client | None"
Progress = Callable[[int, int, str], None]  # (cells done, cells in all, message)
CONNECT_TIMEOUT = 10.0  # [s] to reach a Dask scheduler
# A scheduler's address: [scheme://]host:port, the host a name, an IPv4 or a bracketed IPv6.
ADDRESS = re.compile(r"^([a-z]+://)?(\[[0-9a-fA-F:]+\]|[^\s/:\[\]]+):\d{1,5}$")


@dataclass(frozen=True)
class CellError:
    """The exception a cell raised, as text (it may come from another machine)."""

    type: str  # the exception's class, e.g. "ValueError"
    message: str
    traceback: str  # formatted where the cell ran


@dataclass(frozen=True)
class CellResult:
    """One cell's outcome: its parameters and its value, or the error it raised."""

    cell: Any
    value: Any = None
    error: CellError | None = None
    label: str = ""  # what the sweep calls the cell (run_cells' label), for its messages

    @property
    def ok(self) -> bool:
        return self.error is None


class SweepError(RuntimeError):
    """Cells failed; ``results`` holds every cell's outcome, the others' values kept."""

    def __init__(self, results: list[CellResult]) -> None:
        self.results = results
        failed = [r for r in results if not r.ok]
        errors = {(r.error.type, r.error.message) for r in failed}
        head = f"{len(failed)} of {len(results)} cells failed"
        if len(failed) > 1 and len(errors) == 1:  # one cause (a bad model, an option): once
            ((kind, message),) = errors
            super().__init__(f"{head}, every one with {kind}: {message}")
            return
        lines = [f"{r.label or repr(r.cell)}: {r.error.type}: {r.error.message}" for r in failed]
        super().__init__(f"{head}:\n" + "\n".join(lines))


def values(results: list[CellResult]) -> list:
    """The cells' values in order; :class:`SweepError` if any cell failed."""
    if not all(r.ok for r in results):
        raise SweepError(results)
    return [r.value for r in results]


@dataclass(frozen=True)
class _Guarded:
    """``fn`` of a cell, its exception caught where it ran (picklable as ``fn`` is)."""

    fn: Callable[[Any], Any]

    def __call__(self, cell: Any) -> CellResult:
        try:
            return CellResult(cell, self.fn(cell))
        except Exception as error:
            return CellResult(cell, error=_error(error, traceback.format_exc()))


def _error(error: BaseException, text: str) -> CellError:
    return CellError(type(error).__name__, str(error), text)


def _workers(executor: int | str) -> int:
    """The worker count an int or "all" asks for (0 and "all": one per core), at most one per
    core (more only share the cores, each with its own interpreter and models: a warning)."""
    cores = os.cpu_count() or 1
    if executor == "all" or executor == 0:
        return cores
    if executor < 0:
        raise ValueError(f"executor must be a worker count >= 0, got {executor}")
    if executor > cores:
        warnings.warn(f"{executor} worker processes asked for on {cores} cores: {cores} started",
                      RuntimeWarning, stacklevel=2)  # fmt: skip
    return min(executor, cores)


def check_address(text: str) -> str:
    """A Dask scheduler's address, [scheme://]host:port (what ``dask scheduler`` prints)."""
    if not ADDRESS.match(text):
        raise ValueError(f"expected a scheduler address such as tcp://host:8786, got {text!r}")
    return text


def _is_client(executor: Any) -> bool:
    """A distributed.Client (without importing Dask where no one did)."""
    module = sys.modules.get("distributed")
    return module is not None and isinstance(executor, module.Client)


def from_jobs(jobs: int | None) -> int | None:
    """The executor of ``jobs`` processes: None (this process) for 1, ``jobs`` local processes
    above, one per core for None."""
    if jobs is None:
        return 0
    if isinstance(jobs, bool) or not isinstance(jobs, int) or jobs < 1:
        raise ValueError(f"jobs must be an integer >= 1 or None, got {jobs!r}")
    return None if jobs == 1 else jobs


@contextlib.contextmanager
def open_executor(executor: ExecutorSpec) -> Iterator[ExecutorSpec]:
    """What ``executor`` asks for, ready for :func:`run_cells` (None, a Client, an Executor),
    for several sweeps in a row; closes on exit only what it opened (a cluster, a client)."""
    # Checked before anything starts: a bad value is refused whether Dask is installed or not.
    if executor is None or isinstance(executor, Executor) or _is_client(executor):
        yield executor
        return
    if isinstance(executor, bool) or not isinstance(executor, (int, str)):
        raise TypeError(
            "executor must be None, a worker count, 'all', a scheduler address, a "
            f"distributed.Client or a concurrent.futures.Executor, got {type(executor).__name__}"
        )
    if isinstance(executor, str) and executor != "all":
        with _scheduler(check_address(executor)) as client:
            yield client
        return
    with LocalProcesses(_workers(executor)) as pool:
        yield pool


class LocalProcesses(ProcessPoolExecutor):
    """``workers`` processes on this machine, spawned: each a fresh interpreter, with no state
    forked from this one's threads or MuJoCo. A worker does not run the calling script again
    unless the function it is given is the script's own, so a sweep at a script's top level
    (no ``if __name__ == "__main__":``) runs once, as written."""

    def __init__(self, workers: int) -> None:
        self.workers = workers
        super().__init__(workers, mp_context=multiprocessing.get_context("spawn"))

    def submit(self, fn, /, *args, **kwargs):
        # Workers start here (in submit): spawn's preparation reads __main__.__file__ now.
        with _script_hidden(fn):
            return super().submit(fn, *args, **kwargs)


@contextlib.contextmanager
def _script_hidden(fn: Callable) -> Iterator[None]:
    """The calling script's path hidden from the workers that start meanwhile (spawn would run
    the script again in each one to rebuild ``__main__``), unless ``fn`` is defined in it."""
    main = sys.modules.get("__main__")
    module = getattr(getattr(fn, "fn", fn), "__module__", None)  # a _Guarded's function
    # A script's path, or the module `python -m` ran: what a worker would run again.
    saved = {k: getattr(main, k) for k in ("__file__", "__spec__") if getattr(main, k, None)}
    if not saved or module == "__main__":
        yield
        return
    main.__spec__ = None
    if "__file__" in saved:
        del main.__file__
    try:
        yield
    finally:
        for name, value in saved.items():
            setattr(main, name, value)


@contextlib.contextmanager
def _scheduler(address: str) -> Iterator[distributed.Client]:
    """A Client of the running Dask scheduler at ``address``, closed on exit."""
    distributed = require("distributed")
    try:
        client = distributed.Client(address, timeout=CONNECT_TIMEOUT, set_as_default=False)
    except OSError as error:
        raise OSError(f"no Dask scheduler reached at {address}: {error}") from error
    with client:
        yield client


def _where(executor: ExecutorSpec) -> str:
    """Where the cells run, for the progress message."""
    if executor is None:
        return "in this process"
    if _is_client(executor):
        return f"on {len(executor.nthreads())} Dask workers ({executor.scheduler.address})"
    if isinstance(executor, LocalProcesses):
        return f"on {executor.workers} local processes"
    return f"on a {type(executor).__name__}"


def run_cells(
    fn: Callable[[Any], Any],
    cells: Iterable[Any],
    executor: ExecutorSpec = None,
    progress: Progress | None = None,
    label: Callable[[Any], str] = repr,
) -> list[CellResult]:
    """``fn(cell)`` for every cell, on ``executor`` (the module's docstring): the results in the
    cells' order, each with its value or its error (one failure loses no other cell).
    ``progress(done, total, message)``: at the start, then as each cell finishes (``label`` of
    the cell that did)."""
    cells = list(cells)
    total = len(cells)
    guarded = _Guarded(fn)
    with open_executor(executor) as pool:
        if progress:
            progress(0, total, f"{total} cells {_where(pool)}")
        if pool is None:
            results = []
            for cell in cells:
                results.append(replace(guarded(cell), label=label(cell)))
                if progress:
                    progress(len(results), total, label(cell))
            return results
        # A Client's tasks through its concurrent.futures face, each cell a task of its own.
        submit = pool.get_executor(pure=False).submit if _is_client(pool) else pool.submit
        futures = {submit(guarded, cell): i for i, cell in enumerate(cells)}
        results: list[CellResult | None] = [None] * total
        for done, future in enumerate(as_completed(futures), start=1):
            i = futures[future]
            try:
                results[i] = replace(future.result(), label=label(cells[i]))
            except Exception as error:  # the worker itself was lost, or the cell not picklable
                results[i] = CellResult(cells[i], error=_error(error, traceback.format_exc()),
                                        label=label(cells[i]))  # fmt: skip
            if progress:
                progress(done, total, label(cells[i]))
        return results
