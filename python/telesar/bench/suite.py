"""The benchmark suite behind ``telesar bench``: the C++ tick, the Python step, the ticks a
user would compose from MuJoCo or Pinocchio, and the closed-loop simulation, in one run."""

from __future__ import annotations

import os
import platform
import subprocess
import tempfile
import time
import timeit
from collections.abc import Callable
from pathlib import Path

import mujoco
import numpy as np

import telesar.bench.native as native
from telesar.bench.references import MujocoTick, PinocchioTick
from telesar.control import ImpedanceController
from telesar.data import keyframe
from telesar.model import load_arm
from telesar.optional import require

# Targets of the performance issue [ns, ratios ours/theirs, x real time].
TARGETS = {
    "tick_cpp_ns_median": ("<=", 1000.0),
    "tick_cpp_ns_p999": ("<=", 3000.0),
    "allocations_per_tick": ("==", 0.0),
    "ratio_vs_pinocchio_cpp": ("<=", 1.0),
    "step_python_ns_median": ("<=", 2000.0),
    "ratio_vs_pinocchio_python": ("<=", 0.1),
    "ratio_vs_mujoco_python": ("<=", 0.2),
    "sim_real_time_factor": (">=", 100.0),
    "sim_real_time_factor_fig7": (">=", 100.0),
    "sim_real_time_factor_elbow": (">=", 100.0),
}
STATES = 64  # states cycled through by the Python timings
SPREAD = 0.3  # [rad] states within this of the Fig. 4 posture (the paper's workspace)


def machine() -> dict:
    """CPU model, cores and the versions that the figures depend on."""
    fields: dict[str, str] = {}
    try:  # the first processor's entries (Linux)
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            key, _, value = line.partition(":")
            fields.setdefault(key.strip(), value.strip())
    except OSError:
        pass
    cpu = fields.get("model name") or platform.processor() or "unknown"
    mhz = float(fields["cpu MHz"]) if "cpu MHz" in fields else None
    info = {
        "cpu": cpu,
        "cpu_mhz": mhz,
        "cores": os.cpu_count(),
        "platform": platform.platform(),
        "python": platform.python_version(),
        "numpy": np.__version__,
        "mujoco": mujoco.__version__,
    }
    try:
        import pinocchio

        info["pinocchio"] = pinocchio.__version__
    except ImportError:
        info["pinocchio"] = None
    return info


def states(arm, seed: int = 0) -> list[tuple]:
    """(q, qd, F_ext_WT, X_WT0) near the Fig. 4 posture: seeded, away from singularities."""
    rng = np.random.default_rng(seed)
    q0 = keyframe("fig4")
    X_WT0 = arm.tool_pose(q0)
    out = []
    for _ in range(STATES):
        q = np.clip(q0 + rng.uniform(-SPREAD, SPREAD, arm.dof), arm.lower_limits, arm.upper_limits)
        force = np.concatenate([rng.uniform(-20, 20, 3), rng.uniform(-2, 2, 3)])
        out.append((q, rng.uniform(-1, 1, arm.dof), force, X_WT0))
    return out


def per_call_ns(f: Callable, pool: list[tuple], repeat: int) -> float:
    """Median over `repeat` passes through the pool of the time per call [ns]."""

    def one_pass() -> None:
        for args in pool:
            f(*args)

    one_pass()  # warm-up
    return float(np.median(timeit.repeat(one_pass, number=1, repeat=repeat)) / len(pool) * 1e9)


def simulation_rtf(quick: bool = False) -> dict:
    """Real-time factors of the closed-loop Fig. 5 pushes (ideal profile): the six cases in the
    C++ loop (median, min) and one in the Python loop; and a Bd sweep on 1 and on every core."""
    from telesar.experiments.fig5 import AXES, BD_VALUES, run_case
    from telesar.experiments.sweep import sweep_fig5

    cpp = [run_case(a, b, "ideal", engine="cpp").real_time_factor for b in BD_VALUES for a in AXES]
    python = run_case("x", BD_VALUES[0], "ideal", engine="python").real_time_factor
    out = {
        "cpp_loop_rtf_median": float(np.median(cpp)),
        "cpp_loop_rtf_min": float(np.min(cpp)),
        "python_loop_rtf": python,
    }
    Bd = [5.0, 10.0, 20.0, 30.0] if quick else [5.0, 7.5, 10.0, 15.0, 20.0, 30.0, 45.0, 60.0]
    jobs = os.cpu_count() or 1
    for label, n in (("sweep_1_job_s", 1), (f"sweep_{jobs}_jobs_s", jobs)):
        start = time.perf_counter()
        sweep_fig5(Bd, axes=["x", "z"], jobs=n)
        out[label] = time.perf_counter() - start
    out["sweep_cases"] = 2 * len(Bd)
    return out


def teleop_rtf() -> dict:
    """Real-time factors of the teleoperation experiments (ideal profile) in the C++ loop: the
    three variants of Fig. 7 and of the elbow experiment (median, min; the ticks alone), and of
    a whole variant with its master side computed in Python first (end to end, uncached)."""
    from telesar.experiments.teleop import VARIANTS
    from telesar.teleop import master_side, session
    from telesar.teleop.operator import scripted

    out: dict = {}
    for scenario in ("fig7", "elbow"):
        motion = scripted(scenario)
        master_side._CACHE.clear()
        start = time.perf_counter()
        rtf = []
        for strategy, mapping, gain in VARIANTS.values():
            _, loop = session.run(motion, "ideal", strategy, mapping, observer_gain=gain)
            rtf.append(loop.real_time_factor)
            if len(rtf) == 1:  # the first run computed the master side
                out[f"{scenario}_end_to_end_rtf"] = motion.t[-1] / (time.perf_counter() - start)
        out[f"{scenario}_cpp_loop_rtf_median"] = float(np.median(rtf))
        out[f"{scenario}_cpp_loop_rtf_min"] = float(np.min(rtf))
    strategy, mapping, gain = VARIANTS["ours"]
    _, loop = session.run(
        scripted("fig7"), "ideal", strategy, mapping, observer_gain=gain, engine="python"
    )
    out["fig7_python_loop_rtf"] = loop.real_time_factor
    return out


def run(quick: bool = False, pinocchio: bool = True, log: Callable[[str], None] = print) -> dict:
    """Runs the suite; the result dict (see ``telesar bench --help`` for its keys). With
    ``pinocchio`` (the comparison), MissingDependency before anything runs if it is not
    installed."""
    if pinocchio:
        require("pinocchio")
    arm = load_arm()
    controller = ImpedanceController(arm)
    repeat_cpp, repeat_py = (20000, 20) if quick else (200000, 200)
    result: dict = {"machine": machine(), "quick": quick, "notes": []}
    with tempfile.TemporaryDirectory() as tmp:
        arm_file = Path(tmp) / "telesar_arm.txt"
        arm.save(arm_file)
        # The tick in C++, alone.
        log("C++ tick (telesar_bench) ...")
        result["cpp"] = {}
        for key in ("tick_cpp_ns_median", "tick_cpp_ns_p999", "allocations_per_tick"):
            result[key] = None
        try:
            ours = native.run_program(native.PROGRAM, arm_file, repeat_cpp)
            result["cpp"] = ours["cases"]
            result["tick_cpp_ns_median"] = ours["cases"]["tick"]["median_ns"]
            result["tick_cpp_ns_p999"] = ours["cases"]["tick"]["p999_ns"]
            result["allocations_per_tick"] = ours["cases"]["tick"]["allocations_per_call"]
        except native.BenchmarkUnavailable as why:
            result["notes"].append(f"C++ tick skipped: {why}")
        # Both ticks in one binary with Pinocchio.
        result["ratio_vs_pinocchio_cpp"] = None
        if pinocchio:
            try:
                log("Pinocchio C++ reference (compiled once, cached) ...")
                both = native.run_program(native.pinocchio_program(), arm_file, repeat_cpp)
                cases = both["cases"]
                result["pinocchio_cpp"] = {
                    "impedance_step": cases["impedance_step"],
                    "composed_tick": cases["pinocchio_composed_tick"],
                    "rnea": cases["pinocchio_rnea"],
                    "telesar_rnea": cases["rnea"],
                    "max_torque_difference": both["max_torque_difference_vs_pinocchio"],
                }
                result["ratio_vs_pinocchio_cpp"] = (
                    cases["impedance_step"]["median_ns"]
                    / cases["pinocchio_composed_tick"]["median_ns"]
                )
            except native.BenchmarkUnavailable as why:
                result["notes"].append(f"Pinocchio C++ reference skipped: {why}")
    # The same tick from Python, ours and composed.
    log("Python ticks ...")
    pool = states(arm)
    result["step_python_ns_median"] = per_call_ns(controller.step, pool, repeat_py)
    mj = MujocoTick(controller)
    result["mujoco_python_ns_median"] = per_call_ns(mj.tau, pool, repeat_py)
    result["ratio_vs_mujoco_python"] = (
        result["step_python_ns_median"] / result["mujoco_python_ns_median"]
    )
    result["ratio_vs_pinocchio_python"] = None
    if pinocchio:
        pin_tick = PinocchioTick(controller)
        result["pinocchio_python_ns_median"] = per_call_ns(pin_tick.tau, pool, repeat_py)
        result["ratio_vs_pinocchio_python"] = (
            result["step_python_ns_median"] / result["pinocchio_python_ns_median"]
        )
    # The closed loop.
    log("closed-loop Fig. 5 simulation ...")
    result["simulation"] = simulation_rtf(quick)
    result["sim_real_time_factor"] = result["simulation"]["cpp_loop_rtf_median"]
    log("closed-loop teleoperation (Fig. 7, elbow) ...")
    result["simulation"] |= teleop_rtf()
    result["sim_real_time_factor_fig7"] = result["simulation"]["fig7_cpp_loop_rtf_median"]
    result["sim_real_time_factor_elbow"] = result["simulation"]["elbow_cpp_loop_rtf_median"]
    result["compiler"] = _compiler_version()
    return result


def _compiler_version() -> str | None:
    """First line of ``--version`` of the compiler the Pinocchio reference is built with."""
    cxx = native.compiler()
    try:
        run = subprocess.run([cxx, "--version"], capture_output=True, text=True) if cxx else None
    except OSError:
        return None
    return run.stdout.splitlines()[0] if run and run.returncode == 0 and run.stdout else None


def verdicts(result: dict) -> list[tuple[str, float | None, str, str]]:
    """(key, value, target, "met" / "missed" / "n/a") for every target."""
    rows = []
    for key, (op, bound) in TARGETS.items():
        value = result.get(key)
        if value is None:
            rows.append((key, None, f"{op} {bound:g}", "n/a"))
            continue
        met = {"<=": value <= bound, ">=": value >= bound, "==": value == bound}[op]
        rows.append((key, value, f"{op} {bound:g}", "met" if met else "missed"))
    return rows


def format_table(result: dict) -> str:
    """The terminal table: machine, every figure against its target, the C++ parts."""
    m = result["machine"]
    lines = [
        f"machine: {m['cpu']} ({m['cpu_mhz'] or '?'} MHz), {m['cores']} cores; "
        f"Python {m['python']}, MuJoCo {m['mujoco']}, "
        f"Pinocchio {m['pinocchio']}"
    ]
    lines.append(f"{'figure':<28}{'value':>14}  {'target':<10}{'':>7}")
    for key, value, target, verdict in verdicts(result):
        shown = "-" if value is None else f"{value:.4g}"
        lines.append(f"{key:<28}{shown:>14}  {target:<10}{verdict:>7}")
    lines.append("")
    lines.append(f"{'C++ part':<28}{'median ns':>12}{'p99.9 ns':>12}")
    for name, stats in result["cpp"].items():
        lines.append(f"{name:<28}{stats['median_ns']:>12.0f}{stats['p999_ns']:>12.0f}")
    if "pinocchio_cpp" in result:
        p = result["pinocchio_cpp"]
        lines.append(
            f"{'pinocchio composed tick':<28}{p['composed_tick']['median_ns']:>12.0f}"
            f"{p['composed_tick']['p999_ns']:>12.0f}"
        )
        lines.append(
            f"{'pinocchio rnea':<28}{p['rnea']['median_ns']:>12.0f}{p['rnea']['p999_ns']:>12.0f}"
        )
        lines.append(
            "torques, ours vs Pinocchio (C++): max relative difference "
            f"{p['max_torque_difference']:.1e}"
        )
    py = [
        ("telesar step", "step_python_ns_median"),
        ("MuJoCo composed", "mujoco_python_ns_median"),
        ("Pinocchio composed", "pinocchio_python_ns_median"),
    ]
    lines.append(
        "Python, per tick [ns]: "
        + ", ".join(f"{label} {result[key]:.0f}" for label, key in py if key in result)
    )
    s = result["simulation"]
    lines.append(
        f"Fig. 5 closed loop (ideal): C++ loop {s['cpp_loop_rtf_median']:.0f}x real time (median "
        "of "
        f"6 cases, min {s['cpp_loop_rtf_min']:.0f}x), Python loop {s['python_loop_rtf']:.0f}x"
    )
    if "fig7_cpp_loop_rtf_median" in s:
        lines.append(
            "teleoperation closed loop (ideal, 3 variants): C++ loop "
            + ", ".join(
                f"{e} {s[f'{e}_cpp_loop_rtf_median']:.0f}x (min {s[f'{e}_cpp_loop_rtf_min']:.0f}x, "
                f"with the master side {s[f'{e}_end_to_end_rtf']:.0f}x)"
                for e in ("fig7", "elbow")
            )
            + f"; Python loop (fig7, ours) {s['fig7_python_loop_rtf']:.0f}x"
        )
    sweeps = {k: v for k, v in s.items() if k.startswith("sweep_") and k.endswith("_s")}
    lines.append(
        f"sweep of {s['sweep_cases']} cases: "
        + ", ".join(f"{k[6:-2].replace('_', ' ')} {v:.2f} s" for k, v in sweeps.items())
    )
    lines += [f"note: {n}" for n in result["notes"]]
    return "\n".join(lines)
