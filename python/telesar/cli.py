"""The ``telesar`` command line (``telesar --help``; each command's ``--help``).

telesar info | validate | export-arm        the arm model, the core against MuJoCo, its file
telesar fig5 | fig7 | elbow | reproduce     the paper's experiments, figures, summary.md
telesar hw check | gravity | impedance | teleop | bench    the real arm, or --sim drives
telesar bench [--native]                    the control tick's timing
telesar log summary | plot | export         a run log or an experiment's CSV (MCAP export)
telesar sim | replay                        live in MuJoCo's viewer: push the arm; play a log
"""

from __future__ import annotations

import argparse
import os
import sys
import textwrap
import warnings
from importlib import metadata
from typing import TextIO

import mujoco
import numpy as np

from telesar.chain import find_chain
from telesar.commands.args import (
    Parser,
    check_outputs,
    existing_file,
    new_file,
    nonnegative_float,
    nonnegative_int,
    outputs,
    positive_float,
    positive_int,
    probability,
    scheduler_address,
    viewer_options,
)
from telesar.commands.robot import add_robot_options, robot_from_args
from telesar.data import ARM_XML
from telesar.mjcf import site_id
from telesar.model import ArmModel
from telesar.optional import MissingDependency
from telesar.validate import compare_with_mujoco
from telesar.viewer.watch import watching

TOLERANCE = 1e-9  # relative agreement required by `telesar validate`


def _locked(args: argparse.Namespace) -> dict | None:
    """--lock NAME=VALUE pairs ({} with --base or --lock-rest: the other joints at qpos0)."""
    if not (args.lock or args.base or args.lock_rest):
        return None
    return dict(args.lock)


def _resolve_model(args: argparse.Namespace) -> mujoco.MjModel:
    """The MjModel of --model, or of --robot's scene (neither: the bundled arm's MJCF); sets
    args.model (its name in what is printed) and args.tool_site (the robot's by default)."""
    from telesar.models.robots import robot

    if args.robot is not None and args.model is not None:
        raise ValueError("--robot and --model both name the arm: give one")
    if args.model is None and args.robot is None:
        args.model = ARM_XML  # the bundled arm's own file (the scene holds it on a floor)
    if args.model is None:
        chosen = robot(args.robot)
        args.tool_site = args.tool_site or chosen.tool_site
        scene = chosen.scene
        args.model = scene if isinstance(scene, str) else chosen.name
        if isinstance(scene, str):
            return mujoco.MjModel.from_xml_path(scene)
        return scene().compile()
    args.tool_site = args.tool_site or "tool"
    return mujoco.MjModel.from_xml_path(str(args.model))


def _load(args: argparse.Namespace) -> tuple[mujoco.MjModel, ArmModel]:
    model = _resolve_model(args)
    return model, ArmModel.from_mujoco(model, args.tool_site, args.base, _locked(args))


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
    chain = find_chain(model, site_id(model, args.tool_site), args.base, _locked(args))
    qadr = [int(model.jnt_qposadr[j]) for j in chain.joints]
    for k in range(model.nkey):  # the chain's joints of each keyframe (the others locked)
        q = model.key_qpos[k][qadr]
        _print_pose(f"tool pose at keyframe '{model.key(k).name}'", arm.tool_pose(q))
    if model.nkey == 0:
        _print_pose("tool pose at q = 0", arm.tool_pose(np.zeros(arm.dof)))
    return 0


def validate(args: argparse.Namespace) -> int:
    """Compares the core with MuJoCo on random states; non-zero exit if any error > 1e-9."""
    model, arm = _load(args)
    errors = compare_with_mujoco(
        model, args.tool_site, args.states, args.seed, arm, args.base, _locked(args)
    )
    print(f"{args.model}: {args.states} random states, seed {args.seed}, chain {arm.joint_names}")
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


def progress(done: int, total: int, label: str, stream: TextIO | None = None) -> None:
    """Progress on ``stream`` (stderr): a bar redrawn in place on a terminal, else (a log
    file, a pipe, a notebook's captured output) one plain line per step."""
    stream = stream or sys.stderr
    if not stream.isatty():
        print(f"{done}/{total} {label}", file=stream, flush=True)
        return
    width = 30
    filled = width * done // total if total else width
    end = "\n" if done == total else ""
    bar = f"[{'#' * filled}{'.' * (width - filled)}]"
    print(f"\r{bar} {done}/{total} {label:<24}", end=end, file=stream, flush=True)


def _print_table(kind: str, labels: list[str], rows: list[tuple[list[str], dict]]) -> None:
    """An experiment's table with the columns and notes of summary.md (same units): the
    labels left-aligned, the metrics right-aligned."""
    from telesar.experiments.reproduce import COLUMNS, NOTES, cells

    table = [labels + [title for title, *_ in COLUMNS[kind]]]
    table += [row_labels + cells(kind, metrics) for row_labels, metrics in rows]
    widths = [max(len(row[i]) for row in table) for i in range(len(table[0]))]
    n = len(labels)
    for row in table:
        aligned = [
            f"{c:<{w}}" if i < n else f"{c:>{w}}"
            for i, (c, w) in enumerate(zip(row, widths, strict=True))
        ]
        print("  ".join(aligned))
    print(textwrap.fill(NOTES[kind], width=100))


def _executor(args: argparse.Namespace) -> int | str | None:
    """Where a sweep's runs go: ``--scheduler``'s cluster, else ``--jobs`` processes (1: here,
    0, the default: one per core; here when watched with ``--viewer``)."""
    from telesar.experiments.cells import from_jobs

    jobs = 1 if args.jobs == 0 and getattr(args, "viewer", False) else args.jobs
    return args.scheduler or from_jobs(jobs or None)


def fig5(args: argparse.Namespace) -> int:
    """Runs the Fig. 5 push experiment; writes figure, CSVs and metrics; prints a summary."""
    from telesar.control import OBSERVER_GAIN
    from telesar.experiments.fig5 import run_fig5

    profiles = ["ideal", "realistic"] if args.profile == "all" else [args.profile]
    gain = {"none": None, "observer": OBSERVER_GAIN}[args.compensation]
    with watching(args, "fig5"):
        results = run_fig5(args.out, profiles, progress, gain, _executor(args),
                           robot_from_args(args))  # fmt: skip
    rows = [([c.profile, c.axis, f"{c.Bd:g}"], c.metrics) for c in results]
    _print_table("fig5", ["profile", "axis", "Bd [N s/m]"], rows)
    rtf = sum(c.real_time_factor for c in results) / len(results)
    print(f"real-time factor of the control loop: {rtf:.1f} (simulated s per wall-clock s)")
    print(f"wrote {args.out}/fig5.png, fig5_metrics.json and {len(results)} CSV files")
    return 0


def _teleop(kind: str, args: argparse.Namespace) -> int:
    from telesar.experiments.teleop import run_experiment

    profiles = ["ideal", "realistic"] if args.profile == "all" else [args.profile]
    with watching(args, kind):
        runs = run_experiment(kind, args.out, profiles, progress, robot_from_args(args))
    _print_table(kind, ["profile", "variant"], [([r.profile, r.variant], r.metrics) for r in runs])
    rtf = sum(r.metrics["real_time_factor"] for r in runs) / len(runs)
    print(f"real-time factor of the control loop: {rtf:.1f} (simulated s per wall-clock s)")
    print(f"wrote {args.out}/{kind}.png, {kind}_metrics.json and {len(runs)} CSV files")
    return 0


def fig7(args: argparse.Namespace) -> int:
    """Scenario (a): master-slave tracking along x; figure, CSVs, metrics."""
    return _teleop("fig7", args)


def elbow(args: argparse.Namespace) -> int:
    """Scenario (b): the operator's elbow swings, the hand stays; figure, CSVs, metrics."""
    return _teleop("elbow", args)


def _check_delay(delay: float, scenarios: tuple[str, ...]) -> None:
    """ValueError for a round trip that no run of ``scenarios`` outlasts (nothing would come
    back: its metrics would say nothing, its stability trivially)."""
    from telesar.bilateral.scenarios import intention

    for scenario in scenarios:
        duration = intention(scenario, 1e-3).duration
        if delay >= duration:
            raise ValueError(f"--delay {delay:g} s is not shorter than the {scenario} run "
                             f"({duration:g} s): nothing would come back within it")  # fmt: skip


def bilateral(args: argparse.Namespace) -> int:
    """Bilateral teleoperation: every scenario and architecture; figures, CSVs, metrics."""
    from telesar.experiments.bilateral import run_experiment

    profiles = ["ideal", "realistic"] if args.profile == "all" else [args.profile]
    pick = lambda value, every: every if value == "all" else (value,)  # noqa: E731
    from telesar.bilateral.channel import Network
    from telesar.bilateral.control import ARCHITECTURES
    from telesar.bilateral.scenarios import SCENARIOS

    network = Network(args.delay, args.jitter, args.loss)
    architectures = pick(args.architecture, ARCHITECTURES)
    if args.method == "wave" and architectures != ("force_reflecting",):
        raise ValueError("--method wave needs --architecture force_reflecting")
    if args.slave_stiffness is not None and "impedance_bilateral" in architectures:
        raise ValueError("--slave-stiffness is a following slave's: choose --architecture "
                         "unilateral or force_reflecting")  # fmt: skip
    scenarios = pick(args.scenario, SCENARIOS)
    _check_delay(args.delay, scenarios)
    rows = run_experiment(args.out, profiles, architectures, scenarios,
                          progress, _executor(args), network, args.method,
                          args.slave_stiffness, args.engine)  # fmt: skip
    labels = ["profile", "scenario", "architecture"]
    _print_table("bilateral", labels, [([r["profile"], r["scenario"], r["architecture"]], r)
                                       for r in rows])  # fmt: skip
    print(f"wrote {args.out}/bilateral_metrics.json, the figures and {len(rows)} CSV files")
    return 0


def reproduce(args: argparse.Namespace) -> int:
    """Every experiment in both profiles, the figures and summary.md."""
    from telesar.experiments.reproduce import reproduce as run_all

    path = run_all(args.out, progress, _executor(args))
    print(path.read_text())
    print(f"wrote {path}")
    return 0


def _version() -> str:
    """The installed package's version (its metadata: pyproject.toml's, the one source)."""
    try:
        return metadata.version("telesar")
    except metadata.PackageNotFoundError:
        return "unknown (not installed)"


def _lock_pair(text: str) -> tuple[str, float]:
    """JOINT=Q: a joint's name and its locked position [rad or m]."""
    joint, sep, value = text.partition("=")
    try:
        q = float(value)
    except ValueError:
        q = float("nan")
    if not sep or not joint or not np.isfinite(q):
        raise argparse.ArgumentTypeError(f"expected JOINT=Q with a finite Q, got '{text}'")
    return joint, q


def _model_options(sub: argparse.ArgumentParser) -> None:
    from telesar.models.robots import ROBOTS

    sub.add_argument("--robot", choices=ROBOTS,
                     help="a bundled robot's arm, as the experiments' --robot (default: the "
                     "bundled arm's MJCF)")  # fmt: skip
    sub.add_argument("--model", type=existing_file, metavar="PATH",
                     help="MJCF file of another arm (default: the --robot's)")  # fmt: skip
    sub.add_argument("--tool-site", metavar="NAME",
                     help="site of the tool (default: the robot's, tool for --model)")  # fmt: skip
    sub.add_argument("--base", metavar="BODY",
                     help="body the chain starts below; every joint off the path to the tool "
                     "is locked (default: the world, one serial chain)")  # fmt: skip
    sub.add_argument("--lock", type=_lock_pair, action="append", default=[], metavar="JOINT=Q",
                     help="lock a joint at Q [rad or m] (the other joints off the chain: at "
                     "their reference positions)")  # fmt: skip
    sub.add_argument("--lock-rest", action="store_true",
                     help="lock the joints off the path to the tool at their qpos0")  # fmt: skip


def _experiment_options(sub: argparse.ArgumentParser) -> None:
    sub.add_argument("--out", required=True, metavar="FOLDER", help="output folder (created)")
    outputs(sub, folders=("out",))
    sub.add_argument("--profile", choices=["ideal", "realistic", "all"], default="all",
                     help="physics profile(s) to run")  # fmt: skip
    viewer_options(sub)


def stability_map(args: argparse.Namespace) -> int:
    """The bilateral stability map (telesar.experiments.stability_map): JSON, heat maps, table."""
    from telesar.experiments.stability_map import GRID, QUICK, run_map

    executor = _executor(args)
    grid = QUICK if args.quick else GRID
    rows = run_map(args.out, grid, args.architecture, executor, progress, args.engine)
    failed = [r for r in rows if "error" in r]
    keys = ("method", "rtt_s", "env_stiffness_n_per_m", "jitter_rel", "loss", "stable",
            "energy_generated_j", "max_drift_m", "force_error_rel")  # fmt: skip
    print(" ".join(f"{k:>12.12}" for k in keys))
    for r in rows:
        print(" ".join(f"{_short(r.get(k)):>12}" for k in keys))
    for r in failed:
        print(f"failed: {r['error']} ({', '.join(f'{k}={r[k]}' for k in keys[:5])})")
    print(f"wrote {args.out}/stability_map.json and the heat maps ({len(rows)} cells, "
          f"{len(failed)} failed)")  # fmt: skip
    return 1 if failed else 0


def _short(value) -> str:
    """A table cell: numbers in 4 significant digits, '-' for None."""
    if value is None:
        return "-"
    return f"{value:.4g}" if isinstance(value, float) else str(value)


def _sweep_options(sub: argparse.ArgumentParser, what: str) -> None:
    """--jobs N or --scheduler ADDRESS: where a sweep's ``what`` run (telesar.experiments.sweep)."""
    where = sub.add_mutually_exclusive_group()
    where.add_argument("--jobs", type=nonnegative_int, default=0, metavar="N",
                       help=f"{what} in parallel: 0 one local process per core (in this "
                       "process with --viewer), 1 in this process, N > 1 in N "
                       "processes")  # fmt: skip
    where.add_argument("--scheduler", type=scheduler_address, metavar="ADDRESS",
                       help=f"run the {what} on the Dask cluster of this scheduler "
                       "(tcp://host:8786; dask scheduler, dask worker; "
                       "pip install 'telesar[dask]')")  # fmt: skip


def build_parser() -> argparse.ArgumentParser:
    """The ``telesar`` command line: every subcommand, its options typed and validated
    (:mod:`telesar.commands.args`), their units and defaults in the help."""
    parser = Parser(
        prog="telesar", description="telesar: impedance control of a teleexistence slave arm"
    )
    parser.add_argument("--version", action="version", version=f"%(prog)s {_version()}")
    commands = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for name, func, help_text in (
        ("info", info, "print the arm's joints, limits and tool pose"),
        ("validate", validate, "check the C++ core against MuJoCo"),
        ("export-arm", export_arm, "write the arm file for C++ programs (telesar_bench)"),
    ):
        sub = commands.add_parser(name, help=help_text, description=help_text)
        _model_options(sub)
        sub.set_defaults(func=func)
    commands.choices["export-arm"].add_argument(
        "--out", required=True, type=new_file, metavar="FILE", help="arm file to write"
    )
    outputs(commands.choices["export-arm"], files=("out",), inputs=("model",))
    check = commands.choices["validate"]
    check.add_argument("--states", type=positive_int, default=1000, help="random states compared")
    check.add_argument("--seed", type=nonnegative_int, default=0, help="seed of the states")
    help_text = "the paper's Fig. 5: push, let go, compare with theory"
    sub = commands.add_parser("fig5", help=help_text, description=help_text)
    _experiment_options(sub)
    sub.add_argument(
        "--compensation",
        choices=["none", "observer"],
        default="none",
        help="none: the paper's controller; observer: plus the momentum observer",
    )
    _sweep_options(sub, "cases")
    add_robot_options(sub)
    sub.set_defaults(func=fig5)
    for name, func, help_text in (
        ("fig7", fig7, "master-slave tracking along x (Fig. 7)"),
        ("elbow", elbow, "the elbow experiment"),
    ):
        sub = commands.add_parser(name, help=help_text, description=help_text)
        _experiment_options(sub)
        add_robot_options(sub)
        sub.set_defaults(func=func)
    help_text = "bilateral teleoperation: the operator feels what the slave touches"
    sub = commands.add_parser("bilateral", help=help_text, description=help_text)
    sub.add_argument("--out", required=True, metavar="FOLDER", help="output folder (created)")
    outputs(sub, folders=("out",))
    sub.add_argument("--profile", choices=["ideal", "realistic", "all"], default="all",
                     help="physics profile(s) to run")  # fmt: skip
    from telesar.bilateral.control import ARCHITECTURES
    from telesar.bilateral.passivity import METHODS
    from telesar.bilateral.scenarios import SCENARIOS

    sub.add_argument("--architecture", default="all", help="one architecture or all",
                     choices=[*ARCHITECTURES, "all"])  # fmt: skip
    sub.add_argument("--scenario", default="all", help="one scenario or all",
                     choices=[*SCENARIOS, "all"])  # fmt: skip
    _sweep_options(sub, "runs")
    sub.add_argument("--delay", type=nonnegative_float, default=0.0, metavar="S",
                     help="[s] round-trip delay of the link (half each way)")  # fmt: skip
    sub.add_argument("--jitter", type=nonnegative_float, default=0.0, metavar="R",
                     help="each way's latency spread, a fraction of its delay")  # fmt: skip
    sub.add_argument("--loss", type=probability, default=0.0, metavar="P",
                     help="fraction of packets lost, each way")  # fmt: skip
    sub.add_argument(
        "--method",
        choices=METHODS,
        default="none",
        help="the delay's control on both sides (wave: force_reflecting only)",
    )
    sub.add_argument("--slave-stiffness", type=positive_float, metavar="N_PER_M",
                     help="[N/m] a following slave's Kd (unilateral, force_reflecting) "
                     "(default: the paper's 300)")  # fmt: skip
    sub.add_argument("--engine", choices=("python", "cpp"), default="python",
                     help="the loop: python (the reference) or cpp (the same loop in C++) "
                     "(default: %(default)s)")  # fmt: skip
    sub.set_defaults(func=bilateral)
    help_text = "bilateral stability over delay, stiffness, jitter, loss and passivity method"
    sub = commands.add_parser("stability-map", help=help_text, description=help_text)
    sub.add_argument("--out", required=True, metavar="FOLDER", help="output folder (created)")
    outputs(sub, folders=("out",))
    from telesar.bilateral.session import ENGINES
    from telesar.experiments.stability_map import ARCHITECTURE, ENGINE

    sub.add_argument("--quick", action="store_true", help="a small grid (9 cells) for a check")
    sub.add_argument("--engine", choices=ENGINES, default=ENGINE,
                     help="the loop of each cell: cpp (the bilateral loop in C++) or python (the "
                     "reference) (default: %(default)s)")  # fmt: skip
    sub.add_argument("--architecture", choices=ARCHITECTURES, default=ARCHITECTURE,
                     help="the bilateral architecture mapped (default: force_reflecting with a "
                     "stiff following slave)")  # fmt: skip
    _sweep_options(sub, "cells")
    sub.set_defaults(func=stability_map)
    from telesar.commands.bench import add_parser as add_bench
    from telesar.commands.hw import add_parser as add_hw
    from telesar.commands.hw_bench import add_parser as add_hw_bench
    from telesar.commands.hw_master import add_parser as add_hw_master
    from telesar.commands.log import add_parser as add_log
    from telesar.commands.replay import add_parser as add_replay
    from telesar.commands.sim import add_parser as add_sim

    hw = add_hw(commands)  # its subcommands, then the hosts' timing and the master's end
    add_hw_bench(hw)
    add_hw_master(hw)
    add_bench(commands)
    add_log(commands)
    add_sim(commands)
    add_replay(commands)
    help_text = "every experiment of the paper and summary.md"
    sub = commands.add_parser("reproduce", help=help_text, description=help_text)
    sub.add_argument("--out", required=True, metavar="FOLDER", help="output folder (created)")
    outputs(sub, folders=("out",))
    _sweep_options(sub, "runs")
    sub.set_defaults(func=reproduce)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Runs the command line; its exit code: 0 done, 1 failed (a check, a stop), 2 an error
    (a bad argument or input, reported in one line on stderr, no traceback)."""
    args = build_parser().parse_args(argv)
    # A warning as one line on stderr ("telesar: warning: ..."), not Python's source line.
    warnings.formatwarning = lambda message, *_: f"telesar: warning: {message}\n"
    try:
        check_outputs(args)  # before anything runs: nothing replaced unasked
        code = args.func(args)
        sys.stdout.flush()  # here, where a closed pipe can still be caught
        return code
    except BrokenPipeError:
        # The reader went away (`telesar info | head -2`): end quietly, as CPython advises,
        # with stdout on devnull so that the interpreter's last flush does not fail again.
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 1
    except (ValueError, OSError, RuntimeError, MissingDependency) as error:
        print(f"telesar {args.command}: {error}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
