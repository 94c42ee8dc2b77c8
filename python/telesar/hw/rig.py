"""Opening the arm for hardware commands: real CAN buses, or simulated drives (``sim``)."""

from __future__ import annotations

import contextlib
from pathlib import Path

from telesar.hw.can_arm import CanArm
from telesar.hw.config import RobotConfig, load_config
from telesar.models import keyframe
from telesar.sim.plant import MujocoArm


@contextlib.contextmanager
def simulated(config: RobotConfig, plant: MujocoArm, mode: str = "lockstep"):
    """Yields (CanArm, SimulatedArm): simulated drives moving ``plant`` and a host on them,
    not yet enabled. Lockstep: the host runs on the drives' simulated clock and never waits
    for frames (they are all there): every run gives the same numbers."""
    from telesar.hw.drive_sim import SimulatedArm

    rig = SimulatedArm(config, plant, mode).start()
    if mode == "lockstep":
        arm = CanArm(
            config,
            plant.arm,
            plant.wrist_sensor,
            buses=rig.buses,
            clock=lambda: rig.time,
            feedback_timeout=0.0,
        )
    else:
        arm = CanArm(config, plant.arm, plant.wrist_sensor, "virtual", rig.channels)
    try:
        yield arm, rig
    finally:
        arm.close()
        rig.close()


@contextlib.contextmanager
def open_arm(
    config_path: Path | str,
    sim: str | None = None,
    interface: str | None = None,
    channel: str | None = None,
    profile: str = "ideal",
):
    """Yields (CanArm enabled, the MuJoCo plant or None, SimulatedArm or None). With ``sim``
    ("lockstep" or "wallclock") the drives are simulated around a MuJoCo arm at the Fig. 4
    posture. On the way out the drives are braked, never left with zero torque."""
    plant = MujocoArm(profile)
    config = load_config(config_path, plant.arm)
    with contextlib.ExitStack() as stack:
        if sim:
            plant.reset(keyframe("fig4"))
            arm, rig = stack.enter_context(simulated(config, plant, sim))
        else:
            channels = {name: channel for name in config.buses} if channel else None
            arm, rig = CanArm(config, plant.arm, plant.wrist_sensor, interface, channels), None
            stack.callback(arm.close)
        arm.enable()
        try:
            yield arm, (plant if sim else None), rig
        finally:
            with contextlib.suppress(Exception):
                if arm.enabled:
                    arm.brake()


@contextlib.contextmanager
def hil_backend(plant: MujocoArm, robot_config=None):
    """The arm a controller talks to: the plant itself, or (with a robot configuration)
    an enabled CanArm on lockstep simulated drives moving that plant."""
    if robot_config is None:
        yield plant
        return
    with simulated(robot_config, plant) as (arm, _):
        arm.enable()
        yield arm
