"""Objects a C++ loop holds by reference while it runs without the GIL (the controller, the
pushing hand): :class:`LoopHeld` refuses their use from Python meanwhile, as the plant does."""

from __future__ import annotations

import contextlib
from collections.abc import Iterator


class LoopHeld:
    """Mixin: while :func:`held` lends the object to a C++ loop, any attribute of it read from
    Python (a method, a property) raises RuntimeError instead of racing the loop."""

    _held_by: str | None = None  # the run that holds it (class default: none)

    def __getattribute__(self, name: str):
        held_by = object.__getattribute__(self, "_held_by")
        if held_by is not None and not name.startswith("__"):
            raise RuntimeError(
                f"{type(self).__name__}.{name}: in use by the C++ loop (rollout {held_by}); "
                "wait for the run to return (read plant.snapshot() meanwhile)"
            )
        return object.__getattribute__(self, name)


@contextlib.contextmanager
def held(what: str, objects: tuple) -> Iterator[None]:
    """Marks the LoopHeld ones among ``objects`` as held by the run ``what`` until the block ends
    (RuntimeError naming the run if one is already held)."""
    mine = [o for o in objects if isinstance(o, LoopHeld)]
    for o in mine:
        busy = object.__getattribute__(o, "_held_by")
        if busy is not None:
            raise RuntimeError(f"{type(o).__name__} is in use by another C++ run ({busy})")
    try:
        for o in mine:
            object.__setattr__(o, "_held_by", what)
        yield
    finally:
        for o in mine:
            object.__setattr__(o, "_held_by", None)
