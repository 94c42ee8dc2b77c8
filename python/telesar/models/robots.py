"""The arms telesar's experiments run on: the bundled TELESAR-layout arm, each arm of OpenArm
(:mod:`telesar.models.openarm`) and any MJCF arm a user brings (:meth:`Robot.from_model`). A
:class:`Robot` is a description: its scene, the redundant joint (the paper's PD joint), the Fig. 4
posture and the rule of the master's frame. What is built of it lives with what builds it: the
plant (:func:`telesar.sim.robot_plant`), the swivel geometry
(:func:`telesar.teleop.swivel.plant_geometry`), the master's calibration
(:func:`telesar.teleop.master.master_calibration`)."""

from __future__ import annotations

import os
from collections.abc import Callable
from dataclasses import dataclass
from functools import partial

import mujoco
import numpy as np

from telesar.data import REDUNDANT_JOINT, SCENE_XML
from telesar.optional import require


@dataclass(frozen=True)
class Robot:
    """``scene``: the MJCF path, or a function giving its MjSpec; the tool site, the redundant
    joint and the keyframe of the Fig. 4 posture in it. ``side``: which arm it is (the
    operator's and the master's arm in teleoperation). ``master_frame``: "shoulder", the
    master's origin at the slave's first link (the paper's arrangement, equal arms), or
    "hand", the operator's Fig. 4 hand pose onto the slave's (arms of other sizes)."""

    name: str
    scene: str | Callable[[], mujoco.MjSpec]
    redundant_joint: str
    tool_site: str = "tool"
    posture: str = "fig4"
    side: str = "right"
    master_frame: str = "hand"

    @classmethod
    def from_model(
        cls,
        path: str | os.PathLike,
        tool_site: str = "tool",
        base_body: str | None = None,
        redundant_joint: str | None = None,
        posture: str = "fig4",
        side: str = "right",
    ) -> Robot:
        """A user's MJCF arm: the chain below ``base_body`` to ``tool_site`` (every other
        joint locked at its reference), the redundant joint given or the MJCF's
        ``<text name="telesar_redundant_joint">``; it needs the keyframe ``posture`` and a
        wrist F/T sensor at site ``ft_sensor``."""
        from telesar.data import redundant_joint as named_joint

        path = os.fspath(path)
        joint = redundant_joint if redundant_joint is not None else named_joint(path)
        scene = path if base_body is None else partial(_below_base, path, tool_site, base_body)
        return cls(path, scene, joint, tool_site, posture, side)

    def q0(self, plant) -> np.ndarray:
        """(dof,) [rad] the Fig. 4 posture (the keyframe ``posture`` of the plant's model)."""
        key = mujoco.mj_name2id(plant.model, mujoco.mjtObj.mjOBJ_KEY, self.posture)
        if key < 0:
            raise ValueError(f"{self.name}: no keyframe '{self.posture}' (the start posture)")
        return plant.model.key_qpos[key].copy()


def _below_base(path: str, tool_site: str, base_body: str) -> mujoco.MjSpec:
    """The MJCF's chain below ``base_body`` to ``tool_site``, every other joint locked."""
    from telesar.chain import locked_spec

    return locked_spec(mujoco.MjSpec.from_file(path), tool_site, base_body, {})


def resolve(robot: Robot | str) -> Robot:
    """``robot`` itself, or the robot of that name (:func:`robot`)."""
    return robot if isinstance(robot, Robot) else globals()["robot"](robot)


def _openarm(side: str) -> Robot:
    from telesar.models.openarm import openarm_spec, redundant_joint

    require("openarm_mujoco")  # here, before a command starts work on a robot it cannot build
    scene = partial(openarm_spec, side)  # picklable: a sweep's worker processes build it too
    return Robot(f"openarm-{side}", scene, redundant_joint(side), side=side)


def robot(name: str) -> Robot:
    """The robot ``name``: "telesar" (the bundled arm), "openarm-left", "openarm-right"."""
    if name == "telesar":
        return Robot("telesar", str(SCENE_XML), REDUNDANT_JOINT, master_frame="shoulder")
    if name in ("openarm-left", "openarm-right"):
        return _openarm(name.split("-")[1])
    raise ValueError(f"unknown robot '{name}'; choose one of {list(ROBOTS)}")


ROBOTS = ("telesar", "openarm-left", "openarm-right")
