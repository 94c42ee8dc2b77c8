"""`telesar stability-map` (telesar.experiments.stability_map) on its --quick grid: force
reflection with a stiff following slave against the 50 kN/m wall through 0, 100 and 500 ms round
trips with 30 % jitter and 10 % loss, methods none / tdpa / wave; the issue's claims on those
cells (and on every tdpa cell at 500 ms), the same row whatever the number of workers, a failed
cell kept, the files."""

from __future__ import annotations

import json

import pytest

from telesar.bilateral.stability import ENERGY_FLOOR
from telesar.experiments.stability_map import GRID, KEYS, QUICK, cells, run_cell, run_map


@pytest.fixture(scope="module")
def mapped(tmp_path_factory):
    out = tmp_path_factory.mktemp("map")
    return out, run_map(out, QUICK, executor=2)  # two local processes


def _row(rows, method, rtt):
    (row,) = [r for r in rows if r["method"] == method and r["rtt_s"] == rtt]
    return row


def test_none_goes_unstable_against_the_stiff_wall_with_delay(mapped):
    """Without delay force reflection holds the wall; from 100 ms it oscillates, generating
    joules (the map's boundary lies between)."""
    rows = mapped[1]
    assert _row(rows, "none", 0.0)["stable"]
    for rtt in (0.1, 0.5):
        row = _row(rows, "none", rtt)
        assert not row["stable"] and row["energy_generated_j"] > 1.0  # [J]
        assert row["max_drift_m"] > 0.02  # [m]


def test_tdpa_is_stable_passive_and_meets_the_master(mapped):
    for rtt in QUICK["rtt_s"]:
        row = _row(mapped[1], "tdpa", rtt)
        assert row["stable"] and row["energy_generated_j"] <= ENERGY_FLOOR  # [J]
        assert row["final_drift_m"] <= 5e-3 and row["peak_force_n"] > 5.0  # [m], [N]: pressed


def test_tdpa_holds_in_every_cell_at_the_longest_delay():
    """The full grid's 500 ms cells of tdpa (every wall, jitter and loss; the C++ loop, 0.5 s a
    cell): stable, passive, master and slave meet at the end."""
    grid = GRID | {"rtt_s": [0.5], "method": ["tdpa"]}
    chosen = cells(grid)
    assert len(chosen) == 12
    for cell in chosen:
        row = run_cell(cell)
        assert row["stable"] and row["energy_generated_j"] <= ENERGY_FLOOR, row  # [J]
        assert row["final_drift_m"] <= 5e-3 and row["peak_force_n"] > 5.0, row  # [m], [N]


def test_wave_is_stable_and_softens_with_delay(mapped):
    """Wave variables hold the wall through jitter and loss (the playout, the energy bound);
    the channel, a spring of b / T in contact, is felt softer as the delay grows."""
    rows = [_row(mapped[1], "wave", rtt) for rtt in QUICK["rtt_s"]]
    for row in rows:
        assert row["stable"] and row["energy_generated_j"] <= ENERGY_FLOOR
        assert row["force_error_rel"] < 0.3
    felt = [row["perceived_stiffness_n_per_m"] for row in rows]
    assert felt[0] > felt[1] > felt[2] > 0


def test_the_files(mapped):
    out, rows = mapped
    assert len(rows) == len(cells(QUICK)) == 9 and not any("error" in r for r in rows)
    assert json.loads((out / "stability_map.json").read_text())["cells"] == rows
    for name in ("stability_none.png", "stability_tdpa.png", "stability_wave.png",
                 "stability_transparency.png"):  # fmt: skip
        assert (out / name).stat().st_size > 0
    table = (out / "summary.md").read_text().splitlines()
    assert len([line for line in table if line.startswith("| none")]) == 3
    for r in rows:
        assert r["architecture"] == "force_reflecting" and r["slave_stiffness_n_per_m"] == 1500.0


def test_a_cell_gives_the_same_row_in_this_process(mapped):
    """The map's rows do not depend on where or beside what a cell ran."""
    row = _row(mapped[1], "tdpa", 0.5)
    assert run_cell({k: row[k] for k in (*KEYS, "architecture", "slave_stiffness_n_per_m")}) == row


def test_a_failed_cell_is_kept_with_its_parameters(tmp_path):
    bad = dict(QUICK, rtt_s=(0.0,), loss=(1.0,), method=("none",))  # not a probability in [0, 1)
    (row,) = run_map(tmp_path, bad)
    assert row["loss"] == 1.0 and row["error"].startswith("ValueError: loss must be")
    assert "ValueError" in (tmp_path / "summary.md").read_text()


def test_the_grids():
    assert len(cells(GRID)) == 7 * 3 * 2 * 2 * 3
    assert len(cells(GRID, "impedance_bilateral")) == 7 * 3 * 2 * 2 * 2  # no wave there
    assert set(cells(QUICK)[0]) == {*KEYS, "architecture", "slave_stiffness_n_per_m"}
    assert cells(QUICK, "impedance_bilateral")[0]["slave_stiffness_n_per_m"] is None
    with pytest.raises(ValueError, match="keys"):
        cells({"rtt_s": (0.0,)})
