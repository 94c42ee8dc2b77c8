"""The release artefacts, from a clean clone: the sdist builds a wheel that holds the package, the
extension and the programs ``telesar bench`` runs (and none of the tests' programs), is consistent
with a manylinux policy (auditwheel), and installs into a bare venv from binaries alone (no
compiler asked for) and runs the main job, ``telesar reproduce``."""

from __future__ import annotations

import platform
import re
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest
from cpp_programs import TEST_PROGRAMS

ROOT = Path(__file__).resolve().parents[1]
BENCHMARKS = {"telesar_bench", "telesar_timer_floor", "telesar_host_alloc"}


def _run(*command: str | Path, cwd: Path | None = None) -> str:
    run = subprocess.run([str(c) for c in command], capture_output=True, text=True, cwd=cwd)
    assert run.returncode == 0, f"{command} failed:\n{run.stdout[-3000:]}\n{run.stderr[-3000:]}"
    return run.stdout


@pytest.fixture(scope="module")
def built(tmp_path_factory) -> tuple[Path, Path]:
    """(the sdist, the wheel built from it), from a clean clone of this checkout's HEAD."""
    if not (ROOT / ".git").exists() or shutil.which("git") is None:
        pytest.skip("a clean clone needs this checkout's git repository")
    tmp = tmp_path_factory.mktemp("release")
    _run("git", "clone", "--quiet", ROOT, tmp / "clone")
    _run(sys.executable, "-m", "build", "--sdist", "--outdir", tmp / "dist", tmp / "clone")
    (sdist,) = (tmp / "dist").glob("telesar-*.tar.gz")
    _run(sys.executable, "-m", "pip", "wheel", "--no-deps", "-w", tmp / "wheels", sdist)
    (wheel,) = (tmp / "wheels").glob("telesar-*.whl")
    return sdist, wheel


@pytest.mark.slow
def test_the_wheel_holds_the_package_the_extension_and_the_benchmarks_only(built):
    _, wheel = built
    names = set(zipfile.ZipFile(wheel).namelist())
    tracked = _run("git", "ls-files", "python/telesar", cwd=ROOT).split()
    missing = {f"telesar/{Path(f).relative_to('python/telesar')}" for f in tracked} - names
    assert not missing, missing
    assert any(re.fullmatch(r"telesar/_core\..*\.so", n) for n in names)
    assert {
        n.removeprefix("telesar/bin/") for n in names if n.startswith("telesar/bin/")
    } == BENCHMARKS
    assert not set(TEST_PROGRAMS) & {Path(n).name for n in names}
    assert "telesar/lib/libtelesar_core.a" in names and "telesar/include/telesar/model.hpp" in names


@pytest.mark.slow
def test_the_wheel_is_consistent_with_a_manylinux_policy(built):
    _, wheel = built
    shown = _run(sys.executable, "-m", "auditwheel", "show", wheel)
    tags = re.findall(r'"(manylinux_2_\d+_\w+)"', " ".join(shown.split()))
    assert tags and tags[0].endswith(platform.machine()), shown


@pytest.mark.slow
def test_the_wheel_installs_without_a_compiler_and_runs_the_main_job(built, tmp_path):
    _, wheel = built
    _run(sys.executable, "-m", "venv", tmp_path / "bare")
    bin_ = tmp_path / "bare" / "bin"
    # Binaries only: pip refuses anything it would have to build.
    _run(bin_ / "pip", "install", "--quiet", "--only-binary=:all:", wheel)
    out = tmp_path / "out"
    _run(bin_ / "telesar", "reproduce", "--out", out)
    summary = (out / "summary.md").read_text()
    assert "Fig. 5" in summary and "Fig. 7" in summary
