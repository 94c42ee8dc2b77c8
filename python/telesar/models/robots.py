"""The arms telesar's experiments run on: the bundled TELESAR-layout arm, each arm of OpenArm
(:mod:`telesar.models.openarm`) and any MJCF arm a user brings (:meth:`Robot.from_model`). A
:class:`Robot` gives the plant, the redundant joint (the paper's PD joint), the Fig. 4 posture,
the swivel geometry and where the master's frame sits in its world."""

from __future__ import annotations

import os
from collections.abc import Callable
from dataclasses import dataclass
from functools import partial

import mujoco
import numpy as np

from telesar.models import REDUNDANT_JOINT, SCENE_XML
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
        from telesar.models import redundant_joint as named_joint

        path = os.fspath(path)
        joint = redundant_joint if redundant_joint is not None else named_joint(path)
        scene = path if base_body is None else partial(_below_base, path, tool_site, base_body)
        return cls(path, scene, joint, tool_site, posture, side)

    def plant(self, profile: str = "ideal", control_rate: float = 1000.0):
        """A :class:`telesar.sim.MujocoArm` of the arm at its Fig. 4 posture (published servo
        actuators run as motors of their force range: the plant's UserWarning says so)."""
        from telesar.sim import MujocoArm

        scene = self.scene if isinstance(self.scene, str) else self.scene()
        plant = MujocoArm(profile, control_rate, xml=scene, tool_site=self.tool_site)
        if self.redundant_joint not in plant.arm.joint_names:
            raise ValueError(
                f"{self.name}: the redundant joint '{self.redundant_joint}' is not a joint of "
                f"the arm {plant.arm.joint_names}"
            )
        plant.reset(self.q0(plant))
        return plant

    def q0(self, plant) -> np.ndarray:
        """(dof,) [rad] the Fig. 4 posture (the keyframe ``posture`` of the plant's model)."""
        key = mujoco.mj_name2id(plant.model, mujoco.mjtObj.mjOBJ_KEY, self.posture)
        if key < 0:
            raise ValueError(f"{self.name}: no keyframe '{self.posture}' (the start posture)")
        return plant.model.key_qpos[key].copy()

    def geometry(self, plant):
        """The swivel geometry (:class:`telesar.teleop.swivel.ArmGeometry`) of the plant's arm:
        the model's ``elbow`` and ``wrist`` sites where it has both, else from the joint axes."""
        from telesar.model import ArmModel
        from telesar.teleop.swivel import ArmGeometry

        sites = [
            mujoco.mj_name2id(plant.model, mujoco.mjtObj.mjOBJ_SITE, s) for s in ("elbow", "wrist")
        ]
        if min(sites) >= 0:
            points = (ArmModel.from_mujoco(plant.model, s) for s in ("elbow", "wrist"))
            return ArmGeometry(plant.arm, *points)
        return ArmGeometry.from_axes(plant.arm)

    def master_calibration(self, plant) -> np.ndarray:
        """(4, 4) the master's frame (origin at the operator's shoulder) in the slave's world:
        :attr:`master_frame`'s rule at the Fig. 4 postures of both arms."""
        from telesar.teleop.master import shoulder_frame
        from telesar.teleop.operator import operator_hand

        if self.master_frame == "shoulder":
            return shoulder_frame(plant.arm)
        X_slave, X_operator = plant.arm.tool_pose(self.q0(plant)), operator_hand(self.side)
        C = np.eye(4)
        C[:3, :3] = X_slave[:3, :3] @ X_operator[:3, :3].T
        C[:3, 3] = X_slave[:3, 3] - C[:3, :3] @ X_operator[:3, 3]
        return C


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
