"""The bilateral link: what master and slave send each other every control period.

Packet (the C++ core's, ``telesar._core.encode_link_packet`` / ``LinkReceiver``,
cpp/include/telesar/bilateral_link.hpp; little endian, 264 bytes):

  offset size  field
  0      4     magic b"TSBL"
  4      2     version (4)                 uint16
  6      2     side: 0 master to slave,    uint16
               1 slave to master
  8      4     sequence number             uint32, +1 per packet
  12     8     timestamp [s]               float64, the sender's clock
  20     24    position [m]                3 x float64, the slave's world frame
  44     32    orientation                 4 x float64 quaternion (w, x, y, z), w >= 0
  76     48    twist [v; w]                6 x float64 [m/s; rad/s]
  124    48    wrench [f; t]               6 x float64 [N; N m], the external wrench the
                                           sender measured on its handle (tool), about it
  172    24    elbow accelerometer         3 x float64 [m/s^2], the operator's, its sensor
                                           frame (master to slave; zeros from the slave or
                                           from a master without the sensor)
  196    16    energy put into the link    2 x float64 [J], translation and rotation (the
                                           time-domain passivity approach, or the energy of
                                           the waves sent; zeros without either)
  212    48    wave integral [u; w]        6 x float64, the integral of the waves sent
                                           (wave variables; zeros without)
  260    4     CRC-32 of bytes 0..259      uint32 (zlib.crc32)

The receiver keeps the newest valid packet and counts each rejection by reason: wrong size,
magic, version or side field ("malformed"), bad CRC ("corrupt"), a non-finite value or a
non-unit quaternion ("invalid"), a packet of the other direction ("wrong_side"), a position
beyond the workspace sphere ("outside"), a sequence number equal to or behind the last
accepted one in serial-number order ("duplicate", "out_of_order"; a restarted sender is
followed again after ``resync_after`` packets in order from it), a position farther than
``max_jump`` from the last accepted one ("jump") or faster than ``max_speed`` by the sender's
timestamps ("speed"); the pose limits are unbounded unless given. Over UDP (the hardware
path) each packet is one datagram.
"""

from __future__ import annotations

import numbers

import numpy as np

import telesar._core as _core
from telesar.bilateral.channel import deliver
from telesar.bilateral.control import Packet

PACKET_SIZE = _core.LINK_PACKET_SIZE
REASONS = _core.LINK_REJECTS
MASTER_TO_SLAVE, SLAVE_TO_MASTER = 0, 1


def encode(side: int, seq: int, timestamp: float, packet: Packet) -> bytes:
    """One datagram of ``packet`` from ``side`` (MASTER_TO_SLAVE or SLAVE_TO_MASTER), its
    sequence number ``seq`` in [0, 2**32) (ValueError otherwise, naming it)."""
    if side not in (MASTER_TO_SLAVE, SLAVE_TO_MASTER):
        raise ValueError(f"side must be {MASTER_TO_SLAVE} or {SLAVE_TO_MASTER}, got {side!r}")
    if isinstance(seq, bool) or not isinstance(seq, numbers.Integral) or not 0 <= seq < 2**32:
        raise ValueError(f"seq must be an integer in [0, 2**32), got {seq!r}")
    return _core.encode_link_packet(side, int(seq), timestamp, packet.X, packet.V, packet.F,
                                    packet.f_elbow, packet.E_in, packet.W)  # fmt: skip


class LinkEnd:
    """One side's receiving end: ``receive(datagram)`` checks a datagram from the other side;
    ``latest`` is the newest accepted :class:`Packet` (``initial`` until one is). ``limits``:
    any of workspace_centre (3,) [m], workspace_radius [m], max_jump [m], max_speed [m/s] of the
    sender's tool position (unbounded by default), resync_after (packets in order from a
    restarted sender before it is followed again)."""

    def __init__(self, side: int, initial: Packet, limits: dict | None = None) -> None:
        self._receiver = _core.LinkReceiver(side, dict(limits or {}))
        self.latest = initial
        self.received: float | None = None  # [s] when the newest accepted packet came

    def receive(self, datagram: bytes, now: float = 0.0) -> bool:
        """True if the datagram (received at ``now`` [s]) was accepted (then :attr:`latest` is
        its packet); any bytes-like ``datagram`` (bytes, bytearray, memoryview)."""
        if not isinstance(datagram, bytes):
            try:
                datagram = bytes(memoryview(datagram))
            except TypeError:
                raise TypeError(
                    f"datagram must be bytes-like, got {type(datagram).__name__}"
                ) from None
        if not self._receiver.consider(datagram, now):
            return False
        _, sent, X, V, F, f_elbow, E_in, W = self._receiver.latest
        self.latest, self.received = Packet(X, V, F, f_elbow, E_in, W, sent), now
        return True

    @property
    def accepted(self) -> int:
        return self._receiver.accepted

    def stale(self, now: float, after: float) -> bool:
        """No packet accepted for ``after`` [s] at ``now`` [s] (or none yet)."""
        return self.received is None or now - self.received > after

    @property
    def resyncs(self) -> int:
        """How often a restarted sender was followed again."""
        return self._receiver.resyncs

    @property
    def rejected(self) -> dict[str, int]:
        """Rejections by reason (only those that happened)."""
        return dict(self._receiver.rejected)


def same(a: Packet, b: Packet) -> bool:
    """The two packets carry the same values (the link's round trip is exact)."""
    pairs = ((a.X, b.X), (a.V, b.V), (a.F, b.F), (a.f_elbow, b.f_elbow), (a.E_in, b.E_in))
    return all(np.array_equal(x, y) for x, y in pairs)


class UdpLink:
    """One side of the link over UDP (the hardware path: a force-feedback master in its own
    process or machine): sends this side's packets to ``remote`` (host, port) from a socket
    bound to ``local``, and takes the other side's from it, non-blocking. ``side``: the
    direction this side sends (MASTER_TO_SLAVE from the master)."""

    MAX_PER_POLL = 16  # datagrams read per poll (the rest wait for the next)

    def __init__(self, side: int, initial: Packet, local: tuple[str, int] = ("127.0.0.1", 0),
                 remote: tuple[str, int] | None = None, connect: bool = False,
                 limits: dict | None = None, network=None) -> None:  # fmt: skip
        """``connect``: the socket connected to ``remote`` (it then receives only the remote's
        datagrams: what the C++ host's bilateral link needs); ``limits``: :class:`LinkEnd`'s;
        ``network``: a :class:`telesar.bilateral.channel.Network` emulated at this end for both
        directions (its packets held back before the socket, the other's after it: a live run
        over a delayed, jittered, lossy link for lab experiments), times the ones given to
        :meth:`send` and :meth:`poll`."""
        if side not in (MASTER_TO_SLAVE, SLAVE_TO_MASTER):
            raise ValueError(f"side must be {MASTER_TO_SLAVE} or {SLAVE_TO_MASTER}, got {side!r}")
        if connect and remote is None:
            raise ValueError("connect=True needs the remote address")
        import socket

        self.side, self.remote, self.seq, self.limits = side, remote, 0, dict(limits or {})
        # The emulated network: this side's direction out, the other's in.
        self._out = self._in = None
        if network is not None:
            channels = network.channels()  # (master to slave, slave to master)
            self._out, self._in = channels[side], channels[1 - side]
        self.refused = 0  # sends the socket refused
        self.end = LinkEnd(1 - side, initial, self.limits)  # it receives the other direction
        self._socket = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        try:
            self._socket.bind(local)
            if connect:
                self._socket.connect(remote)
        except OSError as error:
            self._socket.close()
            where = f"{local}" + (f" to {remote}" if connect else "")
            raise OSError(f"cannot open the bilateral link on {where}: {error}") from error
        self._socket.setblocking(False)
        self.address = self._socket.getsockname()
        self.strangers = 0  # datagrams dropped that came before the socket was connected
        if connect:
            self._drop_strangers()

    def connect(self, remote: tuple[str, int]) -> None:
        """From now on the socket talks to ``remote`` (host, port) only (sends to it, receives
        only its datagrams); what anyone sent before is dropped, unread."""
        try:
            self._socket.connect(remote)
        except OSError as error:
            raise OSError(f"cannot connect the bilateral link to {remote}: {error}") from error
        self.remote = remote
        self._drop_strangers()

    def _drop_strangers(self) -> None:
        """Empties the socket's queue: a connected socket filters what comes from now on, but
        what came between bind and connect, from any sender, is still queued."""
        while True:
            try:
                self._socket.recv(2048)
            except (BlockingIOError, InterruptedError, ConnectionRefusedError):
                return
            self.strangers += 1

    def send(self, timestamp: float, packet: Packet) -> int:
        """This period's packet to the remote side (the sequence numbered from 1), at
        ``timestamp`` [s]; how many datagrams went on the wire (with an emulated network: those
        due by then, none or several)."""
        if self.remote is None:
            raise ValueError("no remote address to send to: give remote=(host, port)")
        self.seq = (self.seq + 1) & 0xFFFFFFFF
        datagram = encode(self.side, self.seq, timestamp, packet)
        if self._out is None:
            self._wire(datagram)
            return 1
        self._out.send(datagram, timestamp)
        count = 0
        while (due := self._out.receive(timestamp)) is not None:
            self._wire(due)
            count += 1
        return count

    def _wire(self, datagram: bytes) -> None:
        try:
            self._socket.sendto(datagram, self.remote)
        except ConnectionRefusedError:
            self.refused += 1  # an earlier datagram found nobody listening (ICMP)

    def poll(self, now: float = 0.0) -> Packet:
        """Reads the waiting datagrams (received at ``now`` [s]); the newest accepted packet (or
        the initial one)."""
        for _ in range(self.MAX_PER_POLL):
            try:
                datagram = self._socket.recv(2048)
            except (BlockingIOError, InterruptedError, ConnectionRefusedError):
                break  # refused: an ICMP error of an earlier send (nobody listening yet)
            if self._in is None:
                self.end.receive(datagram, now)
            else:
                self._in.send(datagram, now)
        if self._in is not None:
            deliver(self._in, now, self.end)
        return self.end.latest

    def wait(self, timeout: float = 1.0) -> None:
        """Blocks until a datagram waits, at most ``timeout`` [s] (TimeoutError). Lockstep: after
        the other side sent over loopback, before this side polls, so every run is the same."""
        import select

        if not select.select([self._socket], [], [], timeout)[0]:
            raise TimeoutError(f"no bilateral link datagram arrived on {self.address} within "
                               f"{timeout:g} s")  # fmt: skip

    def fileno(self) -> int:
        """The socket's descriptor (the C++ host reads and sends on it)."""
        return self._socket.fileno()

    def close(self) -> None:
        self._socket.close()

    def __enter__(self) -> UdpLink:
        return self

    def __exit__(self, *exc) -> None:
        self.close()
