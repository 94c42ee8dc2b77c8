"""The tables of docs/metrics.md, made from the experiments' metrics JSON (never typed in).

Each table sits in docs/metrics.md between ``<!-- table:NAME -->`` and ``<!-- end -->``; the
test (tests/test_metrics_tables.py) runs the experiments and fails where a table differs from
what they give. After a change that moves the numbers, rewrite them from a run:

    python tools/metrics_tables.py --write

(it runs ``telesar reproduce`` and the OpenArm runs into a temporary folder, about a minute).
"""

from __future__ import annotations

import argparse
import json
import math
import re
import subprocess
import sys
import tempfile
from pathlib import Path

DOC = Path(__file__).resolve().parents[1] / "docs" / "metrics.md"
# The runs behind the tables: (folder, telesar command line) under one output folder.
RUNS = {
    "bundled": ["reproduce"],
    "openarm_left": ["fig5", "--robot", "openarm-left"],
    "openarm_right_fig7": ["fig7", "--robot", "openarm-right"],
    "openarm_right_elbow": ["elbow", "--robot", "openarm-right"],
}
BILATERAL_ROWS = [("wall", a) for a in ("unilateral", "force_reflecting", "impedance_bilateral")]
BILATERAL_ROWS += [("soft", a) for a in ("unilateral", "force_reflecting", "impedance_bilateral")]
BILATERAL_ROWS += [(s, "impedance_bilateral") for s in ("chirp", "free", "elbow")]
VARIANTS = {"ours": "ours", "paper": "paper", "pseudo_inverse": "pseudo-inverse"}


def _runs(root: Path, name: str, kind: str) -> list[dict]:
    data = json.loads((root / name / f"{kind}_metrics.json").read_text())
    return data["cases"] if kind == "fig5" else data["runs"]


def _row(*cells: str) -> str:
    """One Markdown table row of the cells' texts."""
    return "| " + " | ".join(cells) + " |"


def fig5_rows(root: Path) -> list[str]:
    """Fig. 5 along x without compensation: x(0), overshoot (theory), rms error / x(0)."""
    rows = []
    for arm, name in (("bundled", "bundled"), ("OpenArm left", "openarm_left")):
        cases = [c for c in _runs(root, name, "fig5") if c["axis"] == "x"
                 and c["compensation"] == "none"]  # fmt: skip
        for c in sorted(cases, key=lambda c: (c["profile"] != "ideal", c["Bd"])):
            rows.append(_row(arm, c["profile"], f"{c['Bd']:g}",
                             f"{1e3 * c['initial_displacement_m']:.2f}",
                             f"{c['overshoot_measured']:.3f} ({c['overshoot_theory']:.3f})",
                             f"{c['rms_error_vs_theory']:.4f}"))  # fmt: skip
    return rows


def teleop_rows(root: Path) -> list[str]:
    """Fig. 7 errors and the elbow experiment's drift and swivel tracking, per variant."""
    rows = []
    arms = (("bundled", "bundled", "bundled"),
            ("OpenArm right", "openarm_right_fig7", "openarm_right_elbow"))  # fmt: skip
    for arm, fig7, elbow in arms:
        swings = {(r["profile"], r["variant"]): r for r in _runs(root, elbow, "elbow")}
        for r in _runs(root, fig7, "fig7"):
            if r["profile"] == "ideal" and r["variant"] != "ours":
                continue
            e = swings[(r["profile"], r["variant"])]
            rows.append(_row(arm, r["profile"], VARIANTS[r["variant"]],
                             f"{1e3 * r['max_error_m']:.2f}",
                             f"{1e3 * r['steady_state_error_m']:.2f}",
                             f"{1e3 * e['hand_position_drift_m']:.2f}",
                             f"{math.degrees(e['swivel_tracking_rms_rad']):.2f}"))  # fmt: skip
    return rows


def bilateral_rows(root: Path) -> list[str]:
    """The bilateral runs (realistic): errors, felt stiffness, transparency, swivel, energy."""
    runs = {(r["scenario"], r["architecture"]): r for r in _runs(root, "bundled", "bilateral")
            if r["profile"] == "realistic"}  # fmt: skip
    rows = []
    for key in BILATERAL_ROWS:
        r = runs[key]
        felt = r["perceived_stiffness_n_per_m"]
        stiffness = "" if felt is None else f"{felt:.0f} ({r['env_stiffness_n_per_m']:.0f})"
        z, force = r["transparency_db_max_dev"], r["force_error_steady_rel"]
        rows.append(_row(key[0], key[1], f"{1e3 * r['position_error_max_m']:.2f}",
                         "" if force is None else f"{force:.3f}", stiffness,
                         "" if z is None else f"max {z:.2f} (0.1-5 Hz)",
                         f"{r['swivel_error_rms_deg']:.2f}",
                         f"{1e3 * r['energy_generated_j']:.3f}",
                         "yes" if r["stable"] else "no"))  # fmt: skip
    return rows


TABLES = {"fig5": fig5_rows, "teleop": teleop_rows, "bilateral": bilateral_rows}
_BLOCK = re.compile(r"(<!-- table:(\w+) -->\n\n(?:.*\n){2})((?:\|.*\n)*)(\n<!-- end -->)")


def documented(text: str) -> dict[str, list[str]]:
    """The data rows of each marked table of ``text`` (its header and rule left out)."""
    return {m[2]: m[3].splitlines() for m in _BLOCK.finditer(text)}


def rewrite(text: str, root: Path) -> str:
    """``text`` with every marked table's rows made from the runs under ``root``."""
    return _BLOCK.sub(lambda m: m[1] + "".join(r + "\n" for r in TABLES[m[2]](root)) + m[4], text)


def run_all(root: Path, telesar: list[str]) -> None:
    """The runs behind the tables, each into its folder under ``root``."""
    for name, argv in RUNS.items():
        subprocess.run([*telesar, *argv, "--out", str(root / name)], check=True,
                       capture_output=True, text=True)  # fmt: skip


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--write", action="store_true", help="rewrite docs/metrics.md's tables")
    args = p.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        run_all(Path(tmp), [sys.executable, "-m", "telesar"])
        text = rewrite(DOC.read_text(), Path(tmp))
    if args.write:
        DOC.write_text(text)
    else:
        print(text, end="")
    return 0


if __name__ == "__main__":
    sys.exit(main())
