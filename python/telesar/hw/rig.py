"""Opening the arm for hardware commands: real CAN buses, or simulated drives (``--sim``)."""

from __future__ import annotations

import contextlib
from pathlib import Path

from telesar.hw.can_arm import CanArm
from telesar.hw.config import load_config
from telesar.models import keyframe
from telesar.sim.plant import MujocoArm


@contextlib.contextmanager
def open_arm(
    config_path: Path | str,
    sim: bool = False,
    interface: str | None = None,
    channel: str | None = None,
    profile: str = "ideal",
):
    """Yields (CanArm enabled, the MuJoCo plant or None). With ``sim`` the drives are
    simulated on virtual buses around a MuJoCo arm at the Fig. 4 posture."""
    plant = MujocoArm(profile)
    config = load_config(config_path, plant.arm)
    rig = None
    if sim:
        from telesar.hw.drive_sim import SimulatedArm

        plant.reset(keyframe("fig4"))
        rig = SimulatedArm(config, plant).start()
        arm = CanArm(config, plant.arm, plant.wrist_sensor, "virtual", rig.channels)
    else:
        channels = {name: channel for name in config.buses} if channel else None
        arm = CanArm(config, plant.arm, plant.wrist_sensor, interface, channels)
    try:
        arm.enable()
        yield arm, plant if sim else None
    finally:
        with contextlib.suppress(Exception):
            arm.stop()
        arm.close()
        if rig is not None:
            rig.close()


@contextlib.contextmanager
def hil_backend(plant: MujocoArm, robot_config=None):
    """The arm a controller talks to: the plant itself, or (with a robot configuration)
    an enabled CanArm on simulated drives moving that plant."""
    if robot_config is None:
        yield plant
        return
    from telesar.hw.drive_sim import SimulatedArm

    rig = SimulatedArm(robot_config, plant).start()
    arm = CanArm(robot_config, plant.arm, plant.wrist_sensor, "virtual", rig.channels)
    try:
        arm.enable()
        yield arm
    finally:
        arm.close()
        rig.close()
