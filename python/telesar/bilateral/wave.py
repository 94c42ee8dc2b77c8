"""Wave variables on one side of the delayed bilateral link (issue 14; Niemeyer and Slotine
1991, 2004): the force-reflecting link's pose-forward, force-back exchange recoded as waves,
passive for any constant delay.

The master sends u_m = sqrt(2b) V_m - v_m and feels F_m = b V_m - sqrt(2b) v_m against its
motion; the slave moves its impedance target at V_sd = (sqrt(2b) u_s - F_s) / b, F_s the force of
its own impedance spring and damper between the target and the tool, and sends back
v_s = u_s - sqrt(2/b) F_s. The packets carry the waves' integral W and energy E (``Packet.W``,
``Packet.E_in``): the receiver rebuilds each tick's wave from the integral's increment, bounded
by the energy received, so lost packets cause no drift and jitter cannot make the link active
(the C++ ``telesar._core.WaveSide``, cpp/include/telesar/wave.hpp). In contact the channel is a
spring of b / T (T the one-way delay): the slave lags the master by T F / b while it presses.
What the energy bound holds back (jitter, loss) is dropped and leaves a drift, which the slave
takes out toward the master's pose as received, paid from that held-back energy.
"""

from __future__ import annotations

import numpy as np

import telesar._core as _core

# [N s/m], [N m s/rad]: the wave impedances. b sets the trade: the channel's stiffness in
# contact b / T against the damping felt in free space (about b at the master's handle); 60 N s/m
# is about the slave's follower damping at 1.5 kN/m (67 N s/m) and three times the hand's own.
WAVE_IMPEDANCE = (60.0, 1.0)
DRIFT_GAIN = 2.0  # [1/s] the slave's drift correction toward the master's pose (0.5 s)
WAVE_PLAYOUT = 3e-3  # [s] the playout's margin without jitter: two lost packets in a row


def playout(network) -> float:
    """[s] the playout margin for ``network`` (telesar.bilateral.channel.Network, or None): each
    way's latency spread (twice its jitter) plus WAVE_PLAYOUT."""
    return (0.0 if network is None else network.jitter_rel * network.rtt) + WAVE_PLAYOUT


class Wave:
    """One side's wave transforms at period ``dt`` [s], wave impedances ``b`` (translation
    [N s/m], rotation [N m s/rad]); ``energy_limit``: the received waves bounded by the energy
    received (False: rebuilt from the integral alone); ``playout`` [s]: the jitter margin of the
    other side's waves' constant-delay playout (0: the newest packet at once)."""

    def __init__(self, dt: float, b: tuple[float, float] = WAVE_IMPEDANCE,
                 energy_limit: bool = True, playout: float = 0.0) -> None:  # fmt: skip
        self.side = _core.WaveSide(dt, float(b[0]), float(b[1]), energy_limit, DRIFT_GAIN,
                                   float(playout))  # fmt: skip

    @property
    def E_in(self) -> np.ndarray:
        """(2,) [J] the energy of the waves sent: for the packet."""
        return self.side.sent_energy

    @property
    def W(self) -> np.ndarray:
        """(6,) the integral of the waves sent: for the packet."""
        return self.side.sent_integral
