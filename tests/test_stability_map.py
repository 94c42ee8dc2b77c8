"""`telesar stability-map` (telesar.experiments.stability_map): a few cells of the map, their
rows against the passivity test's, the same on another executor, a failed cell kept."""

from __future__ import annotations

import json
from concurrent.futures import ThreadPoolExecutor

import pytest

from telesar.experiments.stability_map import GRID, KEYS, QUICK, cells, run_map

# Force reflection on the 10 kN/m wall through a 500 ms round trip, without and with TDPA.
CELLS = {"rtt_s": (0.5,), "env_stiffness_n_per_m": (10e3,), "jitter_rel": (0.0,), "loss": (0.0,),
         "method": ("none", "tdpa")}  # fmt: skip


@pytest.fixture(scope="module")
def mapped(tmp_path_factory):
    out = tmp_path_factory.mktemp("map")
    return out, run_map(out, CELLS, "force_reflecting")


def test_the_cells_rows_and_files(mapped):
    """Force reflection generates energy through the round trip (28 mJ, on the release); with
    the passivity approach on both sides none beyond the sensors' noise, and master and slave
    still meet."""
    out, rows = mapped
    assert [r["method"] for r in rows] == ["none", "tdpa"]
    none, tdpa = rows
    assert none["energy_generated_j"] > 5e-3 and tdpa["energy_generated_j"] < 1e-4  # [J]
    assert tdpa["stable"] and tdpa["final_drift_m"] < 5e-3
    for r in rows:
        assert r["architecture"] == "force_reflecting" and r["peak_force_n"] > 3.0  # [N] touched
    assert json.loads((out / "stability_map.json").read_text())["cells"] == rows
    assert (out / "stability_none.png").stat().st_size > 0
    assert (out / "stability_tdpa.png").stat().st_size > 0


def test_a_cell_gives_the_same_row_on_another_executor(mapped, tmp_path):
    one = dict(CELLS, method=("tdpa",))
    with ThreadPoolExecutor(2) as pool:
        again = run_map(tmp_path, one, "force_reflecting", executor=pool)
    assert again == [mapped[1][1]]


def test_a_failed_cell_is_kept_with_its_parameters(tmp_path):
    bad = dict(CELLS, loss=(1.0,), method=("none",))  # not a probability in [0, 1)
    (row,) = run_map(tmp_path, bad, "force_reflecting")
    assert row["loss"] == 1.0 and row["error"].startswith("ValueError: loss must be")


def test_the_grids():
    assert len(cells(GRID, "impedance_bilateral")) == 7 * 3 * 2 * 2 * 2
    assert len(cells(QUICK, "impedance_bilateral")) == 12
    assert set(cells(QUICK, "x")[0]) == {*KEYS, "architecture"}
    with pytest.raises(ValueError, match="keys"):
        cells({"rtt_s": (0.0,)}, "impedance_bilateral")
