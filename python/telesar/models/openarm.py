"""One arm of OpenArm (Enactic's open 7-DOF human-layout arm) as a telesar plant, from its
published MJCF (PyPI ``openarm-mujoco`` 2.3.0, Apache-2.0; its v2 models).

:func:`openarm_spec` takes one arm of the bimanual robot (or of the cell, on its lifter),
every other joint locked (:func:`telesar.chain.locked_spec`: the other arm, the fingers at
their reference, which their coupling allows), and adds what the paper's controller reads and
OpenArm does not have: a wrist force/torque sensor between link 7 and the hand (site
``ft_sensor`` on a body ``hand`` at the flange, joint 7's frame), the tool site ``tool`` (the
published end-effector control point) on that hand, the redundant joint (joint 3, the upper
arm's yaw: the paper's layout) and the keyframe ``fig4`` (elbow bent 90 deg, the rest at 0).
"""

from __future__ import annotations

import math

import mujoco
import numpy as np

from telesar.chain import locked_spec
from telesar.optional import require

SIDES = ("left", "right")
FIG4_ELBOW = math.pi / 2  # [rad] joint 4 of the fig4 keyframe (its range is [0, 2.44] rad)


def _published(lifter: float | None) -> tuple[mujoco.MjSpec, str | None, dict]:
    """The published model: the bimanual robot, or the cell with its lifter locked at lifter [m]."""
    published = require("openarm_mujoco.v2")
    if lifter is None:
        return mujoco.MjSpec.from_file(published.openarm_bimanual_xml()), None, {}
    locked = {"openarm_lifter_joint": lifter}
    return mujoco.MjSpec.from_file(published.openarm_cell_xml()), "openarm_lifter_link", locked


def openarm_spec(side: str = "left", lifter: float | None = None) -> mujoco.MjSpec:
    """The ``side`` arm of OpenArm alone (nq = nv = nu = 7), with the wrist sensor, the tool
    site, the redundant joint and the fig4 keyframe; on the cell's lifter at ``lifter`` [m]
    (within [0, 0.3]) if given, else on the bimanual robot's stand."""
    if side not in SIDES:
        raise ValueError(f"side must be one of {SIDES}, got {side!r}")
    spec, base, locked = _published(lifter)
    spec = locked_spec(spec, f"{side}_ee_control_point", base, locked)
    # The hand beyond the wrist sensor: a body at the flange carrying the sensor and the tool.
    flange = spec.body(f"openarm_{side}_ee_base_link")
    control_point = spec.site(f"{side}_ee_control_point")
    hand = flange.add_body(name="hand")
    hand.add_site(name="ft_sensor", type=mujoco.mjtGeom.mjGEOM_CYLINDER, size=[0.03, 0.005, 0])
    hand.add_site(name="tool", pos=control_point.pos, quat=control_point.quat)
    spec.add_sensor(name="wrist_force", type=mujoco.mjtSensor.mjSENS_FORCE,
                    objtype=mujoco.mjtObj.mjOBJ_SITE, objname="ft_sensor")  # fmt: skip
    spec.add_sensor(name="wrist_torque", type=mujoco.mjtSensor.mjSENS_TORQUE,
                    objtype=mujoco.mjtObj.mjOBJ_SITE, objname="ft_sensor")  # fmt: skip
    # The paper's redundant joint and posture.
    spec.add_text(name="telesar_redundant_joint", data=f"openarm_{side}_joint3")
    qpos = np.zeros(7)
    qpos[3] = FIG4_ELBOW
    spec.add_key(name="fig4", qpos=qpos)
    return spec


def redundant_joint(side: str = "left") -> str:
    """OpenArm's redundant joint: joint 3, the upper arm's yaw."""
    return f"openarm_{side}_joint3"
