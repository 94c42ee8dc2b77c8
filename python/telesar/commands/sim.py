"""``telesar sim``: push the simulated arm in MuJoCo's viewer and watch it come back.

Two lines to feel the impedance (the README's)::

    telesar sim                      # Ctrl + right drag on the hand pushes it
    telesar sim --Bd 5               # low damping: it rings

``--duration``, ``--lockstep``, ``--pull``, ``--key``, ``--screenshot`` and ``--log`` script a
run (tests, recordings): the same path as the mouse and the keyboard, a picture of the last
frame and a run log (``telesar log summary | plot | export``, ``telesar replay``).
"""

from __future__ import annotations

import argparse
import datetime
import math
import time

import numpy as np

import telesar
from telesar.commands.args import finite_float, new_file, outputs, pace_option, positive_float
from telesar.commands.robot import add_robot_options, robot_from_args
from telesar.control import DEFAULT_GAINS, OBSERVER_GAIN, STRATEGIES, ImpedanceController
from telesar.hw.report import log_columns
from telesar.hw.runlog import RunLog
from telesar.sim import MujocoArm
from telesar.sim.live import LiveRun
from telesar.sim.robot import robot_plant
from telesar.viewer.scene import ArmScene
from telesar.viewer.sim_app import FRAME_RATE, KEY_CODES, KEYS, Pull, SimApp
from telesar.viewer.window import open_view

EXTRA_COLUMNS = [f"p_theory_{a}" for a in "xyz"] + ["Md", "Bd", "Kd", "strategy", "observer"]


def _pull(text: str) -> Pull:
    """BODY:DX,DY,DZ@START-END: a drag of BODY's grab point by (DX, DY, DZ) [m] from START to
    END [s]."""
    try:
        body, rest = text.split(":", 1)
        delta, times = rest.split("@", 1)
        start, end = (float(x) for x in times.split("-", 1))
        d = np.array([float(x) for x in delta.split(",")])
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"'{text}' is not BODY:DX,DY,DZ@START-END (e.g. hand:0.05,0,0@0.5-1.5)"
        ) from None
    if d.shape != (3,) or not np.all(np.isfinite(d)) or not 0 <= start < end < math.inf:
        raise argparse.ArgumentTypeError(f"'{text}': 3 finite offsets [m], 0 <= START < END [s]")
    return Pull(body, start, end, d)


def _key(text: str) -> tuple[float, str]:
    """T:KEY: KEY pressed at T [s]."""
    t, _, name = text.partition(":")
    try:
        at = float(t)
    except ValueError:
        at = math.nan
    if name not in KEY_CODES or not at >= 0:
        raise argparse.ArgumentTypeError(f"'{text}' is not T:KEY with KEY one of {list(KEY_CODES)}")
    return at, name


def _log(path, plant: MujocoArm, args: argparse.Namespace) -> RunLog:
    """The run log: the hw commands' columns (what the simulation has no measure of is NaN)
    and the theory, the gains and the mode."""
    gains = " ".join(f"{k}={getattr(args, k):g}" for k in ("Md", "Bd", "Kd"))
    comment = (
        f"telesar {telesar.__version__} sim sim={args.profile} host=cpp {gains}\n"
        f"config {args.model or args.robot} control_rate {1.0 / plant.dt:g} Hz\n"
        f"start {datetime.datetime.now(datetime.timezone.utc).isoformat(timespec='milliseconds')}"
    )
    columns = log_columns(plant.arm.dof) + EXTRA_COLUMNS
    return RunLog(path, columns, comment=comment, overwrite=args.overwrite)


def _write(log: RunLog, records: dict, columns: list[str]) -> None:
    """The records of the live run as log rows."""
    n, nan = len(records["t"]), np.full(len(records["t"]), np.nan)
    values = {"t": records["t"], "wall": nan, "lateness": nan, "work": nan, "io": nan}
    for k, axis in enumerate("xyz"):
        values[f"p_WT_{axis}"] = records["p_WT"][:, k]
        values[f"p_WT0_{axis}"] = records["p_WT0"][:, k]
        values[f"p_theory_{axis}"] = records["p_theory"][:, k]
    for name in ("q", "qd", "tau"):
        for i in range(records["q"].shape[1]):
            values[f"{name}{i}"] = records[name][:, i]
            values[f"tau_measured{i}"] = nan
    for k, c in enumerate(("fx", "fy", "fz", "tx", "ty", "tz")):
        values[f"F_ext_WT_{c}"] = records["F_ext_WT"][:, k]
    for gain in ("Md", "Bd", "Kd"):
        values[gain] = records[gain][:, 0]
    values["strategy"], values["observer"] = records["redundancy"], records["observer"]
    # The supervisor every tick passed; the simulated arm's readings are always fresh.
    for name in ("state", "active", "latched"):
        values[name] = records[name]
    values["feedback_age"] = values["sensor_age"] = np.zeros(n)
    for row in np.column_stack([values[c] for c in columns]):
        log.append(*row)


def command(args: argparse.Namespace) -> int:
    """``telesar sim``: the live run until the window closes, --duration or Ctrl+C."""
    if args.lockstep and args.pace is not None:
        raise ValueError("--pace paces a run on the wall clock; --lockstep gates it frame by "
                         "frame, as fast as it can: give one of them")  # fmt: skip
    chosen = robot_from_args(args)
    plant = robot_plant(chosen, args.profile)
    controller = ImpedanceController(plant.arm, args.strategy, chosen.redundant_joint)
    controller.set_impedance(Md=args.Md, Bd=args.Bd, Kd=args.Kd)
    scene = ArmScene(plant.xml, chosen.tool_site, lite=args.lite)
    for pull in args.pull:  # before anything opens: a window, a renderer, the log
        scene.check_pull(pull.body)
    log = _log(args.log, plant, args) if args.log else None
    scene.set_state(chosen.q0(plant))  # the camera frames the arm as it starts
    observer = OBSERVER_GAIN if args.observer else 0.0
    # Lockstep: gated frame by frame, never paced (a slow pace must not throttle it).
    pace = 0.0 if args.lockstep else (1.0 if args.pace is None else args.pace)
    run = LiveRun(plant, controller, pace=pace, until=0.0 if args.lockstep else math.inf,
                  observer_gain=observer)  # fmt: skip
    app: SimApp | None = None
    shot = None
    with open_view(scene, headless=True if args.headless else None,
                   key_callback=lambda code: app and app.on_key(code)) as view:  # fmt: skip
        app = SimApp(scene, view, run, lockstep=args.lockstep, pulls=tuple(args.pull),
                     keys=tuple(args.key))  # fmt: skip
        timing = "lockstep" if args.lockstep else f"pace {pace:g}"
        print(f"telesar sim: {view.kind}, profile {args.profile}, {timing}; keys: "
              + ", ".join(f"{k} {w}" for k, w in KEYS.values()))  # fmt: skip
        run.start()
        try:
            while view.is_running():
                start = time.monotonic()
                state = app.frame()
                if log is not None:
                    _write(log, run.pop_records(), log.columns)
                if args.screenshot and shot is None and state.t >= args.screenshot_at:
                    shot = view.screenshot(args.screenshot)
                if args.duration is not None and state.t >= args.duration:
                    break
                if not args.lockstep:
                    time.sleep(max(0.0, 1.0 / FRAME_RATE - (time.monotonic() - start)))
            if args.screenshot is not None and shot is None and view.is_running():
                shot = view.screenshot(args.screenshot)  # the last frame
        except KeyboardInterrupt:
            pass
        finally:
            ticks = run.stop()
            if log is not None:
                _write(log, run.pop_records(), log.columns)
                log.close()
    done = f"telesar sim: {ticks} ticks, {app.frames} frames, t = {app.state.t:.3f} s"
    print(done + (f"; screenshot {shot}" if shot else "") + (f"; log {args.log}" if log else ""))
    return 0


def add_parser(commands) -> None:
    """Adds ``telesar sim`` to the ``telesar`` parser's ``commands``."""
    help_text = "the arm under impedance control in MuJoCo's viewer: push it, change its gains"
    p = commands.add_parser("sim", help=help_text, description=help_text)
    add_robot_options(p)
    p.add_argument("--profile", choices=["ideal", "realistic"], default="ideal",
                   help="physics profile")  # fmt: skip
    p.add_argument("--strategy", choices=list(STRATEGIES), default="shoulder_yaw_pd",
                   help="redundancy resolution at the start (the = key switches it)")  # fmt: skip
    for gain, unit in (("Md", "kg"), ("Bd", "N s/m"), ("Kd", "N/m")):
        p.add_argument(f"--{gain}", type=positive_float, default=DEFAULT_GAINS[gain],
                       help=f"[{unit}] target {gain} (translation)")  # fmt: skip
    p.add_argument("--observer", action="store_true", help="the momentum observer on")
    pace_option(
        p,
        "simulated",
        default=None,
        help_tail=", on the wall clock (default: 1; --lockstep runs as fast as it can)",
    )
    p.add_argument("--lockstep", action="store_true",
                   help="each frame exactly 1/60 s of simulation (reproducible runs)")  # fmt: skip
    p.add_argument("--duration", type=finite_float, metavar="S", help="[s] simulated, then stop")
    p.add_argument("--pull", type=_pull, action="append", default=[], metavar="BODY:D@T0-T1",
                   help="scripted Ctrl+right drag, e.g. hand:0.05,0,0@0.5-1.5 [m, s]")  # fmt: skip
    p.add_argument("--key", type=_key, action="append", default=[], metavar="T:KEY",
                   help="scripted key press, e.g. 1.0:Up")  # fmt: skip
    p.add_argument("--headless", action="store_true", help="render offscreen (MUJOCO_GL=egl)")
    p.add_argument("--screenshot", type=new_file, metavar="PNG", help="a frame as a picture")
    p.add_argument("--screenshot-at", type=finite_float, default=math.inf, metavar="S",
                   help="[s] simulated time of that frame (default: the last)")  # fmt: skip
    p.add_argument("--log", type=new_file, metavar="CSV", help="run log of every tick")
    outputs(p, files=("log", "screenshot"), inputs=("model",))
    p.add_argument("--lite", action="store_true", help="no shadows nor reflections")
    p.set_defaults(func=command)
