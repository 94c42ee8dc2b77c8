"""The plant of a robot description (:class:`telesar.models.robots.Robot`): its scene as a
:class:`telesar.sim.MujocoArm`, at its Fig. 4 posture."""

from __future__ import annotations

from telesar.models.robots import Robot
from telesar.sim.plant import MujocoArm


def robot_plant(robot: Robot, profile: str = "ideal", control_rate: float = 1000.0) -> MujocoArm:
    """A MujocoArm of ``robot`` at its Fig. 4 posture, in ``profile``, ticked at
    ``control_rate`` [Hz] (published servo actuators run as motors of their force range: the
    plant's UserWarning says so); ValueError if its redundant joint is not one of the arm's."""
    scene = robot.scene if isinstance(robot.scene, str) else robot.scene()
    plant = MujocoArm(profile, control_rate, xml=scene, tool_site=robot.tool_site)
    if robot.redundant_joint not in plant.arm.joint_names:
        raise ValueError(
            f"{robot.name}: the redundant joint '{robot.redundant_joint}' is not a joint of "
            f"the arm {plant.arm.joint_names}"
        )
    plant.reset(robot.q0(plant))
    return plant
