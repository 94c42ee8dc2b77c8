"""The ``telesar`` command line.

telesar info [--model PATH] [--tool-site NAME]       the arm: joints, limits, tool pose
telesar validate [--model PATH] [--states N] [--seed S]   the core against MuJoCo
"""

from __future__ import annotations

import argparse
import sys

import mujoco
import numpy as np

from telesar.model import ArmModel
from telesar.models import ARM_XML
from telesar.validate import compare_with_mujoco

TOLERANCE = 1e-9  # relative agreement required by `telesar validate`


def _load(args: argparse.Namespace) -> tuple[mujoco.MjModel, ArmModel]:
    model = mujoco.MjModel.from_xml_path(str(args.model))
    return model, ArmModel.from_mujoco(model, args.tool_site)


def _print_pose(label: str, T: np.ndarray) -> None:
    quat = np.zeros(4)
    mujoco.mju_mat2Quat(quat, T[:3, :3].reshape(9))
    print(
        f"{label}: position [m] {np.array2string(T[:3, 3], precision=4)}"
        f"  quat (w x y z) {np.array2string(quat, precision=4)}"
    )


def info(args: argparse.Namespace) -> int:
    """Prints the joints, limits, drives and tool pose of an arm."""
    model, arm = _load(args)
    print(
        f"{args.model}: {arm.dof} hinge joints, tool site '{args.tool_site}', "
        f"mass {sum(link.mass for link in arm.links):.3f} kg, gravity {arm.gravity} m/s^2"
    )
    header = (
        f"{'joint':<16}{'min [deg]':>10}{'max [deg]':>10}{'tau_max [Nm]':>14}"
        f"{'armature':>10}{'damping':>9}{'friction':>10}"
    )
    print(header)
    print("-" * len(header))
    for i, name in enumerate(arm.joint_names):
        print(
            f"{name:<16}{np.degrees(arm.lower_limits[i]):>10.1f}"
            f"{np.degrees(arm.upper_limits[i]):>10.1f}{arm.torque_limits[i]:>14.1f}"
            f"{arm.armature[i]:>10.3f}{arm.damping[i]:>9.2f}{arm.friction_loss[i]:>10.2f}"
        )
    for k in range(model.nkey):
        q = model.key_qpos[k]
        _print_pose(f"tool pose at keyframe '{model.key(k).name}'", arm.tool_pose(q))
    if model.nkey == 0:
        _print_pose("tool pose at q = 0", arm.tool_pose(np.zeros(arm.dof)))
    return 0


def validate(args: argparse.Namespace) -> int:
    """Compares the core with MuJoCo on random states; non-zero exit if any error > 1e-9."""
    model, _ = _load(args)
    errors = compare_with_mujoco(model, args.tool_site, args.states, args.seed)
    print(f"{args.model}: {args.states} random states, seed {args.seed}")
    print(f"{'quantity':<28}{'max relative error':>20}")
    for name, error in errors.items():
        print(f"{name:<28}{error:>20.2e}{'' if error <= TOLERANCE else '  FAIL'}")
    return 0 if all(e <= TOLERANCE for e in errors.values()) else 1


def export_arm(args: argparse.Namespace) -> int:
    """Writes the arm file that C++ programs load (telesar/model_io.hpp, telesar_bench)."""
    _, arm = _load(args)
    arm.save(args.out)
    print(f"wrote {args.out} ({arm.dof} joints)")
    return 0


def _progress(done: int, total: int, label: str) -> None:
    """A progress bar on stderr."""
    width = 30
    filled = width * done // total
    end = "\n" if done == total else ""
    print(
        f"\r[{'#' * filled}{'.' * (width - filled)}] {done}/{total} {label:<24}",
        end=end,
        file=sys.stderr,
        flush=True,
    )


def fig5(args: argparse.Namespace) -> int:
    """Runs the Fig. 5 push experiment; writes figure, CSVs and metrics; prints a summary."""
    from telesar.experiments.fig5 import run_fig5

    profiles = ["ideal", "realistic"] if args.profile == "all" else [args.profile]
    from telesar.control import OBSERVER_GAIN

    gain = {"none": None, "observer": OBSERVER_GAIN}[args.compensation]
    results = run_fig5(args.out, profiles, _progress, gain, args.jobs)
    print(
        f"{'profile':<10}{'axis':<5}{'Bd':>6}{'x(0) [mm]':>10}{'overshoot':>10}{'theory':>8}"
        f"{'rms err':>9}{'settle [s]':>11}{'off-axis [mm]':>14}"
    )
    for case in results:
        m = case.metrics
        settle = "-" if m["settling_time_s"] is None else f"{m['settling_time_s']:.3f}"
        print(
            f"{case.profile:<10}{case.axis:<5}{case.Bd:>6g}"
            f"{m['initial_displacement_m'] * 1e3:>10.2f}{m['overshoot_measured']:>10.3f}"
            f"{m['overshoot_theory']:>8.3f}"
            f"{m['rms_error_vs_theory']:>9.4f}{settle:>11}{m['off_axis_drift_m'] * 1e3:>14.2f}"
        )
    rtf = sum(c.real_time_factor for c in results) / len(results)
    print(f"real-time factor of the control loop: {rtf:.1f} (simulated s per wall-clock s)")
    print(f"wrote {args.out}/fig5.png, fig5_metrics.json and {len(results)} CSV files")
    return 0


def _teleop(kind: str, args: argparse.Namespace) -> int:
    from telesar.experiments.teleop import run_experiment

    profiles = ["ideal", "realistic"] if args.profile == "all" else [args.profile]
    runs = run_experiment(kind, args.out, profiles, _progress)
    keys = {
        "fig7": ("max_error_m", "steady_state_error_m", "rms_error_m"),
        "elbow": ("hand_position_drift_m", "swivel_tracking_rms_rad", "swivel_amplitude_rad"),
    }[kind]
    print(f"{'profile':<10}{'variant':<16}" + "".join(f"{k:>24}" for k in keys))
    for r in runs:
        print(f"{r.profile:<10}{r.variant:<16}" + "".join(f"{r.metrics[k]:>24.5f}" for k in keys))
    rtf = sum(r.metrics["real_time_factor"] for r in runs) / len(runs)
    print(f"real-time factor of the control loop: {rtf:.1f}")
    print(f"wrote {args.out}/{kind}.png, {kind}_metrics.json and {len(runs)} CSV files")
    return 0


def fig7(args: argparse.Namespace) -> int:
    """Scenario (a): master-slave tracking along x; figure, CSVs, metrics."""
    return _teleop("fig7", args)


def elbow(args: argparse.Namespace) -> int:
    """Scenario (b): the operator's elbow swings, the hand stays; figure, CSVs, metrics."""
    return _teleop("elbow", args)


def reproduce(args: argparse.Namespace) -> int:
    """Every experiment in both profiles, the figures and summary.md."""
    from telesar.experiments.reproduce import reproduce as run_all

    path = run_all(args.out, _progress)
    print(path.read_text())
    print(f"wrote {path}")
    return 0


def build_parser() -> argparse.ArgumentParser:
    """The ``telesar`` command line."""
    parser = argparse.ArgumentParser(
        prog="telesar", description="telesar: impedance control of a teleexistence slave arm"
    )
    commands = parser.add_subparsers(dest="command", required=True)
    for name, func, help_text in (
        ("info", info, "print the arm's joints, limits and tool pose"),
        ("validate", validate, "check the C++ core against MuJoCo"),
        ("export-arm", export_arm, "write the arm file for C++ programs (telesar_bench)"),
    ):
        sub = commands.add_parser(name, help=help_text)
        sub.add_argument("--model", default=ARM_XML, help="MJCF file (default: the bundled arm)")
        sub.add_argument("--tool-site", default="tool", help="site of the tool (default: tool)")
        sub.set_defaults(func=func)
    commands.choices["export-arm"].add_argument("--out", required=True, help="arm file to write")
    commands.choices["validate"].add_argument("--states", type=int, default=1000)
    commands.choices["validate"].add_argument("--seed", type=int, default=0)
    sub = commands.add_parser("fig5", help="the paper's Fig. 5: push, let go, compare with theory")
    sub.add_argument("--out", required=True, help="output folder")
    sub.add_argument("--profile", choices=["ideal", "realistic", "all"], default="all")
    sub.add_argument(
        "--compensation",
        choices=["none", "observer"],
        default="none",
        help="none: the paper's controller; observer: plus the momentum observer",
    )
    sub.add_argument("--jobs", type=int, default=1, help="cases run in parallel (processes)")
    sub.set_defaults(func=fig5)
    for name, func, help_text in (
        ("fig7", fig7, "master-slave tracking along x (Fig. 7)"),
        ("elbow", elbow, "the elbow experiment"),
    ):
        sub = commands.add_parser(name, help=help_text)
        sub.add_argument("--out", required=True, help="output folder")
        sub.add_argument("--profile", choices=["ideal", "realistic", "all"], default="all")
        sub.set_defaults(func=func)
    from telesar.bench.cli import add_parser as add_bench
    from telesar.hw.cli import add_parser as add_hw

    add_hw(commands)
    add_bench(commands)
    sub = commands.add_parser("reproduce", help="every experiment of the paper and summary.md")
    sub.add_argument("--out", required=True, help="output folder")
    sub.set_defaults(func=reproduce)
    return parser


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return args.func(args)
    except (ValueError, OSError, RuntimeError) as error:
        print(f"telesar {args.command}: {error}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
