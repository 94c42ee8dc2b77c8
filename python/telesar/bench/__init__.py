"""Benchmarks: the C++ tick, the Python step and their references (``telesar bench``)."""

from telesar.bench.references import MujocoTick, PinocchioTick
from telesar.bench.suite import TARGETS, format_table, run

__all__ = ["TARGETS", "MujocoTick", "PinocchioTick", "format_table", "run"]
