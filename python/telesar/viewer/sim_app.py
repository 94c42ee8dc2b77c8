"""``telesar sim``: the slave arm under impedance control, live in MuJoCo's viewer.

The loop runs in C++ (:class:`telesar.sim.live.LiveRun`); this app shows its state once per
frame (:class:`~telesar.viewer.scene.ArmScene`, :func:`~telesar.viewer.window.open_view`) and
turns what the person does into commands for it:

- Ctrl + right drag on the hand: the viewer's spring force (``data.xfrc_applied`` of the
  display model) becomes the perturbation wrench on that body of the physics model, which the
  wrist F/T sensor measures: the paper's Fig. 4 hand pushing the arm;
- Ctrl + right drag on the green target marker: the impedance target follows it;
- keys (:data:`KEYS`): Bd and Kd up and down, the redundancy strategy, the observer, the
  target back home.

Drawn: the measured external force (orange arrow), where the target impedance (eq. 2) driven
by that force puts the tool (light-blue sphere), the target (yellow, with axes); the numbers
in the window's corner and on the terminal.
"""

from __future__ import annotations

import math
import queue
import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from telesar.sim.live import LiveRun, LiveState
from telesar.viewer.history import History
from telesar.viewer.scene import ArmScene
from telesar.viewer.window import View

FRAME_RATE = 60.0  # [Hz] frames shown (lockstep: simulated frames)
GAIN_STEP = 1.25  # factor of one key press on Bd or Kd
PRINT_EVERY = 0.5  # [s] between two terminal lines

# GLFW key codes MuJoCo's passive viewer leaves free -> (key, what it does).
KEYS = {
    265: ("Up", "Bd x1.25"),
    264: ("Down", "Bd /1.25"),
    262: ("Right", "Kd x1.25"),
    263: ("Left", "Kd /1.25"),
    61: ("=", "switch strategy"),
    45: ("-", "observer on/off"),
    268: ("Home", "target home"),
}
KEY_CODES = {name: code for code, (name, _) in KEYS.items()}


@dataclass(frozen=True)
class Pull:
    """A scripted Ctrl + right drag: on ``body`` from ``start`` to ``end`` [s], the grab point
    moved by ``delta_W`` (3,) [m] (world): the mouse's path, through the view's perturb."""

    body: str
    start: float
    end: float
    delta_W: np.ndarray


class SimApp:
    """One live run shown in ``view``; :meth:`frame` once per displayed frame.

    ``lockstep``: each frame advances the loop by exactly 1 / FRAME_RATE simulated seconds
    (the same run on any machine, for tests and recordings); otherwise the loop runs paced on
    its own and the frames sample it. ``echo``: where the terminal lines go (None: nowhere).
    """

    def __init__(
        self,
        scene: ArmScene,
        view: View,
        run: LiveRun,
        *,
        lockstep: bool = False,
        pulls: tuple[Pull, ...] = (),
        keys: tuple[tuple[float, str], ...] = (),
        echo: Callable[[str], None] | None = print,
    ) -> None:
        for pull in pulls:
            scene.check_pull(pull.body)
        self.scene, self.view, self.run, self.lockstep = scene, view, run, lockstep
        self.pulls, self.echo = pulls, echo
        self.keys = sorted(keys)  # (time [s], key name) scripted presses
        self.pressed: queue.SimpleQueue[int] = queue.SimpleQueue()  # from the viewer's thread
        self.state = run.state()
        self.home = run.X_WT0_start.copy()  # the first target: where Home brings it back
        self.posted_target = self.home.copy()
        self.posted_pull: tuple[int, np.ndarray] | None = None
        self.frames, self.message = 0, ""
        self.history = History()  # the figure's: deflection and theory, the last seconds
        self._printed = -math.inf
        scene.set_target(self.home)

    def on_key(self, keycode: int) -> None:
        """The view's key callback (any thread): queued for the next frame."""
        if keycode in KEYS:
            self.pressed.put(keycode)

    def frame(self) -> LiveState:
        """Shows the loop's state, then hands the person's input to the loop."""
        s = self.state = self.run.state()
        self.scene.set_state(s.q, s.qd)
        p0 = s.X_WT0[:3, 3]
        self.history.add(s.t, 1e3 * (s.X_WT[:3, 3] - p0), 1e3 * (s.p_theory - p0))
        self.view.show(
            F_ext_WT=s.F_ext_WT,
            p_WT=s.X_WT[:3, 3],
            p_theory=s.p_theory,
            X_WT0=s.X_WT0,
            texts=self.texts(s),
            figure=self.history.figure() if self.view.kind == "window" else None,
        )
        self.frames += 1
        self._script(s.t)
        command = self._keys(s) | self._mouse()
        try:
            if command:  # refused (e.g. a gain out of bounds): nothing posted, said in the corner
                self.run.post(**command)
        except ValueError as error:
            self.message = f"refused: {error}"
        if self.lockstep:
            self.state = self.run.advance(s.t + self.run.plant.dt + 1.0 / FRAME_RATE)
        self._print(s)
        return self.state

    def _script(self, t: float) -> None:
        """The scripted drags and key presses due at time t [s], as the mouse and keyboard."""
        for pull in self.pulls:
            with self.view.lock():
                if pull.start <= t < pull.end and not self.view.perturb.active:
                    self.scene.drag(self.view.perturb, pull.body, pull.delta_W)
                elif t >= pull.end and self.view.perturb.active:
                    self.view.perturb.active = 0
        while self.keys and self.keys[0][0] <= t:
            self.on_key(KEY_CODES[self.keys.pop(0)[1]])

    def _keys(self, s: LiveState) -> dict:
        """The command of the keys pressed since the last frame."""
        command: dict = {}
        gains = {k: v.copy() for k, v in s.gains.items()}
        while not self.pressed.empty():
            name, what = KEYS[self.pressed.get()]
            if what.startswith(("Bd", "Kd")):
                gain = what[:2]
                factor = GAIN_STEP if "x" in what else 1.0 / GAIN_STEP
                gains[gain] = gains[gain] * factor
                command["gains"] = {gain: gains[gain]} | command.get("gains", {})
            elif what == "switch strategy" and self.run.pd_joint < 0:
                self.message = "no PD joint on this arm: the strategy stays"
                continue
            elif what == "switch strategy":
                other = "pseudo_inverse" if s.strategy == "shoulder_yaw_pd" else "shoulder_yaw_pd"
                command["strategy"] = other
                # The PD joint takes over where it is (no jump).
                command["q_joint0"] = float(s.q[self.run.pd_joint])
            elif what == "observer on/off":
                command["observer"] = not command.get("observer", s.observer)
            else:
                self.scene.set_target(self.home)
            self.message = f"{name}: {what}"
        return command

    def _mouse(self) -> dict:
        """The command of the mouse: the pulled body's wrench, the dragged target."""
        command: dict = {}
        pull = self.scene.perturbation()
        if not _same(pull, self.posted_pull):
            command["perturbation"] = pull if pull is not None else (-1, None)
            self.posted_pull = pull
        target = self.scene.target()
        if np.abs(target - self.posted_target).max() > 1e-9:
            command["X_WT0"] = self.posted_target = target
        return command

    def texts(self, s: LiveState) -> list[tuple[str, str]]:
        """The rows in the window's corner."""
        g = s.gains
        e_mm = 1e3 * (s.X_WT[:3, 3] - s.X_WT0[:3, 3])
        theory_mm = 1e3 * (s.p_theory - s.X_WT0[:3, 3])
        rows = [
            ("t", f"{s.t:.2f} s"),
            (
                "Md Bd Kd",
                f"{g['Md'][0, 0]:.3g} kg  {g['Bd'][0, 0]:.3g} N s/m  {g['Kd'][0, 0]:.3g} N/m",
            ),  # fmt: skip
            ("strategy", s.strategy + ("  observer" if s.observer else "")),
            ("F_ext", f"{np.linalg.norm(s.F_ext_WT[:3]):.1f} N"),
            ("tool - target", f"{np.linalg.norm(e_mm):.1f} mm"),
            ("theory", f"{np.linalg.norm(theory_mm):.1f} mm"),
            ("keys", "  ".join(f"{k} {w}" for k, w in KEYS.values())),
        ]
        return rows + ([("last", self.message)] if self.message else [])

    def _print(self, s: LiveState) -> None:
        """A terminal line every PRINT_EVERY seconds (simulated in lockstep, else wall)."""
        now = s.t if self.lockstep else time.monotonic()
        if self.echo is None or now - self._printed < PRINT_EVERY:
            return
        self._printed = now
        e = 1e3 * (s.X_WT[:3, 3] - s.X_WT0[:3, 3])
        theory = 1e3 * (s.p_theory - s.X_WT0[:3, 3])
        self.echo(
            f"t {s.t:7.2f} s  tool-target [mm] {_vec(e)}  theory {_vec(theory)}  "
            f"F_ext [N] {_vec(s.F_ext_WT[:3])}  Bd {s.gains['Bd'][0, 0]:.3g}  "
            f"Kd {s.gains['Kd'][0, 0]:.3g}  {s.strategy}{' observer' if s.observer else ''}"
            + ("" if s.state == "running" else f"  {s.state.upper()}: {', '.join(s.latched)}")
        )


def _vec(v: np.ndarray) -> str:
    return "(" + ", ".join(f"{x:+7.2f}" for x in v) + ")"


def _same(a: tuple[int, np.ndarray] | None, b: tuple[int, np.ndarray] | None) -> bool:
    if a is None or b is None:
        return a is b
    return a[0] == b[0] and np.array_equal(a[1], b[1])
