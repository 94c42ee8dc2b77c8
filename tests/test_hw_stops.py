"""Every fault of the fault table, in gravity, impedance and teleop, through `telesar hw`
on lockstep simulated drives: the arm comes to rest and is held, and the drives end braked."""

from __future__ import annotations

import re

import numpy as np
import pytest

import telesar
import telesar.commands.hw as cli
from telesar import _core
from telesar.cli import build_parser
from telesar.hw.config import ROBOT_TOML
from telesar.hw.cpp_host import CppHost

INJECT = 300  # tick of the fault
DURATION = 1.6  # [s] the whole run: the stop, then the held arm
HOLD = 5e-3  # [m] how far the tool may move once at rest (or from a still start)
REST_SPEED = 2e-3  # [m/s] the tool is at rest below this
Q_FIG4 = telesar.keyframe("fig4")


def _toml(tmp_path, edit=None, safety: str = "") -> str:
    text = ROBOT_TOML.read_text()
    if edit:
        text = edit(text)
    path = tmp_path / "robot.toml"
    path.write_text(text + ("\n[safety]\n" + safety if safety else ""))
    return str(path)


def _narrow(text: str, key: str, values) -> str:
    """Adds ``key = value`` to each [[joints]] table, in order."""
    parts = text.split("[[joints]]")
    for i, value in enumerate(values):
        parts[i + 1] = f"\n{key} = {value!r}" + parts[i + 1]
    return "[[joints]]".join(parts)


def _push(force, ticks: int = 10**9):
    """A hand pushes the tool with ``force`` [N] for ``ticks``, and lets go when the arm stops."""

    def drill(k, arm, rig, loop):
        if k == INJECT:
            rig.plant.push(np.array(force, dtype=float))
        if k == INJECT + ticks or (k > INJECT and _state(loop) != "running"):
            rig.plant.push(np.zeros(3))

    return drill


def _state(loop) -> str:
    """The supervisor's state: the Python host's ClosedLoop, or the C++ host."""
    return loop.state if isinstance(loop, CppHost) else loop.supervisor.state


def _at(action):
    def drill(k, arm, rig, loop):
        if k == INJECT:
            return action(arm, rig, loop)

    return drill


class _NaN:
    """The loop's tick from the fault on: the controller's torque non-finite (as a failed
    controller would give), handed to the loop's own supervisor with the wrench it measured."""

    def __init__(self, loop) -> None:
        self.controller = loop.controller
        self.tick = _core.ControlTick(loop.supervisor)

    def step(self, q, qd, wrench_S, *target, **ages):
        impedance = isinstance(self.controller, telesar.ImpedanceController)
        self.controller.step_from_sensor(q, qd, wrench_S, *(target if impedance else ()))
        nan = np.full(len(q), np.nan)
        return self.tick.supervise(q, qd, nan, self.controller.last.F_ext_WT, **ages)


def _nan_controller(arm, rig, loop):
    loop.control_tick = _NaN(loop)


def _nan_reading(arm, rig, loop):
    """A corrupted decode from the fault on: q not finite."""
    read = arm.read

    def corrupted():
        r = read()
        return type(r)(r.t, np.full(7, np.nan), r.qd, r.wrench_S, r.tau, r.faults, 0, 0)

    arm.read = corrupted


FAULTS = {
    # name: (drill, toml edit, [safety] lines, modes)
    "non_finite_input": (_at(_nan_reading), None, "", "all"),
    "non_finite_torque": (_at(_nan_controller), None, "", "all"),
    "position_limit": (
        _push([0, 0, -20]),
        lambda t: _narrow(
            _narrow(t, "lower", [float(q) - 0.05 for q in Q_FIG4]),
            "upper",
            [float(q) + 0.05 for q in Q_FIG4],
        ),
        "",
        "all",
    ),
    "velocity_limit": (
        _push([0, 0, -20]),
        lambda t: re.sub(r"velocity_limit = [\d.]+", "velocity_limit = 0.1", t),
        "",
        "all",
    ),
    "force_transient": (
        _push([0, 0, -120], ticks=5),
        None,
        "force_transient = 40.0\nforce_quasi_static = 30.0\n",
        "all",
    ),
    "force_quasi_static": (
        _push([0, 0, -3]),
        None,
        "force_quasi_static = 2.0\nquasi_static_time = 0.05\n",
        "all",
    ),
    "feedback_stale": (_at(lambda arm, rig, loop: rig.kill("elbow")), None, "", "all"),
    "ft_stale": (_at(lambda arm, rig, loop: rig.kill_ft()), None, "", "all"),
    "heartbeat_lost": (
        _at(lambda arm, rig, loop: rig.network.drive("elbow").od[(0x1017, 0)].__setitem__(0, 0)),
        None,
        "",
        "all",
    ),
    "node_state": (_at(lambda arm, rig, loop: rig.nmt("wrist_roll", 0x80)), None, "", "all"),
    "emergency": (_at(lambda arm, rig, loop: rig.emergency("shoulder_roll")), None, "", "all"),
    "overrun": (_at(lambda arm, rig, loop: ["overrun"]), None, "", "all"),
    "stop_requested": (_at(lambda arm, rig, loop: ["stop_requested"]), None, "", "all"),
    "host_stall": (_at(lambda arm, rig, loop: rig.advance(0.3)), None, "", "all"),
    "rebooted": (_at(lambda arm, rig, loop: rig.reboot("elbow")), None, "", "all"),
}
EXPECTED = {"host_stall": "emergency", "rebooted": "node_state"}
# Faults injected into the Python host's objects (its reading, its controller, its loop's
# lateness): the C++ host has no such hook (its overrun comes from its own clock).
PYTHON_ONLY = {"non_finite_input", "non_finite_torque", "overrun"}


def _run(tmp_path, mode: str, fault: str, host: str):
    """`telesar hw MODE --sim` with the fault's drill: the tool path (ticks, 3) [m], the
    supervisor's state per tick and the rig at the end."""
    drill, edit, safety, _ = FAULTS[fault]
    config = _toml(tmp_path, edit, safety)
    argv = ["hw", mode, "--sim", "--config", config, "--duration", str(DURATION), "--host", host]
    if mode == "teleop":
        argv += ["--port", "0"]  # any free port: suites running side by side never collide
    path, states, seen = [], [], {}

    def record(k, arm, rig, loop):
        path.append(rig.plant.tool_position())
        states.append(_state(loop))
        seen["rig"] = rig
        return drill(k, arm, rig, loop)

    cli.run(build_parser().parse_args(argv), drill=record)
    return np.array(path), states, seen["rig"]


@pytest.mark.slow
@pytest.mark.parametrize("fault", list(FAULTS))
@pytest.mark.parametrize("mode", ["gravity", "impedance", "teleop"])
@pytest.mark.parametrize("host", ["cpp", "python"])
def test_every_stop_holds_the_arm(tmp_path, capsys, host, mode, fault):
    if host == "cpp" and fault in PYTHON_ONLY:
        pytest.skip("injected into the Python host's objects")
    path, states, rig = _run(tmp_path, mode, fault, host)
    out = capsys.readouterr().out
    expected = EXPECTED.get(fault, fault)
    assert re.search(rf"tick \d+ \([\d.]+ s\): {expected}", out), out
    stop = next(k for k, s in enumerate(states) if s != "running")
    speed = np.linalg.norm(np.diff(path, axis=0), axis=1) / 1e-3  # [m/s]
    v0 = float(speed[stop - 1])
    rest = next(k for k in range(stop, len(speed)) if speed[k] < REST_SPEED)
    held = np.linalg.norm(path[rest:] - path[rest], axis=1).max()
    travel = np.linalg.norm(path[rest] - path[stop])
    print(
        f"{host} {mode} {fault}: stop at tick {stop}, v0 {v0 * 1e3:.1f} mm/s, "
        f"travel {travel * 1e3:.2f} mm, held {held * 1e3:.2f} mm"
    )
    assert rest < len(path) - 300, "not at rest 0.3 s before the end"
    assert held <= HOLD
    assert travel <= v0 * 0.5 + HOLD  # no further than the stop time allows from that speed
    if v0 < REST_SPEED:
        assert np.linalg.norm(path[stop:] - path[stop], axis=1).max() <= HOLD
    assert rig.plant.brakes.all() and states[-1] == "disabled"
