"""The master's stream to the slave over UDP: one datagram per master sample.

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
or non-unit values ("invalid"), a sequence number not above the last
accepted one ("duplicate" if equal, "out_of_order" if lower), a hand jump
larger than ``max_jump`` from the last accepted pose ("jump"). The stream is
"stale" when no packet was accepted for ``stale_after`` seconds.
"""

from __future__ import annotations

import socket
import struct
import time
import zlib
from collections import Counter
from dataclasses import dataclass

import numpy as np

MAGIC, VERSION = b"TSMS", 1
_BODY = struct.Struct("<4sHHId3d4d3d")
PACKET_SIZE = _BODY.size + 4
REASONS = ("malformed", "corrupt", "invalid", "duplicate", "out_of_order", "jump")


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
    body = _BODY.pack(
        MAGIC, VERSION, 0, seq & 0xFFFFFFFF, timestamp, *position, *quaternion, *elbow_accel
    )
    return body + struct.pack("<I", zlib.crc32(body))


def decode(packet: bytes) -> tuple[str | None, tuple | None]:
    """(reason it is rejected or None, fields) of one datagram; no state involved."""
    if len(packet) != PACKET_SIZE:
        return "malformed", None
    body = packet[:-4]
    fields = _BODY.unpack(body)
    if fields[0] != MAGIC or fields[1] != VERSION:
        return "malformed", None
    if struct.unpack("<I", packet[-4:])[0] != zlib.crc32(body):
        return "corrupt", None
    values = np.array(fields[4:])
    if not np.all(np.isfinite(values)) or abs(np.linalg.norm(values[4:8]) - 1.0) > 1e-3:
        return "invalid", None
    return None, fields


class MasterSender:
    """Sends the master's samples to ``address`` (host, port)."""

    def __init__(self, address: tuple[str, int]) -> None:
        self.address, self.seq = address, 0
        self._socket = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)

    def send(
        self, X_hand: np.ndarray, elbow_accel: np.ndarray, timestamp: float | None = None
    ) -> None:
        """Sends a hand pose (4, 4) and an accelerometer reading (3,) [m/s^2]."""
        import mujoco

        quat = np.zeros(4)
        mujoco.mju_mat2Quat(quat, np.asarray(X_hand, dtype=float)[:3, :3].reshape(9))
        self.seq += 1
        t = time.monotonic() if timestamp is None else timestamp
        self._socket.sendto(encode(self.seq, t, X_hand[:3, 3], quat, elbow_accel), self.address)

    def close(self) -> None:
        self._socket.close()


class MasterReceiver:
    """Non-blocking receiver bound to ``address``; :meth:`poll` once per control tick."""

    def __init__(
        self,
        address: tuple[str, int] = ("127.0.0.1", 0),
        max_jump: float = 0.5,
        stale_after: float = 0.05,
        clock=time.monotonic,
    ) -> None:
        self._socket = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self._socket.bind(address)
        self._socket.setblocking(False)
        self.address = self._socket.getsockname()
        self.max_jump, self.stale_after, self.clock = max_jump, stale_after, clock
        self.latest: MasterSample | None = None
        self.rejected: Counter[str] = Counter()
        self.accepted = 0

    def poll(self) -> MasterSample | None:
        """Reads every waiting datagram; returns the newest valid sample so far (or None)."""
        while True:
            try:
                packet = self._socket.recv(2048)
            except BlockingIOError:
                return self.latest
            self._consider(packet)

    def _consider(self, packet: bytes) -> None:
        reason, fields = decode(packet)
        if reason is None:
            seq = fields[3]
            position = np.array(fields[5:8])
            if self.latest is not None and seq <= self.latest.seq:
                reason = "duplicate" if seq == self.latest.seq else "out_of_order"
            elif (
                self.latest is not None
                and np.linalg.norm(position - self.latest.position) > self.max_jump
            ):
                reason = "jump"
        if reason is not None:
            self.rejected[reason] += 1
            return
        self.accepted += 1
        self.latest = MasterSample(
            fields[3],
            fields[4],
            position,
            np.array(fields[8:12]),
            np.array(fields[12:15]),
            self.clock(),
        )

    @property
    def stale(self) -> bool:
        """No valid packet for ``stale_after`` seconds (or none yet)."""
        return self.latest is None or self.clock() - self.latest.received > self.stale_after

    def close(self) -> None:
        self._socket.close()
