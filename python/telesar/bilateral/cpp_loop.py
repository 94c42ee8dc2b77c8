"""The bilateral loop of :func:`telesar.bilateral.session.run` in C++ (``engine="cpp"``), the
GIL released: cpp/sim/bilateral_rollout.hpp.

The set-up is the Python session's (:class:`telesar.bilateral.session.Parts`): its plants,
each side's C++ controller, passivity ports, passive reference and wave side, the slave's
teleop tick and the network's channels are handed over and advanced in place. What does not
depend on the loop comes as tables: each plant's F/T noise (its generator's stream, one row per
reading: :class:`telesar.sim.rollout.Rollout`), the operator's plan and its accelerometer's
noise (the operator's generator, one (3,) row per sample, as
:meth:`telesar.bilateral.operator.SimulatedOperator.observe` draws it). The operator's state
after its first observation (tick 0, made by the Python set-up) is the C++ operator's start.

The environment's force on the tool is read from the slave's ``cfrc_ext`` of the tool's body
(filled by the slave's mj_forward, its F/T sensor needing it) where the Python loop sums
``mj_contactForce`` over the environment's pair: the same force while the tool's body touches
nothing else (the environment collides only through its pair with the tool's geom).
"""

from __future__ import annotations

import numpy as np

from telesar import _core
from telesar.bilateral.control import FRICTION_SPEED, Side
from telesar.bilateral.environment import TOOL_GEOM
from telesar.bilateral.operator import SimulatedOperator
from telesar.sim.rollout import Rollout, supports, without_profiling_timer

ROWS = ("xm", "xs", "fh", "fe", "xi")  # (n, 3) each
SWIVELS = ("operator", "estimated", "slave")  # (n,) each [rad]


def _side(side: Side) -> _core._BilateralSide:
    """The C++ loop's controller of ``side``: its controller (None where it renders), its
    settings, its TDPA ports and reference or its wave side."""
    g = side.gains
    settings = {
        "reflects": side.architecture == "force_reflecting",
        "force_scale": side.force_scale,
        "friction": side.friction,
        "friction_speed": FRICTION_SPEED,
        "twist_gain": np.asarray(side.twist_gain, dtype=float),
        "wrench_gain": float(side.wrench_gain),
        "wave_K": np.array([g["Kd"], g["Kd_rot"]]),
        "wave_B": np.array([g["Bd"], g["Bd_rot"]]),
    }
    tdpa, wave = side.tdpa, side.wave
    return _core._BilateralSide(
        side.model,
        side.sensor,
        None if side.renders else side.controller,
        settings,
        None if tdpa is None else tuple(tdpa.ports),
        None if tdpa is None else tdpa.follower,
        None if wave is None else wave.side,
    )


def _operator(op: SimulatedOperator, n: int) -> _core._SimulatedOperator:
    """The C++ operator from ``op`` after its first observation, for ``n`` periods: the plan,
    the accelerometer's noise drawn now from its generator (at most one sample a period)."""
    if op.tick != 0:
        raise ValueError(f"the operator must be at its first tick, got tick {op.tick}")
    samples = min(n, int(n * op.dt / op.period) + 2)
    noise = op._rng.normal(0.0, op.noise, (max(samples, 1), 3))
    settings = {
        "dt": op.dt, "period": op.period, "K": op.grasp.K, "B": op.grasp.B,
        "K_rot": op.grasp.K_rot, "B_rot": op.grasp.B_rot, "hand_weight": op.hand_weight,
        "gravity": op.gravity, "bias": op.bias, "X0": op.X0,
        "X_operator_world": op.X_operator_world,
    }  # fmt: skip
    state = {"tick": op.tick, "q": op.q, "X_site": list(op._X), "sampled_at": op._sampled_at,
             "reading": op.reading}  # fmt: skip
    plan = (np.asarray(a, dtype=float) for a in (op.plan.x, op.plan.v, op.plan.swivel))
    return _core._SimulatedOperator(op.geometry.core, op.site, settings, *plan, noise, state)


def run_loop(parts, n: int) -> tuple[dict, dict]:
    """The loop of ``parts`` (telesar.bilateral.session.Parts) for ``n`` periods in C++: the
    rows and the swivels as telesar.bilateral.session's Python loop gives them."""
    master, slave = parts.master, parts.slave
    for name, plant in (("master", master.plant), ("slave", slave)):
        if not supports(plant):
            raise ValueError(f"the C++ loop cannot drive the {name} plant: it needs one motor "
                             "per joint and the drives enabled")  # fmt: skip
    loops = Rollout(master.plant, max(n, 1)), Rollout(slave, max(n, 1))
    sides = [_side(side) for side in parts.sides]
    operator = _operator(master.operator, n)
    body = int(slave.model.geom(TOOL_GEOM).bodyid[0]) if parts.names else -1
    log = {k: np.zeros((n, 3)) for k in ROWS}
    swivel = {k: np.zeros(n) for k in SWIVELS}
    args = (loops[0]._loop, loops[1]._loop, *sides, *parts.ticks, operator, parts.tick,
            parts.geometry.core, parts.to_slave, parts.to_master,
            np.asarray(parts.X0, dtype=float), n, body, slave.data.cfrc_ext,
            log | swivel)  # fmt: skip
    with without_profiling_timer():
        # Both plants claimed for the run (their methods refused meanwhile).
        loops[0]._run("run_bilateral", loops[1]._run, "run_bilateral", _core._run_bilateral, *args)
    return log, swivel
