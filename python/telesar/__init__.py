"""telesar: impedance control of a 7-DOF anthropomorphic slave arm for teleexistence."""

from telesar._core import MAX_DOF, Link
from telesar.model import ArmModel, load_arm
from telesar.models import ARM_XML, SCENE_XML, keyframe

__all__ = ["ARM_XML", "MAX_DOF", "SCENE_XML", "ArmModel", "Link", "keyframe", "load_arm"]
__version__ = "0.1.0"
