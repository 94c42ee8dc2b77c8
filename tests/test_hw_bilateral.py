"""`telesar hw teleop --bilateral`: the C++ host on the bilateral link with a master at the
other end (telesar.bilateral.master_end), lockstep over loopback UDP and simulated drives."""

from __future__ import annotations

import contextlib
import socket
import time
from pathlib import Path

import numpy as np
import pytest

import telesar
from telesar.bilateral.link import MASTER_TO_SLAVE, SLAVE_TO_MASTER, UdpLink, encode
from telesar.bilateral.master_end import start_packet
from telesar.cli import main
from telesar.hw.config import ROBOT_TOML
from telesar.hw.runlog import load_log

CONFIG = str(ROBOT_TOML)
MOVE_START, MOVE_END = 1.5, 2.5  # [s] the first Fig. 7 move of the simulated operator


def _teleop(tmp_path, *extra: str) -> list[str]:
    return ["hw", "teleop", "--sim", "--config", CONFIG, "--port", "0", "--log",
            str(tmp_path / "run.csv"), *extra]  # fmt: skip


@pytest.mark.parametrize("architecture", ["impedance_bilateral", "force_reflecting"])
def test_the_slave_follows_a_master_over_the_link_and_answers_every_tick(tmp_path, capsys,
                                                                         architecture):  # fmt: skip
    assert main([*_teleop(tmp_path, "--duration", "3", "--bilateral", architecture)]) == 0
    out = capsys.readouterr().out
    assert "supervisor running, faults none" in out
    assert ("bilateral link: master packets accepted 3000, rejected none, resynchronised 0; "
            "slave packets sent 3000, not sent (non-finite) 0, refused 0") in out  # fmt: skip
    log = load_log(tmp_path / "run.csv")
    x = log["p_WT_x"]
    moved = x[log["t"] >= MOVE_END + 0.4].mean() - x[log["t"] < MOVE_START].mean()
    assert moved == pytest.approx(0.05, abs=0.5e-3)  # the operator's 5 cm move
    assert np.abs(log["p_WT_y"] - log["p_WT_y"][0]).max() < 1e-3


@pytest.mark.parametrize("host", ["cpp", "python"])
def test_a_teleop_run_log_carries_the_link(tmp_path, host):
    """The master's hand (the target once engaged: ENGAGE_TIME), the packets counted one per
    tick; bilateral adds the master's measured force and the energies put into the link, and
    `telesar log` reads them (summary, MCAP)."""
    from telesar.teleop.session import ENGAGE_TIME

    assert main([*_teleop(tmp_path, "--duration", "1.5", "--host", host)]) == 0
    log = load_log(tmp_path / "run.csv")
    xyz = lambda p: np.column_stack([log[f"{p}_{a}"] for a in "xyz"])  # noqa: E731
    engaged = log["t"] > ENGAGE_TIME + 0.01
    np.testing.assert_allclose(xyz("p_master")[engaged], xyz("p_WT0")[engaged], atol=1e-9)
    np.testing.assert_array_equal(log["link_accepted"], np.arange(1, len(log) + 1))
    assert not np.any(log["link_rejected"]) and "F_master_x" not in log.dtype.names
    if host == "python":
        return  # the bilateral link is the C++ host's
    assert main([*_teleop(tmp_path, "--duration", "2", "--bilateral", "--method", "tdpa",
                          "--overwrite")]) == 0  # fmt: skip
    log = load_log(tmp_path / "run.csv")
    assert np.all(np.isfinite(xyz("F_master"))) and log["link_accepted"][-1] == len(log)
    # TDPA: what each side put into the link never decreases; the master's arrives later.
    for column in ("E_in_t", "E_in_master_t"):
        assert np.all(np.diff(log[column]) >= -1e-12) and log[column][-1] > 0
    assert log["E_in_master_t"][-1] <= log["E_in_t"][-1] + 0.1  # [J] the same order
    mcap = tmp_path / "run.mcap"
    assert main(["log", "export", str(tmp_path / "run.csv"), "--mcap", str(mcap)]) == 0


def test_bad_bilateral_options_are_refused_with_what_to_do(tmp_path, capsys):
    base = ["hw", "teleop", "--config", CONFIG, "--port", "0", "--bilateral"]
    assert main(base) == 2
    assert "--master HOST:PORT" in capsys.readouterr().err
    assert main([*base, "--sim", "--host", "python"]) == 2
    assert "C++ host" in capsys.readouterr().err
    openarm = str(ROBOT_TOML.parent / "openarm.toml")
    assert main(["hw", "teleop", "--sim", "--config", openarm, "--port", "0", "--bilateral"]) == 2
    assert "robot 'telesar'" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        main([*base, "--master", "nohostport"])
    assert "HOST:PORT" in capsys.readouterr().err
    assert main([*base, "impedance_bilateral", "--sim", "--method", "wave"]) == 2
    assert "--bilateral force_reflecting" in capsys.readouterr().err


def test_the_slaves_link_takes_only_the_masters_datagrams():
    """Connected to the master: a stray sender's packets never reach the host's reader."""
    with UdpLink(SLAVE_TO_MASTER, start_packet()) as slave, \
            UdpLink(MASTER_TO_SLAVE, start_packet(), remote=slave.address) as master:  # fmt: skip
        slave.connect(master.address)
        X = np.eye(4)
        with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as stray:
            stray.sendto(encode(MASTER_TO_SLAVE, 7, 0.0, start_packet()), slave.address)
        master.send(0.0, start_packet().__class__(X, np.ones(6), np.zeros(6)))
        slave.wait()
        slave.poll()
        assert slave.end.accepted == 1 and slave.end.rejected == {}
        np.testing.assert_array_equal(slave.end.latest.V, np.ones(6))


def test_the_master_process_runs_a_device_against_a_slave(capsys):
    """`telesar hw master --sim` in real time against a stand-in slave that answers every
    packet: packets flow both ways, every one valid and in order (counts vary with the clock;
    nothing asserted of them but that they came)."""
    import threading

    from telesar.bilateral.control import Packet

    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as probe:
        probe.bind(("127.0.0.1", 0))
        port = probe.getsockname()[1]  # a free port for the master's end
    done = threading.Event()
    with UdpLink(SLAVE_TO_MASTER, start_packet()) as slave:
        slave.connect(("127.0.0.1", port))

        def answer() -> None:
            seen, start = 0, time.monotonic()
            while not done.is_set():
                with contextlib.suppress(TimeoutError):
                    slave.wait(0.05)
                latest = slave.poll()
                if slave.end.accepted > seen:
                    seen = slave.end.accepted
                    now = time.monotonic() - start  # stamped: the master bounds the speed
                    slave.send(now, Packet(latest.X, np.zeros(6), np.zeros(6)))

        thread = threading.Thread(target=answer, daemon=True)
        thread.start()
        argv = ["hw", "master", "--sim", "--slave", f"127.0.0.1:{slave.address[1]}", "--port",
                str(port), "--duration", "1"]  # fmt: skip
        try:
            assert main(argv) == 0
        finally:
            done.set()
            thread.join()
        assert slave.end.accepted > 0 and slave.end.rejected == {}
    out = capsys.readouterr().out
    assert "rejected none, resynchronised 0" in out


def test_a_device_that_is_not_a_master_device_is_refused(capsys):
    argv = ["hw", "master", "--slave", "127.0.0.1:47999", "--port", "0", "--device"]
    assert main([*argv, "telesar.models:REDUNDANT_JOINT"]) == 2
    assert "not a callable" in capsys.readouterr().err
    assert main([*argv, "telesar:load_arm"]) == 2  # an ArmModel
    assert "not a MasterDevice" in capsys.readouterr().err
    assert main([*argv, "telesar.no_such_module:x"]) == 2
    assert "No module named" in capsys.readouterr().err


@pytest.fixture(scope="module")
def wall_through_the_host():
    from telesar.bilateral.host_run import run_host

    return run_host("wall", "impedance_bilateral", "realistic", stiffness=10e3)


def test_the_wall_is_felt_through_the_cpp_host(wall_through_the_host):
    """The issue's wall targets on the hardware path: the C++ host on simulated CiA 402 drives,
    the master's end over loopback UDP, every packet of both directions taken."""
    from telesar.bilateral.metrics import metrics

    log, counts = wall_through_the_host
    n = len(log.t)
    assert counts == {"accepted": n, "resyncs": 0, "rejected": {}, "sent": n, "unsent": 0,
                      "send_failed": 0}  # fmt: skip
    m = metrics(log, "wall", "impedance_bilateral", "realistic")
    assert m["force_error_steady_rel"] <= 0.05
    assert m["contact_losses"] == 0 and m["stable"]
    assert m["perceived_stiffness_n_per_m"] == pytest.approx(10e3, rel=0.05)
    assert m["peak_contact_force_n"] == pytest.approx(10.0, abs=0.5)


def test_the_elbow_sets_the_slaves_yaw_through_the_cpp_host():
    """The operator's elbow accelerometer in the master's packets, the host's estimate and
    mapping: the slave's swivel follows the operator's first 30 degree swing."""
    from telesar.bilateral.host_run import run_host

    log, counts = run_host("elbow", "impedance_bilateral", "realistic", duration=4.0)
    assert counts["accepted"] == len(log.t) and counts["rejected"] == {}
    late = log.t >= 3.5  # the swing (1.5-2.5 s) done, the dwell
    assert np.degrees(log.operator_swivel[late]).mean() == pytest.approx(-30.0, abs=1e-9)
    error = np.degrees(log.slave_swivel[late] - log.operator_swivel[late])
    assert np.abs(error).max() < 3.0


def test_a_delayed_jittered_lossy_network_emulated_at_the_master(tmp_path, capsys):
    """--sim --bilateral over 200 ms round trip, 30 % jitter, 10 % loss at the simulated master's
    end: the host keeps running (its grace covers the delay), takes the newest packets and
    rejects the overtaken ones; lockstep and seeded, the same counts every run."""
    argv = _teleop(tmp_path, "--duration", "2", "--bilateral", "--delay", "0.2", "--jitter",
                   "0.3", "--loss", "0.1", "--overwrite")  # fmt: skip
    outs = []
    for _ in range(2):
        assert main(argv) == 0
        outs.append(capsys.readouterr().out)
    links = [out.split("bilateral link: ")[1] for out in outs]  # the timings differ, not these
    assert links[0] == links[1] and "supervisor running, faults none" in outs[0]
    link = links[0]
    accepted = int(link.split("master packets accepted ")[1].split(",")[0])
    assert 0 < accepted < 2000 * 0.9 and "out_of_order" in link
    real = ["hw", "teleop", "--config", CONFIG, "--port", "0", "--bilateral", "--master",
            "127.0.0.1:47999", "--delay", "0.1"]  # fmt: skip
    assert main(real) == 2
    assert "telesar hw master --delay" in capsys.readouterr().err


def test_the_emulated_network_holds_back_what_is_not_due():
    from telesar.bilateral.channel import Network

    with UdpLink(SLAVE_TO_MASTER, start_packet()) as slave, \
            UdpLink(MASTER_TO_SLAVE, start_packet(), remote=slave.address,
                    network=Network(rtt=0.02)) as master:  # fmt: skip
        sent = [master.send(k * 1e-3, start_packet()) for k in range(15)]
        assert sent == [0] * 10 + [1] * 5  # 10 ms one way: the first arrives at 10 ms
        slave.wait()
        while slave.end.accepted < 5:
            slave.poll()
        assert slave.end.rejected == {}


def test_tdpa_through_the_cpp_host_over_an_emulated_half_second_round_trip():
    """Force reflection on the 10 kN/m wall, 500 ms round trip emulated at the master's end, the
    passivity approach at both ports (the host's in C++): no energy generated beyond the
    sensors' noise (without it the same run generates 27 mJ: the session's test_stability_map),
    master and slave meet at the end, every packet that arrived taken."""
    from telesar.bilateral.channel import Network
    from telesar.bilateral.host_run import run_host
    from telesar.bilateral.stability import stable

    log, counts = run_host("wall", "force_reflecting", "realistic", stiffness=10e3,
                           network=Network(rtt=0.5), method="tdpa")  # fmt: skip
    verdict = stable(log.t, log.xm, log.xs, log.fh, log.fe, log.phases["hold"])
    assert verdict.stable and verdict.energy_generated_j < 1e-5  # [J]
    assert np.linalg.norm(log.xm[-1] - log.xs[-1]) < 1e-3  # [m]
    assert counts["rejected"] == {} and counts["accepted"] == len(log.t) - 250  # 250 ms late


def test_wave_variables_through_the_cpp_host_hold_the_stiff_wall_over_a_bad_network():
    """Force reflection with the stiff following slave (1.5 kN/m) on the 50 kN/m wall through
    100 ms, 30 % jitter and 10 % loss emulated at the master's end: unstable without control (the
    stability map's cell; through the host the supervisor stops it), held by wave variables on
    both ends (the host's in C++): passive, pressing, master and slave meet at the end."""
    from telesar.bilateral.channel import Network
    from telesar.bilateral.host_run import run_host
    from telesar.bilateral.stability import ENERGY_FLOOR, stable

    log, counts = run_host("wall", "force_reflecting", "realistic", stiffness=50e3,
                           network=Network(0.1, 0.3, 0.1), method="wave",
                           slave_stiffness=1500.0)  # fmt: skip
    verdict = stable(log.t, log.xm, log.xs, log.fh, log.fe, log.phases["hold"])
    assert verdict.stable and verdict.energy_generated_j < ENERGY_FLOOR  # [J]
    assert np.abs(log.fe).max() > 8.0  # [N] pressed
    assert np.linalg.norm(log.xm[-1] - log.xs[-1]) < 2e-3  # [m]
    # Reordered by the jitter: what came behind a newer packet was refused, nothing else.
    assert set(counts["rejected"]) == {"out_of_order"} and counts["accepted"] > 1000


def _free_ports(n: int) -> list[int]:
    with contextlib.ExitStack() as held:
        sockets = [held.enter_context(socket.socket(socket.AF_INET, socket.SOCK_DGRAM))
                   for _ in range(n)]  # fmt: skip
        for s in sockets:
            s.bind(("127.0.0.1", 0))
        return [s.getsockname()[1] for s in sockets]


def test_a_run_that_never_hears_its_master_fails_and_says_so(tmp_path, capsys):
    (dead,) = _free_ports(1)  # nobody sends from there
    argv = _teleop(tmp_path, "--duration", "0.3", "--bilateral", "force_reflecting", "--master",
                   f"127.0.0.1:{dead}")  # fmt: skip
    argv[argv.index("--sim") + 1 : argv.index("--sim") + 1] = ["wallclock"]
    assert main(argv) == 1
    out = capsys.readouterr().out
    assert "bilateral link: master packets accepted 0" in out
    assert "no packet of the master's came in the whole run (the bilateral link)" in out


def test_a_simulated_slave_takes_a_master_process_at_master(tmp_path, capsys):
    """The two-process set-up without hardware: `hw teleop --sim wallclock --master` talks to
    `telesar hw master --sim` in its own process (not to a simulated master of its own)."""
    import subprocess
    import sys

    # Lockstep has no clock that a master process could follow.
    assert main([*_teleop(tmp_path, "--bilateral", "--master", "127.0.0.1:9")]) == 2
    assert "--sim wallclock" in capsys.readouterr().err
    slave_port, master_port = _free_ports(2)
    master = subprocess.Popen(
        [sys.executable, "-m", "telesar", "hw", "master", "--sim", "--architecture",
         "force_reflecting", "--slave", f"127.0.0.1:{slave_port}", "--port", str(master_port),
         "--duration", "3"], stdout=subprocess.PIPE, text=True)  # fmt: skip
    _wait_bound(master_port, master)  # its link is open: it ticks from now on
    argv = _teleop(tmp_path, "--duration", "1", "--bilateral", "force_reflecting", "--master",
                   f"127.0.0.1:{master_port}")  # fmt: skip
    argv[argv.index("--sim") + 1 : argv.index("--sim") + 1] = ["wallclock"]
    argv[argv.index("--port") + 1] = str(slave_port)
    main(argv)  # its supervisor may stop it on a loaded machine: the link is what is tested
    out, _ = master.communicate(timeout=60)
    accepted = int(capsys.readouterr().out.split("master packets accepted ")[1].split(",")[0])
    assert accepted > 0  # the master process's packets reached the simulated slave
    assert master.returncode == 0, out  # and the slave's reached it ("accepted 0": exit 1)


def _wait_bound(port: int, process, timeout: float = 60.0) -> None:
    """Returns once a socket is bound to UDP ``port`` (Linux's /proc/net/udp: looked at, not
    probed by a bind that could take the port from ``process``)."""
    deadline = time.monotonic() + timeout
    while process.poll() is None and time.monotonic() < deadline:
        rows = Path("/proc/net/udp").read_text().splitlines()[1:]
        if any(int(row.split()[1].split(":")[1], 16) == port for row in rows):
            return
        time.sleep(0.01)
    raise AssertionError(f"the master process never opened port {port}")


def _master_against(schedule, duration: float) -> tuple[np.ndarray, np.ndarray, int]:
    """The simulated master (impedance_bilateral: coupled to the slave's pose) against a
    stand-in slave whose packet at t is ``schedule(t, X_start)`` (None: silent), lockstep over
    loopback: (torques (n, dof) [N m], handle positions (n, 3) [m], engagements)."""
    from telesar.bilateral.control import Packet
    from telesar.bilateral.master_end import simulated_master

    with UdpLink(SLAVE_TO_MASTER, start_packet()) as slave:
        end = simulated_master("impedance_bilateral", slave.address)
        slave.connect(end.address)
        taus, hands = [], []
        with end:
            for k in range(round(duration / end.dt)):
                t = k * end.dt
                X = schedule(t, end.X_start)
                if X is not None:
                    slave.send(t, Packet(X, np.zeros(6), np.zeros(6)))
                taus.append(end.tick(t))
                hands.append(end.device.arm.tool_pose(end.device.read().q)[:3, 3])
        return np.array(taus), np.array(hands), end.engagements


def _offset(X: np.ndarray, dy: float) -> np.ndarray:
    X = X.copy()
    X[1, 3] += dy
    return X


def test_a_slave_that_starts_late_or_comes_back_is_blended_in_at_the_master():
    """The slave's pose 5 cm off the handle, first seen 1.5 s into the master's run (longer than
    the engagement), lost for 0.3 s at 2.5 s and back 5 cm further: each time the coupling is
    blended in from the handle's own pose (before: the full coupling at once, 22 N m and the
    operator's hand pulled 31 mm in 300 ms)."""

    def schedule(t, X_start):
        if t < 1.5 or 2.5 <= t < 2.8:
            return None
        return _offset(X_start, 0.05 if t < 2.5 else 0.10)

    taus, hands, engagements = _master_against(schedule, 3.2)
    assert engagements == 2
    for start in (1.5, 2.8):  # lost once stale (0.1 s of silence), engaged at the next packet
        i = round(start / 1e-3)
        assert np.abs(taus[i : i + 300] - taus[i - 1]).max() < 6.0  # [N m]
        assert np.linalg.norm(hands[i + 300] - hands[i - 1]) < 0.010  # [m] in 300 ms


def test_an_implausible_slave_wrench_stops_the_master_which_holds_then_brakes(capsys):
    """A slave packet with a valid CRC and F = 1e5 N: the master's supervisor latches
    force_transient (the bound of what a slave, whose own supervisor stops at it, can report),
    the torque stays within the rate limit, and the handle is held, then braked."""
    from telesar.bilateral.control import Packet
    from telesar.bilateral.master_end import simulated_master

    with UdpLink(SLAVE_TO_MASTER, start_packet()) as slave:
        end = simulated_master("force_reflecting", slave.address)
        slave.connect(end.address)
        limits = end.supervisor.limits
        with end:
            taus, states = [], []
            for k in range(1500):
                t = k * end.dt
                F = np.array([1e5 if t >= 0.5 else 1.0, 0, 0, 0, 0, 0])
                slave.send(t, Packet(end.X_start, np.zeros(6), F))
                taus.append(end.tick(t))
                states.append(end.supervisor.state)
    taus = np.array(taus)
    i = states.index("controlled_stop")
    assert 500 <= i <= 502 and end.supervisor.events[0]["fault"] == "force_transient"
    assert states[-1] == "disabled"
    # Never the rendered 1e5 N: every step within the rate bound, from before the packet.
    steps = np.abs(np.diff(taus[: i + 1], axis=0)).max()
    assert steps <= limits.torque_rate_max * end.dt + 1e-9
    event = end.supervisor.events[0]
    assert event["value"] == 1e5 and event["limit"] == limits.force_transient


class _Armless:
    """Every member a MasterDevice has, but the model: None (a device not set up)."""

    arm, wrist_sensor, side, dt = None, None, "right", 1e-3

    def read(self): ...
    def write(self, tau): ...
    def enable(self): ...
    def brake(self): ...
    def elbow_accel(self): ...


class _Periodless(_Armless):
    arm, dt = telesar.load_arm(), float("nan")


def armless_master() -> _Armless:
    return _Armless()


def periodless_master() -> _Periodless:
    return _Periodless()


def test_a_device_without_a_model_or_period_is_refused_by_name(capsys):
    argv = ["hw", "master", "--slave", "127.0.0.1:47999", "--port", "0", "--device"]
    assert main([*argv, "test_hw_bilateral:armless_master"]) == 2
    err = capsys.readouterr().err
    assert "its arm is a NoneType, not an ArmModel" in err and "Traceback" not in err
    assert main([*argv, "test_hw_bilateral:periodless_master"]) == 2
    assert "its dt must be a control period > 0 s, got nan" in capsys.readouterr().err
