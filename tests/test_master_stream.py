"""The UDP master stream on loopback: packets, and every rejection the receiver makes."""

from __future__ import annotations

import socket
import time
import zlib

import numpy as np
import pytest

from telesar.hw.master_stream import PACKET_SIZE, MasterReceiver, MasterSender, encode

Q1 = (1.0, 0.0, 0.0, 0.0)
P = (0.2, -0.2, -0.3)  # [m] in the master frame (origin at the shoulder)
A = (0.0, 0.0, 9.81)


class FakeClock:
    def __init__(self) -> None:
        self.t = 0.0

    def __call__(self) -> float:
        return self.t


@pytest.fixture
def link():
    clock = FakeClock()
    receiver = MasterReceiver(("127.0.0.1", 0), clock=clock)
    raw = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    yield receiver, raw, clock
    receiver.close()
    raw.close()


def _deliver(receiver, raw, *packets):
    for p in packets:
        raw.sendto(p, receiver.address)
    deadline = time.monotonic() + 2.0
    expected = receiver.accepted + sum(receiver.rejected.values()) + len(packets)
    while receiver.accepted + sum(receiver.rejected.values()) < expected:
        receiver.poll()
        assert time.monotonic() < deadline, "datagrams lost on loopback"
    return receiver.latest


def test_packet_round_trip(link):
    receiver, raw, clock = link
    packet = encode(7, 1.5, P, Q1, A)
    assert len(packet) == PACKET_SIZE == 104
    assert int.from_bytes(packet[-4:], "little") == zlib.crc32(packet[:-4])  # zlib's CRC-32
    sample = _deliver(receiver, raw, packet)
    assert sample.seq == 7 and sample.timestamp == 1.5 and tuple(sample.position) == P


def test_receiver_rejects_and_says_why(link):
    receiver, raw, clock = link
    good = [encode(k, 0.01 * k, P, Q1, A) for k in range(1, 6)]
    assert _deliver(receiver, raw, good[0], good[1]).seq == 2
    corrupt = bytearray(good[2])
    corrupt[30] ^= 0xFF
    far = encode(10, 0.1, (P[0] + 0.6, P[1], P[2]), Q1, A)
    latest = _deliver(
        receiver, raw,
        good[1],  # duplicate
        good[0],  # out of order
        b"short",  # malformed
        b"XXXX" + good[2][4:],  # wrong magic
        bytes(corrupt),  # bad CRC
        encode(3, 0.03, (np.nan, 0, 0), Q1, A),  # non-finite
        encode(3, 0.03, P, (2.0, 0, 0, 0), A),  # not a unit quaternion
        far,  # 0.6 m jump
        good[4],
    )  # fmt: skip
    assert latest.seq == 5 and receiver.accepted == 3
    assert receiver.rejected == {"duplicate": 1, "out_of_order": 1, "malformed": 2, "corrupt": 1,
                                 "invalid": 2, "jump": 1}  # fmt: skip


def test_stale_when_the_stream_stops(link):
    receiver, raw, clock = link
    assert receiver.stale  # nothing yet
    _deliver(receiver, raw, encode(1, 0.0, P, Q1, A))
    clock.t = 0.04
    assert not receiver.stale
    clock.t = 0.06
    assert receiver.stale


def test_sender_to_receiver():
    receiver = MasterReceiver(("127.0.0.1", 0))
    sender = MasterSender(receiver.address)
    X = np.eye(4)
    X[:3, 3] = P
    try:
        for _ in range(3):
            sender.send(X, np.array(A))
        deadline = time.monotonic() + 2.0
        while receiver.accepted < 3:
            receiver.poll()
            assert time.monotonic() < deadline
        np.testing.assert_allclose(receiver.latest.position, P)
        np.testing.assert_allclose(receiver.latest.quaternion, Q1)
        assert receiver.latest.seq == 3 and not receiver.stale
    finally:
        sender.close()
        receiver.close()


def test_workspace_speed_wrap_restart_and_bounded_reads(link):
    receiver, raw, clock = link
    outside = (1.5, 0.0, 0.0)  # beyond the 1 m workspace: refused, even as the first pose
    assert _deliver(receiver, raw, encode(1, 0.0, outside, Q1, A)) is None
    assert receiver.rejected == {"outside": 1}
    # Near the u32 wrap, then across it: in order.
    top = 0xFFFFFFFE
    _deliver(receiver, raw, encode(top, 0.0, P, Q1, A), encode(top + 1, 0.001, P, Q1, A))
    assert _deliver(receiver, raw, encode(0, 0.002, P, Q1, A)).seq == 0
    # 10 mm in 1 ms is 10 m/s: faster than a hand (3 m/s); 2 mm in 1 ms is 2 m/s.
    fast = (P[0] + 0.01, P[1], P[2])
    slow = (P[0] + 0.002, P[1], P[2])
    _deliver(receiver, raw, encode(1, 0.003, fast, Q1, A))
    assert receiver.rejected["speed"] == 1
    assert _deliver(receiver, raw, encode(2, 0.003, slow, Q1, A)).seq == 2
    assert _deliver(receiver, raw, encode(5000, 0.004, slow, Q1, A)).seq == 5000
    # The master restarts: its sequence starts again; followed after 5 packets in order.
    restart = [encode(k, 0.01 * k, slow, Q1, A) for k in range(1, 7)]
    latest = _deliver(receiver, raw, *restart[:4])
    assert latest.seq == 5000 and receiver.rejected["out_of_order"] == 4
    latest = _deliver(receiver, raw, *restart[4:])
    assert receiver.resyncs == 1 and latest.seq == 6
    # A burst: at most max_per_poll datagrams are read per poll.
    for k in range(7, 7 + 40):
        raw.sendto(encode(k, 0.06 + 0.001 * k, slow, Q1, A), receiver.address)
    time.sleep(0.05)
    before = receiver.accepted
    receiver.poll()
    assert receiver.accepted - before == receiver.max_per_poll == 16


def test_bad_receiver_settings_are_refused():
    with pytest.raises(ValueError, match="max_speed must be finite and > 0"):
        MasterReceiver(("127.0.0.1", 0), max_speed=float("nan"))
    with pytest.raises(ValueError, match="stale_after must be finite"):
        MasterReceiver(("127.0.0.1", 0), stale_after=0.0)
    taken = MasterReceiver(("127.0.0.1", 0))
    try:
        with pytest.raises(OSError, match="cannot receive the master stream on"):
            MasterReceiver(taken.address)
    finally:
        taken.close()


def test_wait_returns_once_the_datagram_is_queued_and_times_out_clearly(link):
    receiver, raw, clock = link
    with pytest.raises(TimeoutError, match="no master datagram arrived"):
        receiver.wait(0.01)
    for seq in (1, 2, 3):  # lockstep: send, wait, read; every datagram read by its tick
        raw.sendto(encode(seq, 0.001 * seq, P, Q1, A), receiver.address)
        receiver.wait()
        assert receiver.poll().seq == seq


def test_the_sender_refuses_a_pose_of_another_shape_or_not_finite():
    sender = MasterSender(("127.0.0.1", 9))
    try:
        with pytest.raises(ValueError, match=r"X_hand must have shape \(4, 4\), got \(3, 3\)"):
            sender.send(np.eye(3), np.zeros(3))
        X = np.eye(4)
        X[0, 3] = np.nan
        with pytest.raises(ValueError, match="X_hand must be finite, got nan at flat index 3"):
            sender.send(X, np.zeros(3))
        with pytest.raises(ValueError, match=r"elbow_accel must have shape \(3,\)"):
            sender.send(np.eye(4), np.zeros(2))
        assert sender.seq == 0  # nothing sent
    finally:
        sender.close()
