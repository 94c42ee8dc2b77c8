"""`telesar log summary | plot | export` on a lockstep-sim run log and the experiments' CSVs."""

from __future__ import annotations

import json

import numpy as np
import pytest
from mcap.reader import make_reader

import telesar.commands.hw as hw_cli
from telesar.cli import build_parser, main
from telesar.hw.runlog import load_log
from telesar.logs import open_log

TOPICS = {
    "/joint_state": "telesar.JointState", "/tool_pose": "telesar.ToolPose",
    "/wrench": "telesar.Wrench", "/command": "telesar.Command", "/faults": "telesar.Faults",
    "/timing": "telesar.Timing",
}  # fmt: skip


@pytest.fixture(scope="module")
def run_log(tmp_path_factory):
    """A 0.3 s `hw impedance` run log (lockstep simulated drives, 300 ticks)."""
    path = tmp_path_factory.mktemp("logs") / "impedance.csv"
    argv = ["hw", "impedance", "--sim", "--duration", "0.3", "--log", str(path)]
    assert main(argv) == 0
    return path


def _summary(capsys, path) -> dict:
    assert main(["log", "summary", str(path), "--json"]) == 0
    return json.loads(capsys.readouterr().out)


def test_summary_of_a_run_log(run_log, capsys):
    data = load_log(run_log)
    s = _summary(capsys, run_log)
    assert s["kind"] == "run" and s["command"] == "hw impedance" and s["ticks"] == len(data)
    assert s["duration_s"] == pytest.approx(0.3) and s["faults"] == []
    assert s["state_final"] == "running"
    # Tracking: the tool's distance to its target, as the log's columns give it.
    error = np.linalg.norm([data[f"p_WT_{a}"] - data[f"p_WT0_{a}"] for a in "xyz"], axis=0)
    assert s["tracking_max_mm"] == pytest.approx(1e3 * error.max())
    assert s["work_p50_us"] == pytest.approx(1e6 * np.median(data["work"]))
    assert s["late_ticks"] == 0
    assert main(["log", "summary", str(run_log)]) == 0
    table = capsys.readouterr().out
    assert "ticks" in table and " 300" in table and "faults (first latched)" in table
    assert "lateness p99.9" in table and " us" in table and " mm" in table


def test_summary_json_goes_to_stdout_alone_or_into_a_file(run_log, tmp_path, capsys):
    s = _summary(capsys, run_log)  # --json alone: the object alone on stdout
    into = tmp_path / "summary.json"
    assert main(["log", "summary", str(run_log), "--json", str(into)]) == 0
    out = capsys.readouterr().out
    assert "run log" in out and f"wrote {into}" in out  # the table, then where the JSON went
    assert json.loads(into.read_text()) == s
    assert main(["log", "summary", str(run_log), "--json", str(into)]) == 2  # never replaced
    assert "exists: choose another or --overwrite" in capsys.readouterr().err


def test_summary_names_when_a_fault_latched(tmp_path, capsys):
    path = tmp_path / "stop.csv"
    argv = ["hw", "impedance", "--sim", "--duration", "0.3", "--log", str(path)]

    def drill(k, arm, rig, loop):
        if k == 100:
            rig.emergency("elbow")

    assert hw_cli.run(build_parser().parse_args(argv), drill) == 1
    capsys.readouterr()
    s = _summary(capsys, path)
    assert s["faults"][0] == {"fault": "emergency", "tick": 100, "t_s": pytest.approx(0.1)}
    assert s["state_final"] != "running"
    assert main(["log", "summary", str(path)]) == 0
    assert "emergency at tick 100 (0.100 s)" in capsys.readouterr().out


def test_plot_writes_the_figures(run_log, tmp_path, capsys):
    out = tmp_path / "figures"
    assert main(["log", "plot", str(run_log), "--out", str(out)]) == 0
    names = ["tracking", "torques", "wrench", "supervisor", "timing"]
    for name in names:
        assert (out / f"{name}.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert "wrote tracking.png" in capsys.readouterr().out


def test_export_reads_back_with_the_mcap_reader(run_log, tmp_path, capsys):
    path = tmp_path / "run.mcap"
    assert main(["log", "export", str(run_log), "--mcap", str(path)]) == 0
    assert "6 channels, 1800 messages" in capsys.readouterr().out
    data = load_log(run_log)
    with open(path, "rb") as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        channels = {c.topic: c for c in summary.channels.values()}
        assert {t: summary.schemas[c.schema_id].name for t, c in channels.items()} == TOPICS
        assert {c.message_encoding for c in channels.values()} == {"json"}
        assert {s.encoding for s in summary.schemas.values()} == {"jsonschema"}
        joint_schema = json.loads(summary.schemas[channels["/joint_state"].schema_id].data)
        assert joint_schema["properties"]["q"]["maxItems"] == 7
        counts = summary.statistics.channel_message_counts
        assert {t: counts[c.id] for t, c in channels.items()} == dict.fromkeys(TOPICS, len(data))
        # Tick 150's messages hold the log's values, stamped with its t [ns].
        k = 150
        messages = {}
        for _, channel, message in reader.iter_messages(log_time_order=True):
            if message.sequence == k:
                messages[channel.topic] = (message.log_time, json.loads(message.data))
        assert {stamp for stamp, _ in messages.values()} == {round(data["t"][k] * 1e9)}
        joints = messages["/joint_state"][1]
        assert joints["q"] == [data[f"q{i}"][k] for i in range(7)]
        assert joints["tau_measured"] == [data[f"tau_measured{i}"][k] for i in range(7)]
        assert messages["/wrench"][1]["force"][2] == data["F_ext_WT_fz"][k]
        assert messages["/faults"][1] | {"t": 0} == {
            "t": 0, "state": "running", "active": [], "latched": [],
            "feedback_age": data["feedback_age"][k], "sensor_age": data["sensor_age"][k],
        }  # fmt: skip
        assert messages["/timing"][1]["work"] == data["work"][k]
        (record,) = list(reader.iter_metadata())
    assert record.name == "telesar.run"
    meta = record.metadata
    assert meta["version"] == "0.1.0" and meta["command"] == "hw impedance"
    assert json.loads(meta["gains"]) == {"Md": 1.5, "Bd": 30, "Kd": 300}
    assert meta["control_rate"] == "1000.0" and meta["config"].endswith("telesar.toml")
    assert json.loads(meta["safety"])["force_transient"] == 280 and meta["ticks"] == "300"
    assert meta["start"].endswith("+00:00")  # when the run began (UTC), from the log


def test_experiment_csvs_are_summarised_and_plotted(tmp_path, capsys):
    fig5 = tmp_path / "fig5_x_Bd30_ideal.csv"
    fig5.write_text("t,x_measured,x_theory\n0,0.001,0\n0.5,0.003,0.002\n1,0.002,0.006\n")
    s = _summary(capsys, fig5)
    assert s["kind"] == "fig5" and s["samples"] == 3 and s["duration_s"] == 1
    assert s["tracking_max_mm"] == pytest.approx(4)
    assert s["tracking_rms_mm"] == pytest.approx(np.sqrt((1 + 1 + 16) / 3))
    fig7 = tmp_path / "fig7_ideal_paper.csv"
    fig7.write_text("t,x_master,x_slave,error\n0,0,0,0\n1,0.1,0.098,-0.002\n")
    assert _summary(capsys, fig7)["tracking_max_mm"] == pytest.approx(2)
    # Rows without a target give no tracking figure (rather than a NaN one).
    fig7.write_text("t,x_master,x_slave,error\n0,nan,0,nan\n")
    s = _summary(capsys, fig7)
    assert "tracking_max_mm" not in s and s["duration_s"] == 0
    assert main(["log", "plot", str(fig7), "--out", str(tmp_path / "f7")]) == 0
    assert (tmp_path / "f7" / "tracking.png").is_file()
    # Only a run log has the channels of an MCAP export.
    assert main(["log", "export", str(fig5), "--mcap", str(tmp_path / "x.mcap")]) == 2
    err = capsys.readouterr().err
    assert "export needs a run log of `telesar hw --log` or a bilateral CSV, got a fig5 CSV" in err


def test_unknown_and_torn_files_are_refused(run_log, tmp_path, capsys):
    text = run_log.read_text()
    cases = {
        "unknown.csv": ("t,a,b\n1,2,3\n", "is neither a run log of `telesar hw --log`"),
        "header_only.csv": (text[: text.index("\n0,") + 1], "has a header line but no data line"),
        "torn_header.csv": (text[: text.index("t,wall") + 20], "has no header line"),
        "broken.csv": (text.replace("\n0.1,", "\n0.1,x", 1), "data line 101 must hold 50 numbers"),
        "binary.csv": (None, "is not a text CSV"),
        "nan_t.csv": (text.replace("\n0.1,", "\nnan,", 1), "t must be finite and >= 0 s"),
    }
    for name, (content, message) in cases.items():
        path = tmp_path / name
        if content is None:
            path.write_bytes(b"\x89PNG\r\n\x1a\n\xff\xfe\n")
        else:
            path.write_text(content)
        argv = ["log", "summary", str(path)]
        if name == "nan_t.csv":
            argv = ["log", "export", str(path), "--mcap", str(tmp_path / "n.mcap")]
        assert main(argv) == 2, name
        err = capsys.readouterr().err
        assert err.startswith("telesar log: ") and message in err, (name, err)
    # A torn last line (the writer killed inside it) is dropped: the ticks before it remain.
    torn = tmp_path / "torn_last.csv"
    torn.write_text(text[:-10])
    assert _summary(capsys, torn)["ticks"] == 299
    with pytest.raises(SystemExit) as exit_info:
        main(["log", "summary", str(tmp_path / "missing.csv")])
    assert exit_info.value.code == 2


def test_a_device_or_a_pipe_is_refused_not_read_without_end(tmp_path):
    import os

    with pytest.raises(ValueError, match="'/dev/zero' is not a regular file"):
        open_log("/dev/zero")
    fifo = tmp_path / "fifo.csv"
    os.mkfifo(fifo)
    with pytest.raises(ValueError, match="is not a regular file"):
        open_log(fifo)  # opening a FIFO for reading would block until a writer came
    with pytest.raises(ValueError, match="does not exist"):
        open_log(tmp_path / "none.csv")
    # The command line says so too; a huge file without a line is refused at its first MiB.
    with pytest.raises(SystemExit):
        build_parser().parse_args(["log", "summary", "/dev/zero"])
    big = tmp_path / "zeros.csv"
    with open(big, "wb") as f:
        f.truncate(64 * 2**20)  # sparse: 64 MiB of zeros, no newline
    with pytest.raises(ValueError, match="has no header line in its first 1 MiB"):
        open_log(big)


def test_a_log_naming_no_rate_is_refused_by_name(run_log, tmp_path):
    text = run_log.read_text().replace(" control_rate 1000 Hz", " control_rate fast Hz", 1)
    (tmp_path / "fast.csv").write_text(text)
    with pytest.raises(ValueError, match="its control_rate comment is 'fast': a rate is > 0 Hz"):
        open_log(tmp_path / "fast.csv")


def _edited_log(run_log, tmp_path, edit) -> str:
    lines = run_log.read_text().splitlines(keepends=True)
    path = tmp_path / "edited.csv"
    path.write_text("".join(edit(lines)))
    return str(path)


def test_a_state_out_of_range_or_a_bad_rate_is_refused_by_name(run_log, tmp_path, capsys):
    header = next(ln for ln in run_log.read_text().splitlines() if not ln.startswith("#"))
    column = header.split(",").index("state")

    def state_minus_one(lines):
        data = [k for k, ln in enumerate(lines) if not ln.startswith("#")][1:]
        fields = lines[data[5]].split(",")
        fields[column] = "-1"
        lines[data[5]] = ",".join(fields)
        return lines

    bad_state = _edited_log(run_log, tmp_path, state_minus_one)
    for command in (["summary", bad_state], ["export", bad_state, "--mcap", str(tmp_path / "x")]):
        assert main(["log", *command]) == 2
        err = capsys.readouterr().err
        assert "column state is -1 at data line 6: a supervisor state is 0" in err, err
    bad_rate = _edited_log(run_log, tmp_path, lambda lines: [
        ln.replace("control_rate 1000 Hz", "control_rate -1000 Hz") for ln in lines])  # fmt: skip
    assert main(["log", "summary", bad_rate]) == 2
    assert "its control_rate comment is -1000.0: a rate is > 0 Hz" in capsys.readouterr().err


def test_the_duration_is_the_span_of_the_log_not_rows_times_period(run_log, tmp_path, capsys):
    # Rows lost (as a full ring drops records): the span is still the run's.
    def drop_rows(lines):
        data = [k for k, ln in enumerate(lines) if not ln.startswith("#")][1:]
        dropped = set(data[100:150])
        return [ln for k, ln in enumerate(lines) if k not in dropped]

    summary = _summary(capsys, _edited_log(run_log, tmp_path, drop_rows))
    assert summary["ticks"] == 250 and summary["duration_s"] == pytest.approx(0.3)


def test_a_bilateral_csv_is_a_log_summarised_plotted_and_exported(tmp_path, capsys):
    """`telesar bilateral`'s CSV: its numbers are the run's metrics, its figures and MCAP
    channels are written; one of an older layout (no energy, no swivels) is read too."""
    from telesar.bilateral.metrics import metrics
    from telesar.bilateral.session import run
    from telesar.experiments.bilateral import _write_csv

    log = run("wall", "force_reflecting", stiffness=10e3, engine="cpp")
    path = tmp_path / "bilateral_wall_force_reflecting_ideal.csv"
    _write_csv(log, path)
    m = metrics(log, "wall", "force_reflecting", "ideal")
    s = _summary(capsys, path)
    assert s["kind"] == "bilateral" and s["samples"] == len(log.t)
    assert s["tracking_max_mm"] == pytest.approx(1e3 * m["position_error_max_m"], rel=1e-6)
    assert s["energy_generated_mj"] == pytest.approx(1e3 * m["energy_generated_j"], abs=1e-9)
    swivel = np.degrees(np.sqrt(np.mean((log.slave_swivel - log.operator_swivel) ** 2)))
    assert s["swivel_error_rms_deg"] == pytest.approx(swivel, rel=1e-6)  # the whole run's
    assert s["contact_force_max_n"] == pytest.approx(np.linalg.norm(log.fe, axis=1).max(), rel=1e-6)
    assert main(["log", "plot", str(path), "--out", str(tmp_path / "png")]) == 0
    assert {p.name for p in (tmp_path / "png").iterdir()} == {"tracking.png", "forces.png"}
    mcap = tmp_path / "bilateral.mcap"
    assert main(["log", "export", str(path), "--mcap", str(mcap)]) == 0
    with open(mcap, "rb") as f:
        messages = [(c.topic, json.loads(m.data)) for _, c, m in make_reader(f).iter_messages()]
    forces = [m for topic, m in messages if topic == "/forces"]
    assert len(forces) == len(log.t)
    np.testing.assert_allclose(forces[-1]["F_e"], log.fe[-1], rtol=1e-8, atol=1e-12)
    # The columns of earlier files only: the energy computed from them, the same.
    older = tmp_path / "older.csv"
    lines = path.read_text().splitlines()
    older.write_text("\n".join(",".join(line.split(",")[:13]) for line in lines) + "\n")
    capsys.readouterr()
    again = _summary(capsys, older)
    assert again["energy_generated_mj"] == pytest.approx(s["energy_generated_mj"], abs=1e-6)
    assert "swivel_error_rms_deg" not in again
