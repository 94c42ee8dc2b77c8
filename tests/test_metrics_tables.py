"""docs/metrics.md's tables are what the experiments give: each marked table's rows made from
the runs (`telesar reproduce` and the OpenArm runs, tools/metrics_tables.py) must equal the
documented ones. After a change that moves a number: `python tools/metrics_tables.py --write`."""

from __future__ import annotations

import contextlib
import io
import sys
from pathlib import Path

import pytest

from telesar.cli import main

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tools"))
import metrics_tables  # noqa: E402

pytestmark = [pytest.mark.slow, pytest.mark.filterwarnings("ignore::UserWarning")]


@pytest.fixture(scope="module")
def runs(reproduce_out, tmp_path_factory):
    """The folders of the tables' runs: reproduce's (the session's) and OpenArm's."""
    root = tmp_path_factory.mktemp("tables")
    (root / "bundled").symlink_to(reproduce_out, target_is_directory=True)
    for name, argv in metrics_tables.RUNS.items():
        if name == "bundled":
            continue
        with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()):
            assert main([*argv, "--out", str(root / name)]) == 0
    return root


@pytest.mark.parametrize("table", sorted(metrics_tables.TABLES))
def test_each_documented_table_is_the_runs(runs, table):
    documented = metrics_tables.documented(metrics_tables.DOC.read_text())
    assert documented[table] == metrics_tables.TABLES[table](runs), (
        f"docs/metrics.md's {table} table differs from the runs: "
        "python tools/metrics_tables.py --write"
    )


def test_every_table_of_the_tool_is_in_the_docs():
    assert set(metrics_tables.documented(metrics_tables.DOC.read_text())) == set(
        metrics_tables.TABLES
    )
