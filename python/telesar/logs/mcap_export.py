"""``telesar log export --mcap``: a run log as an MCAP file for Foxglove and the ROS 2 tools.

One JSON-encoded channel per kind of message, each with its JSON schema (schema encoding
"jsonschema", message encoding "json", as Foxglove reads them), one message per tick, log
time = the run's t [ns]. Non-finite values (the Python host's io) are written as null.

=============  ===========  ==========================================================
topic          schema       fields (units)
=============  ===========  ==========================================================
/joint_state   JointState   t [s], q [rad], qd [rad/s], tau, tau_measured [N m] (dof,)
/tool_pose     ToolPose     t, p_WT (tool), p_WT0 (target) [m] (3,), in W
/wrench        Wrench       t, force [N], torque [N m] (3,): F_ext_WT, in W about T
/command       Command      t, tau [N m] (dof,), p_WT0 [m] (3,): what the loop commanded
/faults        Faults       t, state, active, latched (fault names), feedback/sensor age
/timing        Timing       t, lateness, work, io [s]
/link          Link         teleop: t, p_master [m] (3,) in W, link_accepted, link_rejected;
                            bilateral: F_master [N] (3,), E_in, E_in_master [J] (2,)
=============  ===========  ==========================================================

A metadata record ``telesar.run`` holds the comment lines of the log: version, command,
sim, host, gains, config, control_rate, safety (JSON texts where a value is a dict).

A bilateral CSV (``telesar bilateral``) exports as /master_pose and /slave_pose (p_W [m]),
/forces (F_h, F_e [N]), /energy (E_port [J]) and /swivel (operator, estimated, slave [rad]).
"""

from __future__ import annotations

import json
import math
from datetime import datetime, timezone
from pathlib import Path

import numpy as np
from mcap.writer import Writer

from telesar.hw.cpp_host import fault_names
from telesar.logs import STATES, Log

NUMBER = {"type": ["number", "null"]}


def _array(n: int | None = None, unit: str = "") -> dict:
    """The JSON schema of an array of numbers, of length n if given."""
    schema = {"type": "array", "items": NUMBER, "description": unit}
    return schema | ({"minItems": n, "maxItems": n} if n else {})


def _link_schema(names: tuple[str, ...]) -> dict:
    """The /link topic's properties: what a teleop run log's link columns hold."""
    out = {"p_master": _array(3, "m"), "link_accepted": NUMBER, "link_rejected": NUMBER}
    if "F_master_x" in names:
        out |= {"F_master": _array(3, "N"), "E_in": _array(2, "J"), "E_in_master": _array(2, "J")}
    return out


def schemas(dof: int, names: tuple[str, ...] = ()) -> dict[str, tuple[str, dict]]:
    """topic -> (schema name, properties) of the exported channels; a teleop run log's
    columns (``names``) add /link."""
    link = {"/link": ("telesar.Link", _link_schema(names))} if "p_master_x" in names else {}
    return _schemas(dof) | link


def _schemas(dof: int) -> dict[str, tuple[str, dict]]:
    names = {"type": "array", "items": {"type": "string"}}
    return {
        "/joint_state": ("telesar.JointState", {
            "q": _array(dof, "rad"), "qd": _array(dof, "rad/s"), "tau": _array(dof, "N m"),
            "tau_measured": _array(dof, "N m")}),
        "/tool_pose": ("telesar.ToolPose", {"p_WT": _array(3, "m"), "p_WT0": _array(3, "m")}),
        "/wrench": ("telesar.Wrench", {"force": _array(3, "N"), "torque": _array(3, "N m")}),
        "/command": ("telesar.Command", {"tau": _array(dof, "N m"), "p_WT0": _array(3, "m")}),
        "/faults": ("telesar.Faults", {
            "state": {"type": "string", "enum": list(STATES)}, "active": names,
            "latched": names, "feedback_age": NUMBER, "sensor_age": NUMBER}),
        "/timing": ("telesar.Timing", {"lateness": NUMBER, "work": NUMBER, "io": NUMBER}),
    }  # fmt: skip


LINK_FIELDS = {
    "p_master": [f"p_master_{a}" for a in "xyz"], "link_accepted": "link_accepted",
    "link_rejected": "link_rejected", "F_master": [f"F_master_{a}" for a in "xyz"],
    "E_in": ["E_in_t", "E_in_r"], "E_in_master": ["E_in_master_t", "E_in_master_r"],
}  # fmt: skip


def _columns(dof: int) -> dict[str, list[str]]:
    """field -> the log's columns it is made of (an array field) or its column (a number)."""
    fields = {name: [f"{name}{i}" for i in range(dof)] for name in ("q", "qd", "tau")}
    fields["tau_measured"] = [f"tau_measured{i}" for i in range(dof)]
    fields |= {p: [f"{p}_{a}" for a in "xyz"] for p in ("p_WT", "p_WT0")}
    fields["force"] = [f"F_ext_WT_{c}" for c in ("fx", "fy", "fz")]
    fields["torque"] = [f"F_ext_WT_{c}" for c in ("tx", "ty", "tz")]
    return fields


def _values(log: Log, columns: list[str] | str) -> list:
    """Per tick, the columns' values (a list per tick, or a number); non-finite as None."""
    x = np.column_stack([log.data[c] for c in np.atleast_1d(columns)]).tolist()
    rows = [[v if math.isfinite(v) else None for v in row] for row in x]
    return rows if isinstance(columns, list) else [row[0] for row in rows]


def _messages(log: Log):
    """Per tick, topic -> its message (a dict)."""
    fields = {k: _values(log, cols) for k, cols in _columns(log.dof).items()}
    fields |= {c: _values(log, c) for c in ("t", "lateness", "work", "io")}
    fields |= {c: _values(log, c) for c in ("feedback_age", "sensor_age")}
    topics = {
        "/joint_state": ("q", "qd", "tau", "tau_measured"), "/tool_pose": ("p_WT", "p_WT0"),
        "/wrench": ("force", "torque"), "/command": ("tau", "p_WT0"),
        "/faults": ("feedback_age", "sensor_age"), "/timing": ("lateness", "work", "io"),
    }  # fmt: skip
    d = log.data
    link = tuple(_link_schema(d.dtype.names)) if "p_master_x" in d.dtype.names else ()
    fields |= {f: _values(log, LINK_FIELDS[f]) for f in link}
    if link:
        topics["/link"] = link
    for k in range(len(d)):
        messages = {
            topic: {"t": fields["t"][k]} | {f: fields[f][k] for f in names}
            for topic, names in topics.items()
        }
        messages["/faults"] |= {
            "state": STATES[int(d["state"][k])],
            "active": fault_names(int(d["active"][k])),
            "latched": fault_names(int(d["latched"][k])),
        }
        yield messages


def metadata(log: Log) -> dict[str, str]:
    """The ``telesar.run`` metadata record: the log's comment lines as texts (dicts as JSON),
    its file name, rows and modification time (UTC, ISO 8601: the end of the run, the log
    holds no start time)."""
    record = {k: json.dumps(v) if isinstance(v, dict) else str(v) for k, v in log.meta.items()}
    modified = datetime.fromtimestamp(log.path.stat().st_mtime, timezone.utc).isoformat()
    return record | {"log": log.path.name, "ticks": str(len(log.data)), "log_modified": modified}


def bilateral_layout(log: Log) -> dict[str, tuple[str, dict[str, list[str] | str]]]:
    """A bilateral CSV's topics: topic -> (schema name, field -> its columns or column)."""
    xyz = lambda p: [f"{p}_{a}" for a in "xyz"]  # noqa: E731
    layout = {
        "/master_pose": ("telesar.HandlePosition", {"p_W": xyz("xm")}),
        "/slave_pose": ("telesar.ToolPosition", {"p_W": xyz("xs")}),
        "/forces": ("telesar.BilateralForces", {"F_h": xyz("fh"), "F_e": xyz("fe")}),
    }
    names = log.data.dtype.names
    if "E_port" in names:
        layout["/energy"] = ("telesar.PortEnergy", {"E_port": "E_port"})
    if "swivel_slave" in names:
        swivels = {k: f"swivel_{k}" for k in ("operator", "estimated", "slave")}
        layout["/swivel"] = ("telesar.Swivel", swivels)
    return layout


UNITS = {"p_W": "m", "F_h": "N", "F_e": "N", "E_port": "J"}  # [rad] the swivels


def _bilateral(log: Log) -> tuple[dict, object]:
    """The schemas and the per-tick messages of a bilateral CSV."""
    layout = bilateral_layout(log)
    topics = {
        topic: (name, {f: _array(3, UNITS[f]) if isinstance(c, list) else NUMBER
                       for f, c in fields.items()})
        for topic, (name, fields) in layout.items()
    }  # fmt: skip
    values = {(topic, f): _values(log, c) for topic, (_, fields) in layout.items()
              for f, c in fields.items()}  # fmt: skip
    t = _values(log, "t")

    def messages():
        for k in range(len(log.data)):
            yield {topic: {"t": t[k]} | {f: values[(topic, f)][k] for f in fields}
                   for topic, (_, fields) in layout.items()}  # fmt: skip

    return topics, messages()


def export_mcap(log: Log, path: Path | str) -> dict[str, int]:
    """Writes ``log`` (a run log or a bilateral CSV) to the MCAP file ``path``; returns
    topic -> messages."""
    if log.kind not in ("run", "bilateral"):
        raise ValueError(f"export needs a run log of `telesar hw --log` or a bilateral CSV, "
                         f"got a {log.kind} CSV")  # fmt: skip
    t = log.data["t"]
    bad = np.flatnonzero(~(np.isfinite(t) & (t >= 0)))
    if bad.size:
        k = int(bad[0])
        raise ValueError(f"t must be finite and >= 0 s (an MCAP log time), got {t[k]} at row {k}")
    if log.kind == "run":
        topics, messages = schemas(log.dof, log.data.dtype.names), _messages(log)
    else:
        topics, messages = _bilateral(log)
    counts = dict.fromkeys(topics, 0)
    with open(path, "wb") as f:
        writer = Writer(f)
        writer.start(profile="", library=f"telesar {log.meta.get('version', '')}".strip())
        channels = {}
        for topic, (name, properties) in topics.items():
            schema = {"title": name, "type": "object", "properties": {"t": NUMBER} | properties}
            sid = writer.register_schema(name, "jsonschema", json.dumps(schema).encode())
            channels[topic] = writer.register_channel(topic, "json", sid)
        # One message per tick on every channel, stamped with the run's time t.
        for k, tick in enumerate(messages):
            stamp = int(round(float(t[k]) * 1e9))
            for topic, message in tick.items():
                data = json.dumps(message, allow_nan=False).encode()
                writer.add_message(channels[topic], stamp, data, stamp, sequence=k)
                counts[topic] += 1
        writer.add_metadata("telesar.run", metadata(log))
        writer.finish()
    return counts
