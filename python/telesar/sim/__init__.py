"""MuJoCo simulation of the slave arm: physics profiles, the plant, the human hand, the loop."""

from telesar._core import SensorModel
from telesar.arm import ArmReading
from telesar.sim import rollout  # noqa: E402  (needs MujocoArm)
from telesar.sim.guard import Snapshot
from telesar.sim.human import PushingHand
from telesar.sim.loop import ClosedLoop
from telesar.sim.plant import MujocoArm
from telesar.sim.profiles import Profile, apply_profile, get_profile, load_profiles
from telesar.sim.robot import robot_plant

__all__ = [
    "robot_plant",
    "ArmReading",
    "ClosedLoop",
    "MujocoArm",
    "Profile",
    "PushingHand",
    "SensorModel",
    "Snapshot",
    "apply_profile",
    "get_profile",
    "load_profiles",
    "rollout",
]
