"""The drives' wire codecs (telesar/protocol, one code for the Python drivers, the simulated
devices and the C++ host) against the formats' own layouts, and the two hosts' frames."""

from __future__ import annotations

import struct

import numpy as np
import pytest

from telesar import _core
from telesar.hw import damiao as dm

RNG = np.random.default_rng(11)


def test_cia402_pdos_against_struct():
    """RPDO1, TPDO1, TPDO2 as CiA 301 lays them out (little endian), read by struct."""
    for _ in range(200):
        cw = int(RNG.integers(0, 0x10000))
        nm = float(RNG.uniform(1e-3, 0.2)) * RNG.choice([-1, 1])
        tau = float(RNG.uniform(-40, 40))
        per_mille = int(np.clip(np.round(tau / nm), -32768, 32767))  # half to even, as numpy
        assert _core.cia402_rpdo1(cw, tau, nm) == struct.pack("<Hh", cw, per_mille)
        sw, raw = int(RNG.integers(0, 0x10000)), int(RNG.integers(-32768, 32768))
        assert _core.cia402_tpdo1(struct.pack("<Hh", sw, raw), nm) == (sw, raw * nm)
        assert _core.cia402_encode_tpdo1(sw, raw) == struct.pack("<Hh", sw, raw)
        pos, vel = (int(x) for x in RNG.integers(-(2**31), 2**31, 2))
        scale, speed, zero = RNG.uniform(-1e-4, 1e-4), RNG.uniform(-1e-3, 1e-3), RNG.uniform(-1, 1)
        q, qd = _core.cia402_tpdo2(struct.pack("<ii", pos, vel), scale, speed, zero)
        assert q == pos * scale + zero and qd == vel * speed
        assert _core.cia402_encode_tpdo2(pos, vel) == struct.pack("<ii", pos, vel)
    # Saturation at the int16 range, and ties to even as numpy rounds.
    assert _core.cia402_rpdo1(0x0F, 1e9, 0.01) == struct.pack("<Hh", 0x0F, 32767)
    assert _core.cia402_rpdo1(0x0F, -1e9, 0.01) == struct.pack("<Hh", 0x0F, -32768)
    assert _core.cia402_rpdo1(0x0F, 2.5, 1.0) == struct.pack("<Hh", 0x0F, 2)


def test_ft_frames_in_either_byte_order():
    for big, order in ((False, "<"), (True, ">")):
        counts = [int(c) for c in RNG.integers(-32768, 32768, 3)]
        data = struct.pack(order + "3h", *counts)
        assert _core.encode_ft_frame(counts, big) == data
        np.testing.assert_array_equal(_core.ft_frame(data, 0.01, big), np.array(counts) * 0.01)


def _mit_layout(pu, vu, kpu, kdu, tu) -> bytes:
    """The manual's command layout [M4310 p.7], written out from the table."""
    bits = pu << 48 | vu << 36 | kpu << 24 | kdu << 12 | tu
    return bits.to_bytes(8, "big")


def test_damiao_mit_against_the_manuals_layout():
    limits = dm.limits_for("DM-J4340-2EC")
    L = (limits.p_max, limits.v_max, limits.t_max)
    for _ in range(200):
        p, v = RNG.uniform(-L[0], L[0]), RNG.uniform(-L[1], L[1])
        kp, kd, tau = RNG.uniform(0, 500), RNG.uniform(0, 5), RNG.uniform(-L[2], L[2])
        codes = [int((x - lo) / (hi - lo) * ((1 << b) - 1))  # clamp, scale, truncate [OA]
                 for x, lo, hi, b in ((p, -L[0], L[0], 16), (v, -L[1], L[1], 12), (kp, 0, 500, 12),
                                      (kd, 0, 5, 12), (tau, -L[2], L[2], 12))]  # fmt: skip
        data = _core.damiao_encode_mit(p, v, kp, kd, tau, *L)
        assert data == _mit_layout(*codes)
        back = _core.damiao_decode_mit(data, *L)
        ranges = ((-L[0], L[0]), (-L[1], L[1]), (0, 500), (0, 5), (-L[2], L[2]))
        for x, b, (lo, hi), got in zip(codes, (16, 12, 12, 12, 12), ranges, back, strict=True):
            assert got == pytest.approx(x / ((1 << b) - 1) * (hi - lo) + lo, abs=1e-12)
        # The pure-torque command: the nearest grid point, half a step at most from tau.
        data = _core.damiao_encode_torque(tau, *L)
        tu = int(data[6] & 0xF) << 8 | data[7]
        assert abs(tu / 4095 * 2 * L[2] - L[2] - tau) <= L[2] / 4095 + 1e-12
        zero_p, zero_v = (int(0.5 * ((1 << b) - 1)) for b in (16, 12))  # p = v = 0, truncated
        assert data[:6] == _mit_layout(zero_p, zero_v, 0, 0, 0)[:6]


def test_damiao_feedback_against_the_manuals_layout():
    limits = dm.limits_for("DM-J8009-2EC")
    L = (limits.p_max, limits.v_max, limits.t_max)
    for _ in range(100):
        mid, state = int(RNG.integers(0, 16)), int(RNG.choice([0, 1, 8, 0xD]))
        pu, vu, tu = (
            int(RNG.integers(0, 65536)),
            int(RNG.integers(0, 4096)),
            int(RNG.integers(0, 4096)),
        )
        t_mos, t_rotor = (int(x) for x in RNG.integers(0, 256, 2))
        data = bytes([state << 4 | mid, pu >> 8, pu & 0xFF, vu >> 4, (vu & 0xF) << 4 | tu >> 8,
                      tu & 0xFF, t_mos, t_rotor])  # fmt: skip
        fb = dm.decode_feedback(data, limits)
        assert (fb.motor_id, fb.state, fb.t_mos, fb.t_rotor) == (mid, state, t_mos, t_rotor)
        assert fb.p == pytest.approx(pu / 65535 * 2 * L[0] - L[0], abs=1e-12)
        assert fb.v == pytest.approx(vu / 4095 * 2 * L[1] - L[1], abs=1e-12)
        assert fb.tau == pytest.approx(tu / 4095 * 2 * L[2] - L[2], abs=1e-12)


def test_bad_frames_and_values_are_refused_by_name():
    with pytest.raises(ValueError, match="TPDO1 has 4 data bytes, got 3"):
        _core.cia402_tpdo1(b"\0\0\0", 0.01)
    with pytest.raises(ValueError, match="TPDO2 has 8 data bytes"):
        _core.cia402_tpdo2(b"\0" * 7, 1.0, 1.0, 0.0)
    with pytest.raises(ValueError, match="controlword must be in"):
        _core.cia402_rpdo1(0x10000, 0.0, 0.01)
    with pytest.raises(ValueError, match="controlword must be in"):
        _core.cia402_rpdo1(2**62, 0.0, 0.01)
    with pytest.raises(ValueError, match="tau must be finite"):
        _core.cia402_rpdo1(0x0F, float("nan"), 0.01)
    with pytest.raises(ValueError, match="an F/T frame has 6 data bytes"):
        _core.ft_frame(b"\0" * 8, 0.01, False)
    with pytest.raises(ValueError, match="counts must be in"):
        _core.encode_ft_frame([0, 40000, 0], False)
    with pytest.raises(ValueError, match="a feedback frame has 8 data bytes"):
        _core.damiao_decode_feedback(b"\0" * 7, 12.5, 30.0, 10.0)
    with pytest.raises(ValueError, match="p_max, v_max and t_max must be finite and > 0"):
        _core.damiao_encode_torque(0.0, 12.5, 0.0, 10.0)
    with pytest.raises(ValueError, match="u must be in"):
        _core.damiao_uint_to_float(4096, -1.0, 1.0, 12)
    # The Python driver refuses what the motor would misread (the core clamps).
    limits = dm.limits_for("DM-J4310-2EC")
    with pytest.raises(ValueError, match="outside"):
        dm.encode_mit(0.0, 0.0, 0.0, 0.0, 11.0, limits)
    with pytest.raises(ValueError, match="outside"):
        dm.encode_torque(-10.5, limits)


# The CiA 402 state machine's statuswords (CiA 402-2, table 30: the bits under mask 0x6F) and
# whether each is a fault, and "operation enabled" (canopen's own decoding names them).
STATES = {0x00: "NOT READY TO SWITCH ON", 0x40: "SWITCH ON DISABLED", 0x21: "READY TO SWITCH ON",
          0x23: "SWITCHED ON", 0x27: "OPERATION ENABLED", 0x07: "QUICK STOP ACTIVE",
          0x0F: "FAULT REACTION ACTIVE", 0x08: "FAULT"}  # fmt: skip


def test_cia402_drive_faults_against_the_state_table():
    from canopen.profiles.p402 import State402

    for bits, name in STATES.items():
        for noise in (0x0000, 0x0010, 0x0200, 0x8000, 0x4410):  # voltage, remote, others
            sw = bits | noise
            decoded = next(n for n, (mask, value) in State402.SW_MASK.items() if sw & mask == value)
            assert decoded == name, (hex(sw), decoded)
            assert _core.cia402_drive_fault(sw, False) == ("FAULT" in name)
            assert _core.cia402_drive_fault(sw, True) == (name != "OPERATION ENABLED")


def test_damiao_drive_faults_and_the_controlword_sdo():
    for state in range(16):
        assert _core.damiao_drive_fault(state, False) == (state >= 0x8)
        assert _core.damiao_drive_fault(state, True) == (state != 0x1)
    # An expedited download of 2 bytes to 0x6040:00 (CiA 301), little endian.
    for cw in (0x0007, 0x000F, 0x0080):
        assert _core.cia402_controlword_sdo(cw) == struct.pack("<BHBH2x", 0x2B, 0x6040, 0, cw)
