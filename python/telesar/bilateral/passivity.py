"""The time-domain passivity approach on one side of the delayed bilateral link (issue 14).

The teleoperator is a two-port between the operator (at the master's handle) and the
environment (at the slave's tool). Each side observes its own port: the external wrench it
measures, F (the operator's on the handle, the environment's on the tool), and its tool's
twist V; the power into the teleoperator there is F . V. Energy that enters at one port may
leave at the other (the time-delay power network of Artigas, Ryu, Preusche and Hirzinger
2011): each side sends the energy that has entered at its port (the link packet's ``E_in``)
and bounds what leaves at its own by what the other side reports, a delay old; an excess is
taken out by an adaptive damping of this side's motion (Ryu and Hannaford 2002), applied as
an extra wrench. Translation and rotation are two ports of their own (the C++
``telesar._core.PassivityPort``, cpp/include/telesar/passivity.hpp).
"""

from __future__ import annotations

import numpy as np

from telesar import _core

METHODS = ("none", "tdpa", "wave")  # the delay's control: none, this module, bilateral.wave


ALPHA_MAX = (300.0, 1.0)  # [N s/m], [N m s/rad]: alpha dt at most 0.3 kg, 1e-3 kg m^2 per tick


class Tdpa:
    """One side's passivity observers and controllers (translation, rotation) at period ``dt``
    [s]; ``alpha_max`` the largest dampings (ALPHA_MAX: a tick's damping impulse below the
    hand's 0.45 kg, so that the damping itself stays stable). The ports are admittance-type: the
    side measures the wrench and its damping acts through the arm's dynamics, a tick late."""

    def __init__(self, dt: float, alpha_max: tuple[float, float] = ALPHA_MAX) -> None:
        self.ports = tuple(_core.PassivityPort(dt, a, admittance=True) for a in alpha_max)

    def damping(self, F: np.ndarray, V: np.ndarray, E_in_other: np.ndarray) -> np.ndarray:
        """The extra wrench (6,) [N; N m] for this tick: F (6,) the external wrench measured on
        this side's tool, V (6,) its twist, E_in_other (2,) [J] the other side's as received."""
        out = np.zeros(6)
        for k, port in enumerate(self.ports):
            part = slice(3 * k, 3 * k + 3)
            # The link's output here is the work this side does on what it touches: -F . V.
            port.step(-F[part], V[part], float(E_in_other[k]))
            out[part] = -port.alpha * V[part]
        return out

    @property
    def E_in(self) -> np.ndarray:
        """(2,) [J] the energy that has entered at this port: for the packet."""
        return np.array([p.energy_in for p in self.ports])

    @property
    def E_out(self) -> np.ndarray:
        """(2,) [J] the energy that has left at this port."""
        return np.array([p.energy_out for p in self.ports])

    @property
    def dissipated(self) -> float:
        """[J] taken out by the controllers so far."""
        return float(sum(p.dissipated for p in self.ports))
