"""Optional dependencies: each imported where a feature needs it, or refused in one line that
says what to install.

    from telesar.optional import require
    distributed = require("distributed")  # MissingDependency: "... pip install 'telesar[dask]'"

The main job (``telesar reproduce``), the simulation, the hardware drivers and the logs need
none of these. The command line reports a :class:`MissingDependency` as one line on stderr with
exit status 2, never a traceback.
"""

from __future__ import annotations

import importlib
from dataclasses import dataclass
from types import ModuleType


@dataclass(frozen=True)
class OptionalDependency:
    """An optional dependency: the distribution that provides it and the extra that installs it."""

    distribution: str  # on PyPI
    extra: str  # telesar[extra]
    needed_for: str  # what it serves


# Every optional module telesar imports, by its import name.
OPTIONAL = {
    "distributed": OptionalDependency(
        "dask[distributed]", "dask", "a Dask scheduler (--scheduler)"
    ),
    "pinocchio": OptionalDependency(
        "pin", "bench", "the comparison with Pinocchio (--no-pinocchio skips it)"
    ),
    "openarm_mujoco": OptionalDependency(
        "openarm-mujoco", "openarm", "OpenArm (its published MuJoCo models)"
    ),
}


class MissingDependency(ImportError):
    """An optional dependency is not installed; the message says which and how to install it."""


def install_hint(module: str) -> str:
    """The one line that says what ``module`` serves and how to install it."""
    dep = OPTIONAL[module.partition(".")[0]]
    return (
        f"{dep.needed_for} needs the {dep.distribution} package: pip install 'telesar[{dep.extra}]'"
    )


def require(module: str) -> ModuleType:
    """``module`` imported (a module of :data:`OPTIONAL`, or one of its submodules), or
    :class:`MissingDependency` saying how to install it."""
    if module.partition(".")[0] not in OPTIONAL:
        raise ValueError(f"{module!r} is not an optional dependency of telesar: {list(OPTIONAL)}")
    try:
        return importlib.import_module(module)
    except ImportError as error:
        raise MissingDependency(install_hint(module)) from error
