"""The live closed loop: impedance control of the MuJoCo arm in a C++ thread, steered while it
runs (``telesar sim``, the viewer, scripted tests).

:class:`LiveRun` runs the controller on the plant (:mod:`telesar.sim.rollout`'s C++ loop, the
GIL released) until :meth:`LiveRun.stop`. Commands go through the real-time host's validated
mailbox, applied at the next tick: the target, the gains, the redundancy strategy, the
disturbance observer, a perturbation wrench on a body (the viewer's mouse), the pace and a time
gate. Paced (``pace`` simulated seconds per wall second) for a person to watch, or gated
(``pace=0`` and :meth:`LiveRun.advance`) for a run that gives the same answer on any machine.

The F/T noise of a live run comes from a table drawn from the plant's seeded generator
(``noise_seconds`` of it), read cyclically.
"""

from __future__ import annotations

import math
import threading
import time
from dataclasses import dataclass

import numpy as np

import telesar._core as _core
from telesar.control import OBSERVER_GAIN, STRATEGIES, ImpedanceController
from telesar.sim.plant import MujocoArm
from telesar.sim.rollout import Rollout

_STRATEGY_OF = {int(r): name for name, r in STRATEGIES.items()}


@dataclass(frozen=True)
class LiveState:
    """The live run after its last tick (a copy).

    ``t`` [s] the time of the tick's reading; ``ticks`` run; ``waiting`` at the gate; ``serial``
    the last command applied; ``q``, ``qd``, ``tau`` (dof,) [rad, rad/s, N m] the true joints and
    the torque sent; ``X_WT``, ``X_WT0`` (4, 4) the tool's true pose and the target;
    ``F_ext_WT`` (6,) [N; N m] the measured external wrench (world, about the tool);
    ``error_WT`` (6,) [m; rad] the controller's pose error; ``p_theory`` (3,) [m] where the
    target impedance (eq. 2) driven by the measured force puts the tool; ``gains`` {Md, Bd, Kd,
    Md_rot, Bd_rot, Kd_rot: (3, 3)} in force; ``strategy``; ``observer`` on; ``saturated`` bits
    of the joints at their torque limit; ``gains_refused`` by the controller (0 when validated);
    ``state`` ("running", "controlled_stop", "disabled"), ``active`` and ``latched`` (fault
    names) of the safety supervisor every tick passes.
    """

    t: float
    ticks: int
    waiting: bool
    serial: int
    q: np.ndarray
    qd: np.ndarray
    tau: np.ndarray
    X_WT: np.ndarray
    X_WT0: np.ndarray
    F_ext_WT: np.ndarray
    error_WT: np.ndarray
    p_theory: np.ndarray
    gains: dict
    strategy: str
    observer: bool
    saturated: int
    gains_refused: int
    state: str
    active: list[str]
    latched: list[str]


class LiveRun:
    """``controller`` on ``plant`` in a C++ thread from :meth:`start` until :meth:`stop`.

    Args:
        X_WT0: (4, 4) the first target; default the tool's pose now.
        pace: simulated seconds per wall second (1: real time; 0: as fast as possible).
        until: [s] the first gate (the loop ticks while t < until, then waits); inf: none.
        observer_gain: [1/s] the momentum observer's bandwidth (0: off).
        ring_seconds: [s] of records kept between two :meth:`pop_records` (older ones dropped,
            counted).
        noise_seconds: [s] of F/T noise drawn beforehand, read cyclically.
        supervisor: the :class:`telesar.SafetySupervisor` every tick passes (default: the
            core's limits for the arm); its state, active and latched faults are in each record.

    While it runs the plant and the controller are the loop's (their methods raise
    RuntimeError); :meth:`state` and ``plant.snapshot()`` read it from any thread.
    """

    def __init__(
        self,
        plant: MujocoArm,
        controller: ImpedanceController,
        X_WT0: np.ndarray | None = None,
        *,
        pace: float = 1.0,
        until: float = math.inf,
        observer_gain: float = 0.0,
        ring_seconds: float = 60.0,
        noise_seconds: float = 60.0,
        supervisor: _core.SafetySupervisor | None = None,
    ) -> None:
        if not isinstance(controller, ImpedanceController):
            raise TypeError("controller must be a telesar.ImpedanceController")
        if not controller.has_wrist_sensor:
            controller.set_wrist_sensor(plant.wrist_sensor)
        for name, value in (("ring_seconds", ring_seconds), ("noise_seconds", noise_seconds)):
            if not (math.isfinite(value) and value * plant.dt**-1 >= 2):
                raise ValueError(f"{name} must be finite and at least two control periods [s]")
        self.plant, self.controller = plant, controller
        self.pd_joint = controller.joint  # the PD joint's index (read here: the run holds it)
        self._loop = Rollout(plant, max(2, round(noise_seconds / plant.dt)), supervisor)
        self.supervisor = self._loop.supervisor  # every tick passes it (default: the core's limits)
        self._tick = self._loop.control_tick(controller)
        X_WT0 = plant.snapshot().X_WT if X_WT0 is None else X_WT0
        self.X_WT0_start = np.array(X_WT0, dtype=float)  # (4, 4) the first target
        self._channel = _core._LiveChannel(
            controller, X_WT0, plant.model.nbody, max(2, round(ring_seconds / plant.dt))
        )
        self._thread: threading.Thread | None = None
        self._error: BaseException | None = None
        self.ticks = 0
        self.post(pace=pace, until=until, observer=observer_gain > 0, observer_gain=observer_gain)

    def start(self) -> LiveRun:
        """Starts the loop's thread (once); returns self."""
        if self._thread is not None:
            raise RuntimeError("LiveRun.start: already started")
        self._thread = threading.Thread(target=self._run, name="telesar-live", daemon=True)
        self._thread.start()
        return self

    def _run(self) -> None:
        try:
            self.ticks = self._loop._run(
                "live", _core._run_live, self._loop._loop, self._tick, self._channel,
                held=(self.controller,),
            )  # fmt: skip
        except BaseException as error:  # kept for the caller's thread: state(), stop()
            self._error = error

    def post(
        self,
        *,
        X_WT0: np.ndarray | None = None,
        V_WT0: np.ndarray | None = None,
        q_joint0: float | None = None,
        gains: dict | None = None,
        strategy: str | None = None,
        observer: bool | None = None,
        observer_gain: float | None = None,
        perturbation: tuple[int, np.ndarray] | None = None,
        pace: float | None = None,
        until: float | None = None,
        resync_theory: bool = False,
    ) -> int:
        """Posts to the loop (applied at its next tick; what is not given stays): the target
        pose X_WT0 (4, 4), twist V_WT0 (6,) [m/s; rad/s], PD-joint target q_joint0 [rad];
        ``gains`` {Md, Bd, Kd, Md_rot, Bd_rot, Kd_rot: scalar or (3, 3)} (the controller's
        validation); ``strategy`` (a key of telesar.control.STRATEGIES); ``observer`` on/off
        (``observer_gain`` [1/s], default OBSERVER_GAIN; the plant's sensor delay);
        ``perturbation`` (body id, (6,) wrench [N; N m] world at the body's COM) or
        (-1, None) for none; ``pace``; ``until`` [s] the next gate; ``resync_theory``
        restarts the theory from the measured state. Returns the command's serial.
        ValueError / TypeError: nothing posted."""
        self._raise_if_failed()
        redundancy = None
        if strategy is not None:
            if strategy not in STRATEGIES:
                raise ValueError(f"unknown strategy '{strategy}'; choose one of {list(STRATEGIES)}")
            redundancy = STRATEGIES[strategy]
        gain = None
        if observer is not None:
            chosen = OBSERVER_GAIN if observer_gain is None else observer_gain
            gain = chosen if observer else 0.0
        body, wrench = (None, None) if perturbation is None else perturbation
        return self._channel.post(
            X_WT0=X_WT0,
            V_WT0=V_WT0,
            q_joint0=q_joint0,
            gains=gains or {},
            redundancy=redundancy,
            observer_gain=gain,
            observer_delay=self.plant.profile.delay_ticks if observer else None,
            perturb_body=body,
            perturb_wrench=wrench,
            pace=pace,
            until=until,
            resync_theory=resync_theory,
        )

    def state(self) -> LiveState:
        """The state after the last tick (RuntimeError, with the loop's error as its cause, if
        the loop died)."""
        self._raise_if_failed()
        d = self._channel.state()
        d["strategy"] = _STRATEGY_OF[int(d.pop("redundancy"))]
        return LiveState(**d)

    def pop_records(self) -> dict[str, np.ndarray]:
        """Every tick's record since the last call, as columns: t [s], serial, p_WT, p_WT0,
        p_theory (n, 3) [m], v_WT (n, 3) [m/s], F_ext_WT (n, 6) [N; N m], Md, Bd, Kd (n, 3) the
        gains' diagonals, q, qd, tau (n, dof) [rad, rad/s, N m], redundancy, observer,
        saturated, the supervisor's state (0 running, 1 controlled stop, 2 disabled), active
        and latched (telesar.FAULTS bits); and 'dropped'."""
        return self._channel.pop_records()

    def wait(self, serial: int, timeout: float = 30.0) -> LiveState:
        """Waits (at most ``timeout`` wall seconds: TimeoutError) until the loop has applied
        command ``serial`` and stands at its gate; returns the state then."""
        deadline = time.monotonic() + timeout
        while True:
            state = self.state()
            if state.serial >= serial and state.waiting:
                return state
            if self._thread is not None and not self._thread.is_alive():
                raise RuntimeError("LiveRun.wait: the loop has stopped")
            if time.monotonic() > deadline:
                raise TimeoutError(f"LiveRun.wait: command {serial} not at its gate in {timeout} s")
            time.sleep(2e-4)

    def advance(self, until: float, timeout: float = 30.0, **command) -> LiveState:
        """Lockstep: posts ``command`` (see :meth:`post`) with the gate at ``until`` [s] and
        waits until the loop stands there; returns the state."""
        return self.wait(self.post(until=until, **command), timeout)

    def stop(self, timeout: float = 30.0) -> int:
        """Stops the loop and joins its thread; returns the ticks run. Re-raises the loop's
        error if it died."""
        if self._thread is not None:
            self._channel.post(stop=True)
            self._thread.join(timeout)
            if self._thread.is_alive():
                raise TimeoutError(f"LiveRun.stop: the loop did not stop in {timeout} s")
        self._raise_if_failed()
        return self.ticks

    def _raise_if_failed(self) -> None:
        if self._error is not None:
            raise RuntimeError(f"the live loop stopped: {self._error}") from self._error

    def __enter__(self) -> LiveRun:
        return self.start() if self._thread is None else self

    def __exit__(self, *exc: object) -> None:
        self.stop()
