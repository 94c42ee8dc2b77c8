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
REASONS = ("malformed", "corrupt", "invalid", "outside", "duplicate", "out_of_order", "jump")
REASONS += ("speed",)
WORKSPACE_RADIUS = 1.0  # [m] about the master's origin (the operator's shoulder)
MAX_JUMP = 0.5  # [m] between two accepted packets
MAX_SPEED = 3.0  # [m/s] of the hand, by the sender's timestamps
RESYNC_AFTER = 5  # packets in order from a restarted master before it is followed
MAX_PER_POLL = 16  # datagrams read per poll (per control tick)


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
        max_jump: float = MAX_JUMP,
        stale_after: float = 0.05,
        clock=time.monotonic,
        workspace_radius: float = WORKSPACE_RADIUS,
        max_speed: float = MAX_SPEED,
        max_per_poll: int = MAX_PER_POLL,
    ) -> None:
        for name, value in (("max_jump", max_jump), ("stale_after", stale_after),
                            ("workspace_radius", workspace_radius), ("max_speed", max_speed),
                            ("max_per_poll", max_per_poll)):  # fmt: skip
            if not (np.isfinite(value) and value > 0):
                raise ValueError(f"{name} must be finite and > 0, got {value}")
        self._socket = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        try:
            self._socket.bind(address)
        except OSError as error:
            self._socket.close()
            raise OSError(f"cannot receive the master stream on {address}: {error}") from error
        self._socket.setblocking(False)
        self.address = self._socket.getsockname()
        self.max_jump, self.stale_after, self.clock = max_jump, stale_after, clock
        self.workspace_radius, self.max_speed = workspace_radius, max_speed
        self.max_per_poll = int(max_per_poll)
        self.latest: MasterSample | None = None
        self.rejected: Counter[str] = Counter()
        self.accepted, self.resyncs = 0, 0
        self._new_stream: list[int] = []  # sequence numbers of a restarted master, in order

    def poll(self) -> MasterSample | None:
        """Reads the waiting datagrams (at most ``max_per_poll``); returns the newest valid
        sample so far (or None)."""
        for _ in range(self.max_per_poll):
            try:
                packet = self._socket.recv(2048)
            except BlockingIOError:
                break
            self._consider(packet)
        return self.latest

    def _order(self, seq: int) -> str | None:
        """None if ``seq`` follows the last accepted one (serial-number arithmetic), else why
        not; a restarted master's stream is taken after RESYNC_AFTER packets in order."""
        if self.latest is None:
            return None
        ahead = (seq - self.latest.seq) & 0xFFFFFFFF
        if 0 < ahead < 1 << 31:
            self._new_stream.clear()
            return None
        if ahead == 0:
            return "duplicate"
        if self._new_stream and ((seq - self._new_stream[-1]) & 0xFFFFFFFF) != 1:
            self._new_stream.clear()
        self._new_stream.append(seq)
        if len(self._new_stream) >= RESYNC_AFTER:
            self._new_stream.clear()
            self.resyncs += 1
            return "resync"
        return "out_of_order"

    def _consider(self, packet: bytes) -> None:
        reason, fields = decode(packet)
        if reason is None:
            position = np.array(fields[5:8])
            last = self.latest
            if np.linalg.norm(position) > self.workspace_radius:
                reason = "outside"
            else:
                reason = self._order(fields[3])
            resync = reason == "resync"
            if reason in (None, "resync") and last is not None:
                step = np.linalg.norm(position - last.position)
                dt = fields[4] - last.timestamp
                if step > self.max_jump:
                    reason = "jump"
                elif not resync and step > self.max_speed * max(dt, 0.0) + 1e-9:
                    reason = "speed"
                else:
                    reason = None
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
