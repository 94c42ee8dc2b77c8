"""The master's stream to the slave over UDP: one datagram per master sample.

The packet and every check are the C++ core's (``telesar._core.MasterReceiver``,
cpp/include/telesar/master_stream.hpp): one implementation for the Python host and
the C++ host. This module adds the sockets.

Packet (little endian, 104 bytes):
  offset size  field
  0      4     magic b"TSMS"
  4      2     version (1)            uint16
  6      2     flags (0)              uint16
  8      4     sequence number        uint32, +1 per packet
  12     8     timestamp [s]          float64, the sender's clock
  20     24    hand position [m]      3 x float64, master frame
  44     32    hand orientation       4 x float64 quaternion (w, x, y, z)
  76     24    elbow accelerometer    3 x float64 [m/s^2], sensor frame
  100    4     CRC-32 of bytes 0..99  uint32 (zlib.crc32)

The receiver keeps the newest valid packet and rejects, with a counted reason:
wrong size, magic or version ("malformed"), bad CRC ("corrupt"), non-finite
or non-unit values ("invalid"), a hand outside the workspace sphere
("outside": the first pose too), a sequence number not after the last
accepted one in serial-number order (RFC 1982: a wrap of the u32 is in order)
("duplicate" if equal, "out_of_order" otherwise), a hand jump larger than
``max_jump`` from the last accepted pose ("jump") or faster than ``max_speed``
by the sender's timestamps ("speed"). A master that restarts (its sequence
starts again) is followed again after ``resync_after`` packets in order from
the new stream ("resync", counted). :meth:`MasterReceiver.poll` reads at most
``max_per_poll`` datagrams. The stream is "stale" when no packet was accepted
for ``stale_after`` seconds.
"""

from __future__ import annotations

import select
import socket
import time
from collections import Counter
from dataclasses import dataclass

import numpy as np

import telesar._core as _core

PACKET_SIZE = _core.MASTER_PACKET_SIZE
REASONS = _core.MASTER_REJECTS


@dataclass(frozen=True)
class MasterSample:
    seq: int
    timestamp: float  # [s] sender's clock
    position: np.ndarray  # (3,) [m]
    quaternion: np.ndarray  # (4,) (w, x, y, z)
    elbow_accel: np.ndarray  # (3,) [m/s^2]
    received: float  # [s] receiver's clock


def encode(seq: int, timestamp: float, position, quaternion, elbow_accel) -> bytes:
    """One packet (layout in the module docstring)."""
    return _core.encode_master_packet(
        int(seq) & 0xFFFFFFFF,
        float(timestamp),
        np.asarray(position, dtype=float),
        np.asarray(quaternion, dtype=float),
        np.asarray(elbow_accel, dtype=float),
    )


class MasterSender:
    """Sends the master's samples to ``address`` (host, port)."""

    def __init__(self, address: tuple[str, int]) -> None:
        self.address, self.seq = address, 0
        self._socket = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)

    def send(
        self, X_hand: np.ndarray, elbow_accel: np.ndarray, timestamp: float | None = None
    ) -> None:
        """Sends a hand pose (4, 4) and an accelerometer reading (3,) [m/s^2]: ValueError for
        another shape or a non-finite entry (nothing is sent)."""
        import mujoco

        X_hand = _core.real_array(X_hand, "X_hand", (4, 4))
        elbow_accel = _core.real_array(elbow_accel, "elbow_accel", (3,))
        quat = np.zeros(4)
        mujoco.mju_mat2Quat(quat, X_hand[:3, :3].reshape(9))
        self.seq += 1
        t = time.monotonic() if timestamp is None else timestamp
        self._socket.sendto(encode(self.seq, t, X_hand[:3, 3], quat, elbow_accel), self.address)

    def close(self) -> None:
        self._socket.close()


class MasterReceiver:
    """Non-blocking receiver bound to ``address``; :meth:`poll` once per control tick.

    Limits [m], [m/s] and counts as in the C++ ``MasterLimits`` (its defaults unless given).
    """

    def __init__(
        self,
        address: tuple[str, int] = ("127.0.0.1", 0),
        stale_after: float = 0.05,
        clock=time.monotonic,
        **limits,
    ) -> None:
        if not (np.isfinite(stale_after) and stale_after > 0):
            raise ValueError(f"stale_after must be finite and > 0, got {stale_after}")
        self._core = _core.MasterReceiver(**limits)
        self.limits = dict(limits)  # what the C++ host's own receiver is given (HostTeleop)
        self._socket = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        try:
            self._socket.bind(address)
        except OSError as error:
            self._socket.close()
            raise OSError(f"cannot receive the master stream on {address}: {error}") from error
        self._socket.setblocking(False)
        self.address = self._socket.getsockname()
        self.stale_after, self.clock = stale_after, clock
        self.latest: MasterSample | None = None

    def poll(self) -> MasterSample | None:
        """Reads the waiting datagrams (at most ``max_per_poll``); returns the newest valid
        sample so far (or None)."""
        accepted = self._core.accepted
        self._core.poll(self._socket.fileno(), self.clock())
        if self._core.accepted != accepted:
            self.latest = MasterSample(**self._core.latest)
        return self.latest

    def wait(self, timeout: float = 1.0) -> None:
        """Blocks until a datagram waits on the socket, at most ``timeout`` [s] (TimeoutError).

        Lockstep: after a send over loopback and before the tick that reads it (the C++
        host's or :meth:`poll`), so that the tick sees the datagram on every run. The
        reader drains the socket every tick, hence what is waiting is what was just sent.
        """
        readable, _, _ = select.select([self._socket], [], [], timeout)
        if not readable:
            raise TimeoutError(
                f"no master datagram arrived on {self.address} within {timeout:g} s "
                "(lockstep: the sender's datagram must be queued before the tick reads it)"
            )

    @property
    def accepted(self) -> int:
        return self._core.accepted

    @property
    def resyncs(self) -> int:
        return self._core.resyncs

    @property
    def rejected(self) -> Counter[str]:
        """Rejections by reason (REASONS)."""
        return Counter(self._core.rejected)

    @property
    def max_per_poll(self) -> int:
        return self._core.max_per_poll

    @property
    def stale(self) -> bool:
        """No valid packet for ``stale_after`` seconds (or none yet)."""
        return self._core.stale(self.clock(), self.stale_after)

    def close(self) -> None:
        self._socket.close()
