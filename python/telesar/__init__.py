"""telesar: impedance control of a 7-DOF anthropomorphic slave arm for teleexistence."""

from importlib import metadata as _metadata

from telesar import _mujoco_gl  # noqa: F401  (first: MuJoCo's back end)
from telesar._core import (
    FAULTS,
    MAX_DOF,
    ImpedanceStep,
    Link,
    SafetyLimits,
    SafetySupervisor,
    WristSensor,
)
from telesar.control import STRATEGIES, ImpedanceController
from telesar.data import ARM_XML, SCENE_XML, keyframe
from telesar.model import ArmModel, load_arm
from telesar.wrist_sensor import load_wrist_sensor, wrist_sensor_from_mujoco

__all__ = [
    "ARM_XML",
    "FAULTS",
    "MAX_DOF",
    "SCENE_XML",
    "STRATEGIES",
    "SafetyLimits",
    "SafetySupervisor",
    "ArmModel",
    "ImpedanceController",
    "ImpedanceStep",
    "Link",
    "WristSensor",
    "keyframe",
    "load_arm",
    "load_wrist_sensor",
    "wrist_sensor_from_mujoco",
]
__version__ = _metadata.version("telesar")  # one source: pyproject.toml
