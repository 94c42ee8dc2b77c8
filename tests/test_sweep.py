"""The sweep engine (telesar.experiments.sweep): the same values in this process, in the local
processes that ``executor=2`` starts, on a Dask cluster of two workers, in a process pool and in
a thread pool; failures kept per cell; progress; refused executors; the Fig. 5 command on a
running cluster; no Dask needed on one machine."""

from __future__ import annotations

import contextlib
import io
import json
import logging
import math
import multiprocessing
import os
import subprocess
import sys
from concurrent.futures import ProcessPoolExecutor, ThreadPoolExecutor

import numpy as np
import pytest

from telesar.cli import main
from telesar.experiments.fig5 import run_cell
from telesar.experiments.sweep import (
    LocalProcesses,
    SweepError,
    from_jobs,
    open_executor,
    run_cells,
    values,
)

EXECUTORS = ["serial", "local", "cluster", "processes", "threads"]
# Two cheap real cases: one per profile (the realistic one draws seeded sensor noise).
FIG5_CELLS = [dict(axis="x", Bd=30.0, profile="ideal"), dict(axis="z", Bd=7.5, profile="realistic")]
# The Fig. 5 case's outputs that must agree to the bit (its real-time factor is a timing).
ARRAYS = ("t", "x_measured", "x_theory", "off_axis")


@pytest.fixture(scope="module")
def local():
    """The two local processes that ``executor=2`` starts."""
    with open_executor(2) as pool:
        yield pool


@pytest.fixture(scope="module")
def cluster(tmp_path_factory):
    """A Client of a running Dask cluster of two workers (as ``dask scheduler`` and two
    ``dask worker`` would be), quiet: no dashboard, no log lines; its workers' scratch space in
    pytest's temporary folder (not a dask-scratch-space left in the system's)."""
    distributed = pytest.importorskip("distributed")
    scratch = str(tmp_path_factory.mktemp("dask"))
    with (
        pytest.importorskip("dask").config.set({"temporary-directory": scratch}),
        distributed.LocalCluster(
            local_directory=scratch,
            n_workers=2,
            threads_per_worker=1,
            processes=True,
            dashboard_address="127.0.0.1:0",
            scheduler_kwargs={"dashboard": False},
            silence_logs=logging.ERROR,
        ) as running,
        distributed.Client(running, set_as_default=False) as client,
    ):
        yield client


@pytest.fixture(scope="module")
def processes():
    with ProcessPoolExecutor(2, mp_context=multiprocessing.get_context("spawn")) as pool:
        yield pool


@pytest.fixture(scope="module")
def threads():
    with ThreadPoolExecutor(2) as pool:
        yield pool


@pytest.fixture(params=EXECUTORS)
def executor(request):
    return None if request.param == "serial" else request.getfixturevalue(request.param)


@pytest.fixture(scope="module")
def serial_fig5():
    return values(run_cells(run_cell, FIG5_CELLS))


def test_a_function_gives_the_same_values_in_order_anywhere(executor):
    cells = [float(k) for k in range(12)]
    results = run_cells(math.sqrt, cells, executor)
    assert [r.cell for r in results] == cells  # the cells' order, not the completion order
    assert values(results) == [math.sqrt(c) for c in cells]


def test_fig5_cells_are_bit_identical_anywhere(executor, serial_fig5):
    cases = values(run_cells(run_cell, FIG5_CELLS, executor))
    for case, serial in zip(cases, serial_fig5, strict=True):
        assert case.metrics == serial.metrics
        for name in ARRAYS:
            assert np.array_equal(getattr(case, name), getattr(serial, name)), name
    assert [c.profile for c in cases] == ["ideal", "realistic"]


def test_a_failed_cell_is_reported_with_its_parameters_and_loses_no_other(executor):
    results = run_cells(math.sqrt, [4.0, -1.0, 9.0], executor)
    assert [r.ok for r in results] == [True, False, True]
    assert (results[0].value, results[2].value) == (2.0, 3.0)
    failed = results[1]
    assert failed.cell == -1.0 and failed.value is None
    assert (failed.error.type, failed.error.message) == ("ValueError", "math domain error")
    assert "ValueError: math domain error" in failed.error.traceback
    with pytest.raises(SweepError, match=r"1 of 3 cells failed:\n-1.0: ValueError") as raised:
        values(results)
    assert raised.value.results == results
    # With the sweep's label, a failure is named by it, not by the cell's repr.
    named = run_cells(math.sqrt, [{"x": -1.0}], executor, label=lambda c: f"sqrt of {c['x']:g}")
    with pytest.raises(SweepError) as raised:
        values(run_cells(lambda c: math.sqrt(c["x"]), [{"x": -1.0}, {"x": 4.0}], None,
                         label=lambda c: f"sqrt of {c['x']:g}"))  # fmt: skip
    assert str(raised.value) == "1 of 2 cells failed:\nsqrt of -1: ValueError: math domain error"
    assert named[0].label == "sqrt of -1"


def test_progress_counts_every_cell_up_to_the_total(executor):
    calls = []
    run_cells(math.sqrt, [1.0, 2.0, 3.0, 4.0, 5.0], executor, lambda *c: calls.append(c))
    assert [done for done, _, _ in calls] == [0, 1, 2, 3, 4, 5]
    assert {total for _, total, _ in calls} == {5}
    assert calls[0][2].startswith("5 cells ")
    labels = sorted(message for _, _, message in calls[1:])
    assert labels == ["1.0", "2.0", "3.0", "4.0", "5.0"]  # each cell once, as it finished


def test_bad_executors_are_refused_by_name():
    with pytest.raises(ValueError, match="a worker count >= 0, got -1"):
        run_cells(math.sqrt, [1.0], -1)
    with pytest.raises(ValueError, match="a scheduler address such as tcp://host:8786, got 'x'"):
        run_cells(math.sqrt, [1.0], "x")
    for wrong in (2.5, True, [2]):
        with pytest.raises(TypeError, match="executor must be None, a worker count"):
            run_cells(math.sqrt, [1.0], wrong)
    with pytest.raises(ValueError, match="jobs must be an integer >= 1 or None, got 0"):
        from_jobs(0)
    assert (from_jobs(1), from_jobs(3), from_jobs(None)) == (None, 3, 0)


def test_one_machine_needs_no_dask_a_scheduler_says_how_to_install_it(monkeypatch):
    monkeypatch.setitem(sys.modules, "distributed", None)  # `import distributed` fails
    with pytest.raises(ImportError, match=r"pip install 'telesar\[dask\]'"):
        run_cells(math.sqrt, [1.0], "tcp://127.0.0.1:8786")
    for executor in (None, 2, "all"):  # here, and in local processes
        assert values(run_cells(math.sqrt, [1.0, 4.0], executor)) == [1.0, 2.0]


def test_fig5_runs_on_a_running_cluster_as_here(cluster, serial_fig5, tmp_path):
    address = cluster.scheduler.address
    argv = ["fig5", "--out", str(tmp_path), "--profile", "ideal", "--scheduler", address]
    err = io.StringIO()
    with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(err):
        assert main(argv) == 0
    assert f"6 cells on 2 Dask workers ({address})" in err.getvalue()
    cases = json.loads((tmp_path / "fig5_metrics.json").read_text())["cases"]
    here = serial_fig5[0].metrics
    assert next(c for c in cases if c["axis"] == "x" and c["Bd"] == 30.0) == here


def test_the_commands_take_jobs_or_a_scheduler_not_both(capsys):
    for command in (["fig5"], ["bilateral"]):
        with pytest.raises(SystemExit) as exit_:
            main([*command, "--out", "unused", "--jobs", "2", "--scheduler", "tcp://a:8786"])
        assert exit_.value.code == 2
        assert "argument --scheduler: not allowed with argument --jobs" in capsys.readouterr().err
    assert main(["fig5", "--out", "unused", "--viewer", "--scheduler", "tcp://a:8786"]) == 2
    assert "drop --jobs and --scheduler" in capsys.readouterr().err


def test_local_processes_are_spawned_counted_and_shut_down_afterwards(capfd):
    with open_executor(1) as pool:
        assert isinstance(pool, LocalProcesses) and pool.workers == 1
        calls = []
        assert values(run_cells(math.sqrt, [9.0], pool, lambda *c: calls.append(c))) == [3.0]
    assert calls[0] == (0, 1, "1 cells on 1 local processes")
    with pytest.raises(RuntimeError, match="after shutdown"):
        pool.submit(math.sqrt, 1.0)
    assert capfd.readouterr() == ("", "")  # no noise from the workers


@pytest.mark.parametrize("guarded", [False, True])
def test_a_sweep_at_a_scripts_top_level_runs_once(tmp_path, guarded):
    """Without ``if __name__ == "__main__":`` the spawned workers do not run the script again
    (which would start a sweep in each, and fail); a function of the script's own still runs in
    them under the guard, as Python asks."""
    head = "import math\nfrom telesar.experiments.sweep import run_cells, values\n"
    if guarded:
        body = head + ("def root(x):\n    return math.sqrt(x)\n"
                       "if __name__ == '__main__':\n"
                       "    print(values(run_cells(root, [1.0, 4.0], 2)))\n")  # fmt: skip
    else:
        body = head + "print(values(run_cells(math.sqrt, [1.0, 4.0], 2)))\n"
    script = tmp_path / "script.py"
    script.write_text(body)
    run = subprocess.run([sys.executable, str(script)], capture_output=True, text=True,
                         timeout=120, cwd=tmp_path)  # fmt: skip
    assert (run.returncode, run.stdout, run.stderr) == (0, "[1.0, 2.0]\n", "")


def test_more_workers_than_cores_are_capped_at_the_cores_with_a_warning():
    cores = os.cpu_count() or 1
    with pytest.warns(RuntimeWarning, match=f"1000 worker processes asked for on {cores} cores"):
        with open_executor(1000) as pool:
            assert pool.workers == cores
            assert values(run_cells(math.sqrt, [4.0], pool)) == [2.0]


def test_cells_failing_alike_are_reported_in_one_line():
    results = run_cells(math.sqrt, [-1.0, 4.0, -9.0])
    with pytest.raises(SweepError) as raised:
        values(results)
    assert str(raised.value) == "2 of 3 cells failed, every one with ValueError: math domain error"
