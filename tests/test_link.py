"""The bilateral link's packets (telesar.bilateral.link, telesar/bilateral_link.hpp): the
documented layout read with Python's struct and zlib, every rejection by its reason."""

from __future__ import annotations

import struct
import zlib

import numpy as np
import pytest

import telesar
from telesar.bilateral.control import Packet
from telesar.bilateral.link import MASTER_TO_SLAVE, PACKET_SIZE, SLAVE_TO_MASTER, LinkEnd, encode

LAYOUT = struct.Struct("<4sHHId3d4d6d6d3d2d6d")  # the documented fields before the CRC


def _packet(seed: int = 0) -> Packet:
    rng = np.random.default_rng(seed)
    X = telesar.load_arm().tool_pose(telesar.keyframe("fig4") + rng.normal(0, 0.3, 7))
    return Packet(X, rng.normal(size=6), rng.normal(size=6) * 10, rng.normal(size=3) * 9.81,
                  rng.uniform(0, 2, size=2), rng.normal(size=6))  # fmt: skip


def _with_crc(body: bytes) -> bytes:
    return body + struct.pack("<I", zlib.crc32(body))


def test_the_layout_is_the_documented_one_and_the_round_trip_exact():
    packet = _packet()
    raw = encode(SLAVE_TO_MASTER, 41, 1.25, packet)
    assert len(raw) == PACKET_SIZE == LAYOUT.size + 4
    magic, version, side, seq, t, *values = LAYOUT.unpack(raw[:-4])
    assert (magic, version, side, seq, t) == (b"TSBL", 4, SLAVE_TO_MASTER, 41, 1.25)
    assert struct.unpack("<I", raw[-4:])[0] == zlib.crc32(raw[:-4])
    np.testing.assert_array_equal(values[:3], packet.X[:3, 3])
    w = values[3:7]
    assert w[0] >= 0 and np.linalg.norm(w) == pytest.approx(1.0, abs=1e-15)
    np.testing.assert_array_equal(values[7:13], packet.V)
    np.testing.assert_array_equal(values[13:19], packet.F)
    np.testing.assert_array_equal(values[19:22], packet.f_elbow)
    np.testing.assert_array_equal(values[22:24], packet.E_in)
    np.testing.assert_array_equal(values[24:], packet.W)
    end = LinkEnd(SLAVE_TO_MASTER, _packet(1))
    assert end.receive(raw)
    np.testing.assert_allclose(end.latest.X, packet.X, atol=1e-15)
    np.testing.assert_array_equal(end.latest.V, packet.V)
    np.testing.assert_array_equal(end.latest.F, packet.F)
    np.testing.assert_array_equal(end.latest.f_elbow, packet.f_elbow)
    np.testing.assert_array_equal(end.latest.E_in, packet.E_in)
    np.testing.assert_array_equal(end.latest.W, packet.W)


def _fields(side=MASTER_TO_SLAVE, seq=0, quaternion=(1.0, 0, 0, 0), twist=0.0, elbow=0.0,
            energy=0.0, wave=0.0):  # fmt: skip
    return LAYOUT.pack(b"TSBL", 4, side, seq, 0.0, 0.4, -0.2, 1.1, *quaternion, *([twist] * 6),
                       *([0.0] * 6), *([elbow] * 3), *([energy] * 2), *([wave] * 6))  # fmt: skip


@pytest.mark.parametrize(
    ("datagram", "reason"),
    [
        (_with_crc(_fields())[:-1], "malformed"),  # one byte short
        (_with_crc(b"XSBL" + _fields()[4:]), "malformed"),
        (_with_crc(_fields()[:4] + struct.pack("<H", 3) + _fields()[6:]), "malformed"),  # version
        (_with_crc(_fields(side=7)), "malformed"),
        (_fields() + b"\x00\x00\x00\x00", "corrupt"),
        (_with_crc(_fields(twist=float("nan"))), "invalid"),
        (_with_crc(_fields(elbow=float("inf"))), "invalid"),
        (_with_crc(_fields(energy=float("nan"))), "invalid"),
        (_with_crc(_fields(wave=float("-inf"))), "invalid"),
        (_with_crc(_fields(quaternion=(0.9, 0, 0, 0))), "invalid"),
        (_with_crc(_fields(side=SLAVE_TO_MASTER)), "wrong_side"),
    ],
)
def test_bad_datagrams_are_rejected_by_reason(datagram, reason):
    end = LinkEnd(MASTER_TO_SLAVE, _packet())
    before = end.latest
    assert not end.receive(datagram)
    assert end.rejected == {reason: 1} and end.latest is before


def test_the_sequence_must_advance_and_may_wrap():
    end = LinkEnd(MASTER_TO_SLAVE, _packet())
    packet = _packet(2)
    assert end.receive(encode(MASTER_TO_SLAVE, 2**32 - 2, 0.0, packet))
    assert not end.receive(encode(MASTER_TO_SLAVE, 2**32 - 2, 0.0, packet))  # duplicate
    assert not end.receive(encode(MASTER_TO_SLAVE, 2**32 - 5, 0.0, packet))  # behind
    assert end.receive(encode(MASTER_TO_SLAVE, 1, 0.0, packet))  # after the u32 wraps
    assert end.accepted == 2 and end.rejected == {"duplicate": 1, "out_of_order": 1}


def test_a_restarted_sender_is_followed_again_after_packets_in_order():
    end = LinkEnd(MASTER_TO_SLAVE, _packet(), {"resync_after": 3})
    packet = _packet(2)
    assert end.receive(encode(MASTER_TO_SLAVE, 1000, 0.0, packet))
    taken = [end.receive(encode(MASTER_TO_SLAVE, seq, 0.0, packet)) for seq in (1, 2, 3, 4)]
    assert taken == [False, False, True, True]
    assert end.resyncs == 1 and end.rejected == {"out_of_order": 2}


def test_the_pose_limits_reject_by_reason():
    limits = {"workspace_centre": (0.4, -0.2, 1.1), "workspace_radius": 0.5, "max_jump": 0.1,
              "max_speed": 2.0}  # fmt: skip
    X = np.eye(4)
    X[:3, 3] = (0.4, -0.2, 1.1)
    end = LinkEnd(MASTER_TO_SLAVE, _packet(), limits)
    still = Packet(X, np.zeros(6), np.zeros(6))

    def moved(dx: float) -> Packet:
        Y = X.copy()
        Y[0, 3] += dx
        return Packet(Y, np.zeros(6), np.zeros(6))

    assert end.receive(encode(MASTER_TO_SLAVE, 1, 0.0, still))
    assert not end.receive(encode(MASTER_TO_SLAVE, 2, 0.001, moved(0.6)))  # outside
    assert not end.receive(encode(MASTER_TO_SLAVE, 3, 1.0, moved(0.15)))  # jump
    assert not end.receive(encode(MASTER_TO_SLAVE, 4, 0.011, moved(0.03)))  # 3 m/s
    assert end.receive(encode(MASTER_TO_SLAVE, 5, 0.021, moved(0.03)))  # 1.4 m/s
    assert end.rejected == {"outside": 1, "jump": 1, "speed": 1}
    for bad in ({"max_jump": 0.0}, {"max_speed": float("nan")}, {"resync_after": 0},
                {"workspace_centre": (0, 0, np.inf)}):  # fmt: skip
        with pytest.raises(ValueError):
            LinkEnd(MASTER_TO_SLAVE, _packet(), bad)
    with pytest.raises(ValueError, match="unknown link limit"):
        LinkEnd(MASTER_TO_SLAVE, _packet(), {"max_jmp": 1.0})


def test_bad_arguments_are_refused_at_the_boundary():
    packet = _packet()
    with pytest.raises(ValueError, match="side must be 0"):
        encode(2, 0, 0.0, packet)
    with pytest.raises(ValueError, match="V must have shape"):
        encode(0, 0, 0.0, Packet(packet.X, np.zeros(3), packet.F))
    with pytest.raises(ValueError, match="F must be finite"):
        encode(0, 0, 0.0, Packet(packet.X, packet.V, np.full(6, np.inf)))


def test_the_link_over_udp_between_two_processes_sockets():
    """Master and slave ends on loopback: each packet arrives, checked, in order; a stray
    datagram from elsewhere is rejected by reason, not taken."""
    import socket
    import time

    from telesar.bilateral.link import UdpLink

    start = _packet(3)
    with UdpLink(SLAVE_TO_MASTER, start) as slave, UdpLink(MASTER_TO_SLAVE, start) as master:
        slave.remote, master.remote = master.address, slave.address
        sent = [_packet(10 + k) for k in range(5)]
        for k, packet in enumerate(sent):
            master.send(0.001 * k, packet)
        with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as stray:
            stray.sendto(b"not a packet", slave.address)
        deadline = time.monotonic() + 2.0
        while slave.end.accepted + sum(slave.end.rejected.values()) < 6:
            slave.poll()
            assert time.monotonic() < deadline, "loopback datagrams did not arrive"
        assert slave.end.accepted == 5 and slave.end.rejected == {"malformed": 1}
        np.testing.assert_array_equal(slave.end.latest.F, sent[-1].F)
        slave.send(0.0, sent[0])
        deadline = time.monotonic() + 2.0
        while master.end.accepted < 1:
            master.poll()
            assert time.monotonic() < deadline
        np.testing.assert_array_equal(master.end.latest.V, sent[0].V)
    with pytest.raises(ValueError, match="side must be"):
        UdpLink(5, start)


def test_nothing_sent_before_the_link_is_connected_is_taken():
    """Datagrams queued between bind and connect, from anyone (a second master, an injector
    with a valid packet and F = 1e5 N), are dropped at connect; only the peer's come after."""
    import socket
    import time

    from telesar.bilateral.link import UdpLink

    start = _packet(3)
    forged = Packet(start.X, np.zeros(6), np.array([1e5, 0, 0, 0, 0, 0]))
    with UdpLink(SLAVE_TO_MASTER, start) as slave, UdpLink(MASTER_TO_SLAVE, start) as master:
        with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as stranger:
            for seq in range(1, 39):
                stranger.sendto(encode(MASTER_TO_SLAVE, seq, 0.0, forged), slave.address)
        master.remote = slave.address
        master.send(0.0, _packet(4))  # the peer's too, before the connection: not yet its peer
        # Loopback delivers within sendto: all 39 are queued now, before the connection.
        slave.connect(master.address)
        assert slave.strangers == 39
        assert slave.poll() is slave.end.latest and slave.end.accepted == 0
        sent = _packet(5)
        master.send(0.001, sent)
        deadline = time.monotonic() + 2.0
        while slave.end.accepted < 1:
            slave.poll()
            assert time.monotonic() < deadline
        np.testing.assert_array_equal(slave.end.latest.F, sent.F)


def test_the_link_api_refuses_by_name_and_takes_any_bytes_like():
    for seq in (-1, 2**32, 1.5, True):
        with pytest.raises(ValueError, match=r"seq must be an integer in \[0, 2\*\*32\)"):
            encode(MASTER_TO_SLAVE, seq, 0.0, _packet())
    end = LinkEnd(MASTER_TO_SLAVE, _packet())
    assert encode(MASTER_TO_SLAVE, np.int64(7), 0.0, _packet()) == encode(
        MASTER_TO_SLAVE, 7, 0.0, _packet()
    )  # any integer type
    with pytest.raises(ValueError, match="now must be a finite time"):
        end.receive(encode(MASTER_TO_SLAVE, 1, 0.0, _packet(1)), float("nan"))
    assert end.receive(memoryview(encode(MASTER_TO_SLAVE, 1, 0.0, _packet(1))))
    assert end.receive(bytearray(encode(MASTER_TO_SLAVE, 2, 0.001, _packet(2))), 0.001)
    with pytest.raises(TypeError, match="datagram must be bytes-like, got int"):
        end.receive(5)
