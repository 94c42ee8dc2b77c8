"""Reproducers of interpreter crashes, each run in a child process: now a clear error."""

from __future__ import annotations

import subprocess
import sys
import tempfile
import textwrap

import pytest

from telesar import _core

# A plant at the Fig. 4 pose, its controller and target, for the children.
SETUP = """
import threading, time
import mujoco, numpy as np
import telesar
from telesar import _core
from telesar.sim import MujocoArm, rollout
plant = MujocoArm("ideal")
q0 = telesar.keyframe("fig4")
plant.reset(q0)
ctrl = telesar.ImpedanceController(plant.arm, wrist_sensor=plant.wrist_sensor)
X0 = plant.arm.tool_pose(q0)

def error(f, *args, **kwargs):
    try:
        f(*args, **kwargs)
    except Exception as e:
        return f"{type(e).__name__}: {e}"
    return "no error"
"""


def run_child(code: str) -> list[str]:
    """The lines the child printed; asserts it exited normally (no signal, no abort). It runs
    in a folder of its own (MuJoCo writes its warnings to MUJOCO_LOG.TXT there)."""
    with tempfile.TemporaryDirectory() as folder:
        child = subprocess.run(
            [sys.executable, "-c", SETUP + textwrap.dedent(code)],
            capture_output=True,
            text=True,
            timeout=120,
            cwd=folder,
        )
    assert child.returncode == 0, child.stderr
    return child.stdout.splitlines()


def test_the_plant_refuses_other_use_while_the_cpp_loop_runs():
    lines = run_child("""
        loop = rollout.rollout(plant, 40_000)
        done = []
        thread = threading.Thread(target=lambda: done.append(loop.run_until(ctrl, X0, 40.0)))
        thread.start()
        while loop.running is None:
            time.sleep(1e-4)
        first = plant.snapshot()
        time.sleep(0.02)
        print(error(plant.read))
        print(error(plant.step, np.zeros(7)))
        print(error(lambda: plant.data))
        print(error(lambda: loop.time))
        print(error(loop.run_until, ctrl, X0, 50.0))
        print(error(rollout.rollout, plant, 10))
        second = plant.snapshot()
        print(loop.running, second.ticks > first.ticks, second.t > first.t)
        thread.join()
        print(done, round(plant.time, 9), plant.snapshot().ticks)
    """)
    in_use = "the plant is in use by the C++ loop (rollout run_until)"
    assert (
        lines[0] == f"RuntimeError: MujocoArm.read: {in_use}; read plant.snapshot() while it runs"
    )
    assert lines[1].startswith(f"RuntimeError: MujocoArm.step: {in_use}")
    assert lines[2].startswith(f"RuntimeError: MujocoArm.data: {in_use}")
    assert lines[3] == (
        "RuntimeError: time is not readable while the C++ loop runs run_until: "
        "read snapshot() meanwhile"
    )
    assert lines[4] == f"RuntimeError: Rollout.run_until: {in_use}; one run at a time"
    assert lines[5].startswith(f"RuntimeError: MujocoArm.draw_noise: {in_use}")
    assert lines[6] == "run_until True True"
    assert lines[7] == "[40000] 40.0 0"


def test_the_controller_and_the_hand_are_refused_to_python_while_the_loop_holds_them():
    # Runs of 100 s and ~60 s of simulated time (about a second of wall time each): the checks
    # in between take microseconds.
    lines = run_child("""
        from telesar.sim import PushingHand
        loop = rollout.rollout(plant, 100_000)
        thread = threading.Thread(target=loop.run_until, args=(ctrl, X0, 100.0))
        thread.start()
        while loop.running is None and thread.is_alive():
            time.sleep(1e-4)
        print(error(lambda: ctrl.set_impedance(Bd=5.0)))
        print(error(lambda: ctrl.last))
        thread.join()
        ctrl.set_impedance(Bd=5.0)  # the run returned: the controller is Python's again
        print(ctrl.Bd[0, 0])
        plant.reset(q0)  # time 0 again: push's timeout (90 s) is a time, not a duration
        hand = PushingHand([1.0, 0, 0], plant.tool_position())
        pushing = rollout.rollout(plant, 100_000)
        push = threading.Thread(target=pushing.push, args=(ctrl, X0, hand, 60.0, 90.0))
        push.start()
        while pushing.running is None and push.is_alive():
            time.sleep(1e-4)
        print(error(lambda: hand.phase))
        push.join()
        print(hand.phase)
    """)
    held = "in use by the C++ loop (rollout {}); wait for the run to return"
    assert lines[0].startswith(
        "RuntimeError: ImpedanceController.set_impedance: " + held.format("run_until")
    )
    assert lines[1].startswith(
        "RuntimeError: ImpedanceController.last: " + held.format("run_until")
    )
    assert lines[2] == "5.0"
    assert lines[3].startswith("RuntimeError: PushingHand.phase: " + held.format("push"))
    assert lines[4] == "released"


def test_two_rollouts_on_one_plant_take_turns():
    lines = run_child("""
        # A first run of 200 s of simulated time (~2 s of wall time): the checks take microseconds.
        a, b = rollout.rollout(plant, 200_000), rollout.rollout(plant, 200_000)
        thread = threading.Thread(target=a.run_until, args=(ctrl, X0, 200.0))
        thread.start()
        while a._loop.running is None:  # the C++ run itself under way, not only claimed
            time.sleep(1e-4)
        print(error(b.run_until, ctrl, X0, 200.0))
        hand = _core.PushingHand(np.array([1.0, 0, 0]), X0[:3, 3])
        print(error(b.push, ctrl, X0, hand, 0.1, 1.0))
        print(error(a._loop.run_until, a.control_tick(ctrl), X0, 300.0))  # it guards itself
        thread.join()
        print(b.run_until(ctrl, X0, 200.5), round(plant.time, 6))
    """)
    assert lines[0] == (
        "RuntimeError: Rollout.run_until: the plant is in use by the C++ loop (rollout run_until); "
        "one run at a time"
    )
    assert lines[1].startswith("RuntimeError: Rollout.push: the plant is in use")
    assert lines[2] == "RuntimeError: the C++ loop is already running run_until on this rollout"
    assert lines[3] == "500 200.5"


def test_python_threads_take_turns_on_the_plant():
    lines = run_child("""
        def stepper():
            for _ in range(2000):
                plant.step(np.zeros(7))

        thread = threading.Thread(target=stepper)
        thread.start()
        readings = 0
        while thread.is_alive():
            plant.read(), plant.tool_velocity(), plant.snapshot()
            readings += 1
        thread.join()
        print(round(plant.time, 9), readings > 0)
    """)
    assert lines == ["2.0 True"]


def test_the_raw_rollout_is_private_and_checks_every_argument():
    lines = run_child("""
        print(hasattr(_core, "MujocoRollout"))
        R = _core._MujocoRollout
        m, d, sensors = plant.model, plant.data, plant.sensors
        other = mujoco.MjData(mujoco.MjModel.from_xml_string("<mujoco><worldbody/></mujoco>"))
        noise = np.zeros((10, 6))
        brakes = plant.brake_rows(np.ones(plant.arm.dof, dtype=bool))
        for args in [
            (m._address, d, noise, 1, 0, 1, 0, 3, sensors, brakes),
            (m, d._address, noise, 1, 0, 1, 0, 3, sensors, brakes),
            (m, other, noise, 1, 0, 1, 0, 3, sensors, brakes),
            (m, d, [[0.0] * 6], 1, 0, 1, 0, 3, sensors, brakes),
            (m, d, np.zeros((10, 5)), 1, 0, 1, 0, 3, sensors, brakes),
            (m, d, np.zeros((10, 6), dtype=np.float32), 1, 0, 1, 0, 3, sensors, brakes),
            (m, d, noise, 0, 0, 1, 0, 3, sensors, brakes),
            (m, d, noise, 1, 99, 1, 0, 3, sensors, brakes),
            (m, d, noise, 1, 0, -1, 0, 3, sensors, brakes),
            (m, d, noise, 1, 0, 1, 0, 10_000, sensors, brakes),
            (m, d, noise, 1, 0, 1, 0, 3, None, brakes),
            (m, d, noise, 1, 0, 1, 0, 3, sensors, brakes[:3]),
        ]:
            print(error(R, *args))
    """)
    assert lines[0] == "False"
    assert lines[1] == "TypeError: model must be a mujoco.MjModel, got int"
    assert lines[2] == "TypeError: data must be a mujoco.MjData, got int"
    assert lines[3] == "ValueError: data must be an mjData of model"
    assert (
        lines[4] == lines[5] == ("ValueError: noise must be a numpy array of shape (ticks >= 1, 6)")
    )
    assert lines[6] == "TypeError: noise must be a float64 C-contiguous array, got dtype float32"
    assert lines[7] == "ValueError: substeps must be >= 1, got 0"
    assert lines[8].startswith("ValueError: tool_site must be in [0, nsite = ")
    assert lines[8].endswith("), got 99")
    assert lines[9].startswith("ValueError: hand_body must be in [0, nbody = ")
    assert lines[10].startswith("ValueError: force_adr and torque_adr must address 3 entries")
    assert lines[11].startswith("TypeError: __init__(): incompatible constructor arguments")
    assert lines[-1] == "ValueError: brakes must have 56 entries, got 24"


def test_every_core_class_refuses_use_before_init():
    lines = run_child("""
        def outcomes(obj, member):
            found = set()
            for n in range(16):  # until the right argument count: self is loaded first
                try:
                    args = [None] * n
                    member.__get__(obj) if isinstance(member, property) else member(obj, *args)
                    found.add("no error")
                except Exception as e:
                    found.add(f"{type(e).__name__}: {e}")
                if isinstance(member, property):
                    break
            refused = [o for o in found if "__init__ was not called" in o]
            return refused[0] if refused else sorted(found)

        skip = ("__init__", "__new__", "__setstate__", "_pybind11_conduit_v1_")
        classes = [c for c in vars(_core).values() if isinstance(c, type)]
        classes.append(telesar.ImpedanceController)  # a Python subclass
        for cls in classes:
            obj = cls.__new__(cls)
            for k in cls.__mro__:
                if k.__module__ != "telesar._core":
                    continue
                for name, member in vars(k).items():
                    static = isinstance(member, staticmethod) or "static" in type(member).__name__
                    used = callable(member) or isinstance(member, property)
                    if name not in skip and not static and used:
                        print(cls.__name__, name, outcomes(obj, member))
        print(error(lambda: telesar.ImpedanceController.__new__(telesar.ImpedanceController).last))
    """)
    classes = {name for name, c in vars(_core).items() if isinstance(c, type)}
    assert {line.split()[0] for line in lines[:-1]} == classes
    assert len(classes) >= 20 and len(lines) > 150
    for line in lines[:-1]:
        assert "TypeError: " in line and ".__init__ was not called" in line, line
    assert lines[-1] == (
        "TypeError: telesar._core.ImpedanceController.__init__ was not called (the object was "
        "made by __new__ alone): it holds no C++ object to use"
    )


@pytest.mark.parametrize(
    "disturb, where",
    [
        ("plant.data.qvel[2] = 1e11", "QVEL at DOF 2"),
        ("plant.push(np.array([0.0, 0.0, 1e14]))", "QACC at DOF"),
    ],
)
def test_the_python_and_cpp_plants_raise_the_same_divergence(disturb, where):
    lines = run_child(f"""
        loop = telesar.sim.ClosedLoop(plant, ctrl)
        for _ in range(20):
            loop.tick(X0)
        {disturb}
        print(error(loop.tick, X0))
        print(error(plant.read))
        plant.reset(q0)
        cpp = rollout.rollout(plant, 100)
        cpp.run_until(ctrl, X0, 0.02)
        {disturb}
        print(error(cpp.run_until, ctrl, X0, 0.05))
        print(error(plant.step, np.zeros(7)))
        print(error(cpp.run_until, ctrl, X0, 0.05))
    """)
    diverged = (
        f"the simulation diverged at t = 0.020000 s: MuJoCo warning: Nan, Inf or huge value "
        f"in {where}"
    )
    assert lines[0].startswith(f"RuntimeError: {diverged}")
    assert lines[0].endswith(". The simulation is unstable.")
    assert lines[2] == lines[0]
    assert lines[1] == f"RuntimeError: MujocoArm.read: {lines[0][14:]}; reset() the plant"
    assert lines[3] == f"RuntimeError: MujocoArm.step: {lines[0][14:]}; reset() the plant"
    assert lines[4] == f"RuntimeError: Rollout.run_until: {lines[0][14:]}; reset() the plant"


def test_control_rate_must_be_a_finite_positive_number():
    lines = run_child("""
        for rate in (0, 0.0, -1000.0, float("nan"), float("inf"), "1000"):
            print(error(MujocoArm, control_rate=rate))
        print(MujocoArm(control_rate=np.int64(500)).substeps)
    """)
    assert lines[:5] == [
        f"ValueError: control_rate must be a finite number > 0 [Hz], got {rate}"
        for rate in ("0", "0.0", "-1000.0", "nan", "inf")
    ]
    assert lines[5] == "TypeError: control_rate must be a number [Hz], got str"
    assert lines[6] == "4"
