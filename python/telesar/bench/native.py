"""The C++ benchmark program: the one in the wheel, and the same source built with Pinocchio.

``telesar_bench`` (built by CMake with TELESAR_BUILD_BENCHMARKS, shipped in ``telesar/bin``)
times the tick in C++ with no Python in the process. Where the ``pin`` package is installed,
:func:`pinocchio_program` compiles the same source with ``TELESAR_WITH_PINOCCHIO`` against the
wheel's static core and Pinocchio's headers (one compile, about a minute, cached), so both ticks
are timed in one binary with the same compiler and flags.
"""

from __future__ import annotations

import hashlib
import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import telesar._core as _core
from telesar.optional import require

PACKAGE = Path(_core.__file__).resolve().parent  # where the wheel put _core, bin/, include/, lib/
PROGRAM = PACKAGE / "bin" / "telesar_bench"
FLAGS = ["-std=c++17", "-O3", "-DNDEBUG"]  # as CMake's Release build of the core
# Pinocchio's interface definitions (its CMake targets), needed by its headers.
PINOCCHIO_DEFINES = [
    "-DBOOST_MPL_LIMIT_LIST_SIZE=30",
    "-DBOOST_MPL_LIMIT_VECTOR_SIZE=30",
    "-DBOOST_MPL_CFG_NO_PREPROCESSED_HEADERS",
    "-DBOOST_FUSION_INVOKE_MAX_ARITY=12",
]


class BenchmarkUnavailable(RuntimeError):
    """A part of the benchmark cannot run here (the reason is the message)."""


def run_program(program: Path, arm_file: Path, repeat: int, seed: int = 0) -> dict:
    """Runs a benchmark program on an arm file; its JSON report as a dict."""
    if not program.is_file():
        raise BenchmarkUnavailable(
            f"no benchmark program at {program} (build with TELESAR_BUILD_BENCHMARKS=ON)"
        )
    cmd = [str(program), str(arm_file), "--repeat", str(repeat), "--warmup", str(repeat // 10)]
    run = subprocess.run([*cmd, "--seed", str(seed), "--json"], capture_output=True, text=True)
    if run.returncode != 0:
        raise RuntimeError(f"{program.name} failed ({run.returncode}): {run.stderr.strip()}")
    return json.loads(run.stdout)


def _cache_dir() -> Path:
    base = os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache"
    return Path(base) / "telesar"


def _cmeel_prefix() -> Path:
    run = subprocess.run([sys.executable, "-m", "cmeel", "cmake"], capture_output=True, text=True)
    if run.returncode != 0 or not run.stdout.strip():
        raise BenchmarkUnavailable("cannot locate the cmeel prefix of the pin package")
    return Path(run.stdout.strip())


def compiler() -> str | None:
    """The C++ compiler to build with: $CXX, else g++ or c++ on the PATH."""
    return os.environ.get("CXX") or shutil.which("g++") or shutil.which("c++")


def pinocchio_program(cxx: str | None = None, optimize: str = "-O3") -> Path:
    """The benchmark program with the Pinocchio reference, compiled once and cached
    (``optimize``: the optimisation flag; a test of its results, not of its speed, may take
    "-O0": Pinocchio's templates then compile in a fraction of the time).

    Raises MissingDependency without the ``pin`` package, BenchmarkUnavailable without a C++
    compiler or the wheel's headers and static core.
    """
    pinocchio = require("pinocchio")
    cxx = cxx or compiler()
    if not cxx:
        raise BenchmarkUnavailable("no C++ compiler found (set CXX)")
    source = PACKAGE / "bench_src" / "telesar_bench.cpp"
    library = PACKAGE / "lib" / "libtelesar_core.a"
    if not (source.is_file() and library.is_file()):
        raise BenchmarkUnavailable(
            f"the wheel's benchmark sources or static core are missing in {PACKAGE}"
        )
    # The cache key: every input of the build.
    key = hashlib.sha256()
    for path in sorted((PACKAGE / "bench_src").iterdir()) + [library]:
        key.update(path.read_bytes())
    flags = [optimize if f == "-O3" else f for f in FLAGS]
    key.update(f"{cxx} {flags} {pinocchio.__version__}".encode())
    exe = _cache_dir() / f"telesar_bench_pinocchio_{key.hexdigest()[:16]}"
    if exe.is_file():
        return exe
    prefix = _cmeel_prefix()
    exe.parent.mkdir(parents=True, exist_ok=True)
    cmd = [
        cxx,
        *flags,
        "-DTELESAR_WITH_PINOCCHIO",
        *PINOCCHIO_DEFINES,
        f"-I{PACKAGE / 'include'}",
        f"-I{prefix / 'include'}",
        f"-I{prefix / 'include' / 'eigen3'}",
        str(source),
        str(library),
        "-o",
        str(exe.with_suffix(".tmp")),
    ]
    build = subprocess.run(cmd, capture_output=True, text=True)
    if build.returncode != 0:
        raise BenchmarkUnavailable(
            "compiling the Pinocchio benchmark failed:\n" + build.stderr[-4000:]
        )
    exe.with_suffix(".tmp").replace(exe)
    # Builds of older inputs are of no further use.
    for old in exe.parent.glob("telesar_bench_pinocchio_*"):
        if old != exe:
            old.unlink(missing_ok=True)
    return exe
