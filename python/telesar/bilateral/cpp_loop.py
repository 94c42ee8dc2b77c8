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

import telesar._core as _core
from telesar.bilateral.operator import SimulatedOperator
from telesar.sim.rollout import Rollout, supports, without_profiling_timer

ROWS = ("xm", "xs", "fh", "fe", "xi")  # (n, 3) each
SWIVELS = ("operator", "estimated", "slave")  # (n,) each [rad]


def _operator(op: SimulatedOperator, n: int) -> _core.SimulatedOperator:
    """The C++ loop's copy of ``op`` after its first observation, for ``n`` periods: the rest of
    its accelerometer's noise stream drawn now (at most one sample a period)."""
    if op.tick != 0:
        raise ValueError(f"the operator must be at its first tick, got tick {op.tick}")
    samples = min(n, int(n * op.dt / op.period) + 2)
    return op.core.with_noise(op._rng.normal(0.0, op.noise, (max(samples, 1), 3)))


def run_loop(parts, n: int) -> tuple[dict, dict]:
    """The loop of ``parts`` (telesar.bilateral.session.Parts) for ``n`` periods in C++: the
    rows and the swivels as telesar.bilateral.session's Python loop gives them."""
    master, slave = parts.master, parts.slave
    for name, plant in (("master", master.plant), ("slave", slave)):
        if not supports(plant):
            raise ValueError(f"the C++ loop cannot drive the {name} plant: it needs one motor "
                             "per joint and the drives enabled")  # fmt: skip
    loops = Rollout(master.plant, max(n, 1)), Rollout(slave, max(n, 1))
    sides = [side.core for side in parts.sides]
    operator = _operator(master.operator, n)
    body = parts.tool_body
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
