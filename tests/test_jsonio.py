"""Strict JSON everywhere telesar writes it: no NaN or Infinity (which other readers refuse)."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from telesar import jsonio
from telesar.cli import main


def _refuse_constants(name: str):
    raise ValueError(f"not JSON: {name}")


def test_non_finite_values_at_any_depth_are_null_and_the_text_is_strict(tmp_path):
    value = {"a": math.inf, "b": [1.0, math.nan, {"c": -math.inf}], "d": np.float64("nan"),
             "e": np.array([1.0, np.inf]), "f": (2, "x"), "g": np.int64(3)}  # fmt: skip
    path = tmp_path / "out.json"
    jsonio.write(path, value)
    read = json.loads(path.read_text(), parse_constant=_refuse_constants)  # a strict reader
    assert read == {"a": None, "b": [1.0, None, {"c": None}], "d": None, "e": [1.0, None],
                    "f": [2, "x"], "g": 3}  # fmt: skip


def test_a_round_trip_longer_than_the_run_is_refused(tmp_path, capsys):
    argv = ["bilateral", "--out", str(tmp_path / "out"), "--scenario", "wall", "--delay", "100"]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err == ("telesar bilateral: --delay 100 s is not shorter than the wall run (8.5 s): "
                   "nothing would come back within it\n")  # fmt: skip
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize(
    ("extra", "message"),
    [(["--method", "wave"], "--method wave needs --architecture force_reflecting"),
     (["--slave-stiffness", "1000"], "--slave-stiffness is a following slave's")],
)  # fmt: skip
def test_bilateral_option_errors_are_one_line_exit_2(tmp_path, capsys, extra, message):
    assert main(["bilateral", "--out", str(tmp_path / "o"), *extra]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"telesar bilateral: {message}") and err.count("\n") == 1
