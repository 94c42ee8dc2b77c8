"""Per-call cost of the core against MuJoCo, both called from Python, in one run.

    python benchmarks/bench_core.py [--model PATH] [--repeat N]

MuJoCo needs its pipeline stages before each query (kinematics, com
positions, com velocities, composite inertias); the core's calls do their own
forward kinematics. Both sides pay the same Python call overhead per function.
The last row sets a whole controller tick beside one mj_forward of the arm.
"""

from __future__ import annotations

import argparse
import timeit

import mujoco
import numpy as np

import telesar


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--model", default=str(telesar.ARM_XML))
    parser.add_argument("--repeat", type=int, default=20000)
    args = parser.parse_args()
    m = mujoco.MjModel.from_xml_path(args.model)
    d = mujoco.MjData(m)
    arm = telesar.ArmModel.from_mujoco(m)
    rng = np.random.default_rng(0)
    q, qd, qdd = rng.uniform(-0.5, 0.5, (3, m.nv))
    f_ext = np.zeros(6)
    d.qpos[:], d.qvel[:], d.qacc[:] = q, qd, qdd
    site = m.site("tool").id
    jacp, jacr, rne, M = (
        np.zeros((3, m.nv)),
        np.zeros((3, m.nv)),
        np.zeros(m.nv),
        np.zeros((m.nv, m.nv)),
    )
    try:
        mujoco.mj_fullM(m, d, M)
        full_m = lambda: mujoco.mj_fullM(m, d, M)  # noqa: E731
    except TypeError:
        full_m = lambda: mujoco.mj_fullM(m, M, d.qM)  # noqa: E731

    def mj_id():
        mujoco.mj_kinematics(m, d)
        mujoco.mj_comPos(m, d)
        mujoco.mj_comVel(m, d)
        mujoco.mj_rne(m, d, 1, rne)

    def mj_jac():
        mujoco.mj_kinematics(m, d)
        mujoco.mj_jacSite(m, d, jacp, jacr, site)

    def mj_mass():
        mujoco.mj_kinematics(m, d)
        mujoco.mj_comPos(m, d)
        mujoco.mj_crb(m, d)
        full_m()

    controller = telesar.ImpedanceController(arm)
    controller.set_disturbance_observer(telesar.control.OBSERVER_GAIN, 1e-3)
    X0 = arm.tool_pose(q)

    cases = [
        # One whole control tick (FK, J, Jdot qd, damped 6x6 solve, RNEA, observer) against
        # MuJoCo's forward dynamics of the same arm: the work a simulator does per step.
        (
            "impedance tick",
            lambda: controller.step(q, qd, f_ext, X0),
            lambda: mujoco.mj_forward(m, d),
        ),
        ("inverse dynamics", lambda: arm.inverse_dynamics(q, qd, qdd, f_ext), mj_id),
        ("tool Jacobian", lambda: arm.jacobian(q), mj_jac),
        ("mass matrix", lambda: arm.mass_matrix(q), mj_mass),
    ]
    print(f"{args.model}: {m.nv} dof, {args.repeat} calls each, best of 5 [us/call]")
    print(f"{'quantity':<18}{'telesar':>10}{'mujoco':>10}{'ratio':>8}")
    for name, ours, theirs in cases:
        t_ours = min(timeit.repeat(ours, number=args.repeat, repeat=5)) / args.repeat * 1e6
        t_mj = min(timeit.repeat(theirs, number=args.repeat, repeat=5)) / args.repeat * 1e6
        print(f"{name:<18}{t_ours:>10.2f}{t_mj:>10.2f}{t_ours / t_mj:>8.2f}")


if __name__ == "__main__":
    main()
