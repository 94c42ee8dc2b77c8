"""The bundled MJCF models (see README.md in this folder for every number): their paths and
keyframes are :mod:`telesar.data`'s, here too; the robots made of them in
:mod:`telesar.models.robots`."""

from telesar.data import (
    ARM_XML,
    MODELS_DIR,
    REDUNDANT_JOINT,
    SCENE_XML,
    keyframe,
    redundant_joint,
)

__all__ = ["ARM_XML", "MODELS_DIR", "REDUNDANT_JOINT", "SCENE_XML", "keyframe", "redundant_joint"]
