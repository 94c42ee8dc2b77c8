"""The Fig. 5 closed loop run in C++ (:class:`Rollout`), the GIL released.

MuJoCo is reached by its C functions, whose addresses come from the mujoco wheel's own
library through ctypes, and by views into the plant's ``mjData``: the extension needs no
MuJoCo headers and works with whatever mujoco version is installed. The C++ loop does what
:class:`telesar.sim.ClosedLoop` does with a :class:`telesar.sim.MujocoArm`, through the
plant's own sensor model (encoders, velocity filter, delay) and with the F/T noise drawn
beforehand from the plant's generator, one row per tick, in the order the Python loop draws it.

While a run goes on the plant is the loop's: the plant's methods (and a second run) raise
RuntimeError naming the run, and :meth:`Rollout.snapshot` (or ``plant.snapshot()``) gives the
state the loop publishes at every tick, from any thread (e.g. a live viewer).
"""

from __future__ import annotations

import contextlib
import ctypes
import functools
import time
from collections.abc import Callable
from pathlib import Path
from typing import TypeVar

import mujoco
import numpy as np

import telesar._core as _core
from telesar.in_use import held as hold
from telesar.sim.guard import Snapshot
from telesar.sim.plant import MujocoArm

T = TypeVar("T")


@functools.cache
def _library() -> ctypes.CDLL:
    """The MuJoCo library the mujoco package loaded."""
    folder = Path(mujoco.__file__).parent
    candidates = sorted(folder.glob("libmujoco.so*")) + sorted(folder.glob("libmujoco*.dylib"))
    candidates += sorted(folder.glob("mujoco*.dll"))
    if not candidates:
        raise RuntimeError(f"no MuJoCo library found beside the mujoco package in {folder}")
    return ctypes.CDLL(str(candidates[0]))


@contextlib.contextmanager
def without_profiling_timer():
    """MuJoCo's profiling timer (``mjcb_time``, which the mujoco bindings set) off meanwhile.

    It only fills ``mjData.timer`` (about 20 clock reads per step, 7 % of the C++ loop's
    time); no number of the simulation depends on it. Restored afterwards."""
    try:
        timer = ctypes.c_void_p.in_dll(_library(), "mjcb_time")
    except ValueError:  # a MuJoCo without the symbol: nothing to switch off
        yield
        return
    saved, timer.value = timer.value, None
    try:
        yield
    finally:
        timer.value = saved


@functools.cache
def mujoco_functions() -> dict[str, int]:
    """Addresses of mj_step, mj_forward and mj_jacSite in the loaded MuJoCo library."""
    lib = _library()
    return {
        name: ctypes.cast(getattr(lib, symbol), ctypes.c_void_p).value
        for name, symbol in (
            ("forward", "mj_forward"),
            ("jac_site", "mj_jacSite"),
            ("forward_skip", "mj_forwardSkip"),
            ("euler", "mj_Euler"),
            ("implicit", "mj_implicit"),
            ("runge_kutta", "mj_RungeKutta"),
        )
    }


def _functions_for(m: mujoco.MjModel) -> dict:
    """The function table of the C++ loop on ``m`` (which reads it itself): ``integrate`` the
    model's one-call integrator, or None for RK4 (then ``runge_kutta``)."""
    table = dict(mujoco_functions())
    table["integrate"] = {
        int(mujoco.mjtIntegrator.mjINT_EULER): table["euler"],
        int(mujoco.mjtIntegrator.mjINT_IMPLICIT): table["implicit"],
        int(mujoco.mjtIntegrator.mjINT_IMPLICITFAST): table["implicit"],
    }.get(int(m.opt.integrator))
    table["stage_vel"] = int(mujoco.mjtStage.mjSTAGE_VEL)
    return table


def supports(plant: MujocoArm) -> bool:
    """True if the C++ loop can drive ``plant``: one motor per joint, drives enabled."""
    return plant.model.nu == plant.model.nv == plant.arm.dof and plant.enabled


class Rollout:
    """The C++ loop on ``plant``'s model and data, which it advances in place, for at most
    ``max_ticks`` control ticks (their F/T noise drawn now from the plant's generator).

    One run at a time on a plant; while it runs, the plant's methods raise RuntimeError and
    :meth:`snapshot` reads the state from any thread. A diverged simulation raises
    RuntimeError, as :meth:`MujocoArm.step` does, and the plant refuses to go on until reset.
    """

    def __init__(
        self, plant: MujocoArm, max_ticks: int, supervisor: _core.SafetySupervisor | None = None
    ) -> None:
        if not supports(plant):
            raise ValueError("the C++ loop needs one motor per joint and the drives enabled")
        if max_ticks < 1:
            raise ValueError(f"max_ticks must be >= 1, got {max_ticks}")
        self.plant = plant
        self.running: str | None = None  # the run under way: "run_until", "push" or "teleop"
        # Every tick passes the supervisor: the given one, else the core's limits for the arm.
        self.supervisor = supervisor or _core.SafetySupervisor(plant.arm, plant.dt)
        self._tick: tuple[object, _core.ControlTick] | None = None  # (its controller, the tick)
        noise = np.ascontiguousarray(plant.draw_noise(max_ticks))
        self._loop = _core._MujocoRollout(
            plant.model,
            plant.data,
            noise,
            plant.substeps,
            plant._tool,
            plant._hand,
            plant._force.start,
            plant._torque.start,
            plant.sensors,
            np.ascontiguousarray(plant.brake_rows(np.ones(plant.arm.dof, dtype=bool))),
        )

    @classmethod
    def for_loop(cls, loop, max_ticks: int) -> Rollout:
        """The C++ loop on ``loop``'s plant (a :class:`telesar.sim.ClosedLoop` on a MujocoArm)
        running ``loop``'s own ControlTick: its supervisor, its counters."""
        made = cls(loop.plant, max_ticks, loop.supervisor)
        made._tick = (loop.controller, loop.control_tick)
        return made

    def control_tick(self, controller) -> _core.ControlTick:
        """The ControlTick of ``controller`` with this rollout's supervisor (a new one for another
        controller)."""
        if self._tick is None or self._tick[0] is not controller:
            self._tick = (controller, _core.ControlTick(controller, self.supervisor))
        return self._tick[1]

    @property
    def time(self) -> float:
        """[s] the plant's time (RuntimeError while a run goes on: see :meth:`snapshot`)."""
        return self._loop.time

    @property
    def noise_used(self) -> int:
        """Ticks run, one row of the noise table each (RuntimeError while a run goes on)."""
        return self._loop.noise_used

    def snapshot(self) -> Snapshot:
        """The true state at the last tick's read (before it: at construction), copied."""
        return Snapshot(**self._loop.snapshot())

    def run_until(
        self, controller: _core.ImpedanceController, X_WT0: np.ndarray, t_end: float
    ) -> int:
        """Ticks towards the target pose X_WT0 (4, 4) until the time reaches t_end [s] (within
        half a period). Returns the ticks run."""
        tick = self.control_tick(controller)
        return self._run("run_until", self._loop.run_until, tick, X_WT0, t_end, held=(controller,))

    def push(
        self,
        controller: _core.ImpedanceController,
        X_WT0: np.ndarray,
        hand: _core.PushingHand,
        record: float,
        timeout: float,
    ) -> dict:
        """The push of ``hand`` against the target pose X_WT0 (4, 4) until ``record`` [s] after
        its release (or time > ``timeout`` [s]): {t, p_tool, v0, ticks, saturated_ticks,
        timed_out}."""
        tick = self.control_tick(controller)
        args = (tick, X_WT0, hand, record, timeout)
        return self._run("push", self._loop.push, *args, held=(controller, hand))

    @property
    def braked(self) -> bool:
        """The supervisor braked the arm in a run (RuntimeError while a run goes on)."""
        return self._loop.braked

    def _run(self, what: str, run: Callable[..., T], *args: object, held: tuple = ()) -> T:
        """run(*args) with the plant claimed for it (RuntimeError if it is in use), and the
        ``held`` objects (the controller, the hand) refused to Python meanwhile."""
        plant = self.plant
        with plant._lock:  # waits for a plant method of another thread to return
            if plant._loop is not None:
                raise RuntimeError(
                    f"Rollout.{what}: the plant is in use by the C++ loop (rollout "
                    f"{plant._loop.running}); one run at a time"
                )
            if plant._diverged is not None:
                raise RuntimeError(f"Rollout.{what}: {plant._diverged}; reset() the plant")
            if not plant.enabled:
                raise RuntimeError(f"Rollout.{what}: the plant is braked; enable() it first")
            plant._loop, self.running = self, what
            self._loop.time = float(plant._data.time)  # if Python or another run advanced it
            self._loop.pace = plant.pace
        try:
            with hold(what, held):
                return run(*args)
        except RuntimeError as error:
            if str(error).startswith("the simulation diverged"):
                plant._diverged = str(error)
            raise
        finally:
            with plant._lock:
                plant._loop, self.running = None, None
                if self._loop.braked:  # the supervisor's brakes grip (engaged in C++)
                    plant.enabled = False


def rollout(
    plant: MujocoArm, max_ticks: int, supervisor: _core.SafetySupervisor | None = None
) -> Rollout:
    """The C++ loop on ``plant`` for at most ``max_ticks`` ticks (see :class:`Rollout`)."""
    return Rollout(plant, max_ticks, supervisor)


def teleop(
    plant: MujocoArm,
    controller: _core.ImpedanceController,
    tick: _core.TeleopTick,
    slave: _core.SwivelGeometry,
    end: float,
    q0: np.ndarray,
    X_M: np.ndarray,
    f_S: np.ndarray,
    closed=None,
) -> tuple[dict[str, np.ndarray], dict]:
    """The teleoperation loop in C++ on ``plant`` while its time is < ``end`` [s].

    ``X_M`` (ticks, 4, 4): the master's pose at every tick (slave world); ``f_S``
    (samples, 3) [m/s^2]: the elbow accelerometer's readings in the order the tick reads
    them; ``q0`` (dof,) [rad]: the joints the mapping starts from. Returns the rows (t,
    target, slave, slave_R (ticks, 3, 3), estimated_swivel, slave_swivel, yaw_target, tau,
    q; one per tick run) and {"ticks", "samples_used", "saturated_ticks", "wall_time"}, the
    wall time [s] being that of the ticks alone (the set-up excluded, as for the push).
    ``closed``: the :class:`telesar.sim.ClosedLoop` whose ControlTick runs (default: one with
    the core's limits)."""
    n, dof = len(X_M), plant.arm.dof
    ticks = max(n, 1)
    loop = Rollout(plant, ticks) if closed is None else Rollout.for_loop(closed, ticks)
    site_xmat = plant.data.site_xmat
    shapes = {
        "t": (n,),
        "target": (n, 3),
        "slave": (n, 3),
        "slave_R": (n, 3, 3),
        "estimated_swivel": (n,),
        "slave_swivel": (n,),
        "yaw_target": (n,),
        "tau": (n, dof),
        "q": (n, dof),
    }
    out = {k: np.empty(s) for k, s in shapes.items()}
    args = (
        np.asarray(q0, dtype=float),
        np.ascontiguousarray(X_M, dtype=float),
        np.ascontiguousarray(f_S, dtype=float).reshape(-1, 3),
    )
    with without_profiling_timer():
        start = time.perf_counter()
        result = loop._run(
            "teleop",
            _core.run_teleop,
            loop._loop,
            loop.control_tick(controller),
            tick,
            slave,
            site_xmat,
            end,
            *args,
            out,
            held=(controller,),
        )
        result["wall_time"] = time.perf_counter() - start
    return {k: v[: result["ticks"]] for k, v in out.items()}, result
