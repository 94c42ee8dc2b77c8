"""``telesar hw master``: the master's end of bilateral teleoperation, in a process of its own.

Runs a :class:`telesar.bilateral.master_end.MasterEnd` in real time on a force-feedback master
(``--device MODULE:FACTORY``: a callable giving a
:class:`telesar.bilateral.device.MasterDevice`; or ``--sim``: the simulated master, its
operator doing the scenario's intended motion) linked over UDP to the slave's C++ host
(``telesar hw teleop --bilateral --master THIS_HOST:PORT``). Ends braked, with the link's
counts.
"""

from __future__ import annotations

import argparse
import importlib
import math

import telesar.commands.args as arg
from telesar.bilateral.control import ARCHITECTURES
from telesar.bilateral.scenarios import SCENARIOS


def add_parser(sub) -> None:
    """Adds ``master`` to the ``telesar hw`` commands."""
    p = sub.add_parser("master", help="the force-feedback master's end of --bilateral",
                       description=__doc__.split("\n\n")[0])  # fmt: skip
    p.add_argument("--slave", type=arg.address, required=True, metavar="HOST:PORT",
                   help="the slave's link address (its --bind and --port)")  # fmt: skip
    p.add_argument("--bind", default="127.0.0.1", help="address to receive the slave's packets on")
    p.add_argument("--port", type=arg.port, default=47001, help="UDP port of this end")
    p.add_argument("--architecture", choices=ARCHITECTURES, default="impedance_bilateral",
                   help="the bilateral architecture (the slave's --bilateral's)")  # fmt: skip
    p.add_argument("--duration", type=arg.positive_float, default=10.0, metavar="S",
                   help="[s] of control")  # fmt: skip
    device = p.add_mutually_exclusive_group(required=True)
    device.add_argument("--device", metavar="MODULE:FACTORY",
                        help="a callable returning the MasterDevice")  # fmt: skip
    device.add_argument("--sim", action="store_true", help="the simulated master")
    p.add_argument("--scenario", choices=SCENARIOS, default="free",
                   help="--sim: the operator's intended motion (in free space)")  # fmt: skip
    arg.network_options(p, "emulated at this end, both ways")
    from telesar.bilateral.passivity import METHODS

    p.add_argument(
        "--method",
        choices=METHODS,
        default="none",
        help="the delay's control at the master's port (the slave's --method's)",
    )
    p.add_argument("--playout", type=arg.nonnegative_float, metavar="S",
                   help="[s] --method wave: the jitter margin of the waves' playout (default: "
                   "3 ms plus the emulated network's spread)")  # fmt: skip
    p.set_defaults(func=run)


def _device(spec: str):
    """The MasterDevice of ``MODULE:FACTORY``; ValueError saying what is wrong."""
    from telesar.bilateral.device import MasterDevice

    module, sep, name = spec.partition(":")
    if not sep or not module or not name:
        raise ValueError(f"--device must be MODULE:FACTORY, got {spec!r}")
    try:
        factory = getattr(importlib.import_module(module), name)
    except (ImportError, AttributeError) as error:
        raise ValueError(f"--device {spec}: {error}") from None
    if not callable(factory):
        raise ValueError(f"--device {spec}: {name} is a {type(factory).__name__}, not a callable")
    device = factory()
    if not isinstance(device, MasterDevice):
        raise ValueError(f"--device {spec} gave a {type(device).__name__}, not a MasterDevice "
                         "(read, write, enable, brake, elbow_accel, arm, dt, wrist_sensor, "
                         "side)")  # fmt: skip
    return _checked(spec, device)


def _checked(spec: str, device):
    """``device`` if its model and period are usable (ValueError naming what is not)."""
    from telesar.model import ArmModel

    if not isinstance(device.arm, ArmModel):
        raise ValueError(f"--device {spec}: its arm is a {type(device.arm).__name__}, not an "
                         "ArmModel (the handle's model, in the slave's world)")  # fmt: skip
    dt = device.dt
    if isinstance(dt, bool) or not isinstance(dt, (int, float)) or not 0 < dt < math.inf:
        raise ValueError(f"--device {spec}: its dt must be a control period > 0 s, got {dt!r}")
    return device


def run(args: argparse.Namespace) -> int:
    """Runs the master's end for ``args.duration``; 0 if the slave's packets came."""
    from telesar.bilateral.channel import Network
    from telesar.bilateral.master_end import MasterEnd, simulated_master
    from telesar.hw.report import rejections

    local, network = (args.bind, args.port), Network(args.delay, args.jitter, args.loss)
    if args.sim:
        end = simulated_master(args.architecture, args.slave, args.scenario, local=local,
                               network=network, method=args.method,
                               playout=args.playout)  # fmt: skip
    else:
        end = MasterEnd(_device(args.device), args.architecture, args.slave, local,
                        network=network, method=args.method, playout=args.playout)  # fmt: skip
    with end:
        end.device.enable()
        end.run(args.duration)
        counts = end.link.end
        print(f"master ({args.architecture}): {end.ticks} ticks, {end.stale_ticks} without a "
              f"fresh slave packet; slave packets accepted {counts.accepted}, rejected "
              f"{rejections(counts.rejected)}, resynchronised {counts.resyncs}; sent "
              f"{end.link.seq}; supervisor {end.supervisor.state}, faults "
              f"{end.supervisor.latched or 'none'}")  # fmt: skip
    for event in end.supervisor.events:
        print(f"  {event['fault']} at {event['time']:.3f} s: {event['value']:.4g} (limit "
              f"{event['limit']:.4g})")  # fmt: skip
    return 0 if counts.accepted and end.supervisor.state == "running" else 1
