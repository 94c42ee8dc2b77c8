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

A damping cannot take out what a slow press against a soft object puts in (alpha |V|^2 is tiny
at a few mm/s; measured: 47 mJ generated at 500 ms on 500 N/m). So each side also acts where
its port's energy flows: a side that follows the other's pose moves its impedance reference
only as far into a contact as its budget pays (``telesar._core.PassiveReference``, the
position drift given back where nothing is pushed), and a side that renders the other's force
scales that force down as its budget runs out where the force works along its motion
(``PassivityPort.scale_force``). The observers count the net energy's moves beyond a dead band
(BAND: sensor noise is not flow both ways), and a side hands back what it holds beyond RESERVE
(the operator's surplus returns to the master, which needs it to push the hand back). A side
whose output ran past its budget anyway (an arm's settling after its push was stopped: too slow
to damp) keeps what next enters at its port to pay that back before it sends any, and a
following side backs its reference out of the contact until it has (the environment returns
the energy): otherwise the other side, unaware, spends its own budget on top (measured: 0.28 mJ
generated on 500 N/m at 500 ms with 30 % jitter).
"""

from __future__ import annotations

import numpy as np

import telesar._core as _core

METHODS = ("none", "tdpa", "wave")  # the delay's control: none, this module, bilateral.wave


ALPHA_MAX = (300.0, 1.0)  # [N s/m], [N m s/rad]: alpha dt at most 0.3 kg, 1e-3 kg m^2 per tick
# [J] the observers' dead band: the realistic slave's net energy moves ~0.03 mJ p-p held still
# at 7 N (its velocity noise), the classic split counted 3 mJ each way over a 2 s hold
BAND = 1e-4
RESERVE = 10e-3  # [J] the budget a side keeps; beyond it handed back to the other
SCALE_ENERGY = 1e-3  # [J] the budget below which a rendered force working along the motion fades
SCALE_TAU = 5e-3  # [s] the low-pass on the velocity that judges it (a still handle's noise: no)
REFERENCE_ENERGY = 3e-3  # [J] the budget over which a following side's push is scaled down
DRIFT_GAIN = 5.0  # [1/s] the reference's drift given back (where it pushes nothing)


class Tdpa:
    """One side's passivity observers and controllers (translation, rotation) at period ``dt``
    [s]; ``alpha_max`` the largest dampings (ALPHA_MAX: a tick's damping impulse below the
    hand's 0.45 kg, so that the damping itself stays stable). The ports are admittance-type: the
    side measures the wrench and its damping acts through the arm's dynamics, a tick late.
    ``stiffness`` [N/m]: a side that follows the other's pose with this Kd modulates its
    reference (``follower``, a :class:`telesar._core.PassiveReference`); None: a side that
    renders the other's force, scaled by its ports. Each tick runs in C++
    (:class:`telesar._core.BilateralSide`); this holds the parts and their settings."""

    def __init__(self, dt: float, alpha_max: tuple[float, float] = ALPHA_MAX,
                 stiffness: float | None = None) -> None:  # fmt: skip
        self.ports = tuple(
            _core.PassivityPort(dt, a, admittance=True, band=BAND, reserve=RESERVE,
                                scale_energy=SCALE_ENERGY, scale_tau=SCALE_TAU)
            for a in alpha_max
        )  # fmt: skip
        self.follower = None
        if stiffness is not None:
            self.follower = _core.PassiveReference(dt, stiffness, REFERENCE_ENERGY, DRIFT_GAIN)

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
