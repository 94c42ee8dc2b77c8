"""The wrist force/torque sensor of an MJCF arm, for external-wrench estimation.

MuJoCo's ``force``/``torque`` sensors on a site report the wrench that the
site body's parent exerts on the site body's subtree, in the site frame,
the torque about the site. Everything in that subtree (the hand) is beyond
the sensor; it must be rigid (no joints) and carry the tool site.
"""

from __future__ import annotations

import mujoco
import numpy as np

import telesar._core as _core
from telesar.data import ARM_XML
from telesar.mjcf import (
    Inertia,
    body_inertia,
    jointed_ancestor,
    name,
    pose_between,
    site_id,
    site_pose,
)


def _subtree(m: mujoco.MjModel, root: int) -> list[int]:
    """Bodies of the subtree rooted at ``root`` (MuJoCo orders parents before children)."""
    bodies = [root]
    for b in range(root + 1, m.nbody):
        if int(m.body_parentid[b]) in bodies:
            bodies.append(b)
    return bodies


def wrist_sensor_from_mujoco(
    m: mujoco.MjModel, sensor_site: str = "ft_sensor", tool_site: str = "tool"
) -> _core.WristSensor:
    """The sensor on ``sensor_site``: its pose on the tool link and the hand beyond it."""
    site = site_id(m, sensor_site)
    hand = int(m.site_bodyid[site])
    bodies = _subtree(m, hand)
    moving = [name(m, mujoco.mjtObj.mjOBJ_BODY, b) for b in bodies if m.body_jntnum[b]]
    if moving:
        raise ValueError(f"bodies beyond sensor site '{sensor_site}' have joints: {moving}")
    tool_body = int(m.site_bodyid[site_id(m, tool_site)])
    if tool_body not in bodies:
        raise ValueError(f"tool site '{tool_site}' is not beyond sensor site '{sensor_site}'")
    link_body = jointed_ancestor(m, hand)
    if link_body == 0:
        raise ValueError(f"sensor site '{sensor_site}' is not moved by any joint")

    # Sensor pose in the link frame, and the hand's inertia in sensor axes.
    X_BS = pose_between(m, link_body, hand) @ site_pose(m, site)
    X_SH = np.linalg.inv(site_pose(m, site))  # hand body frame in the sensor frame
    inertia = Inertia()
    for b in bodies:
        inertia.add(*body_inertia(m, b, X_SH @ pose_between(m, hand, b)))
    sensor = _core.WristSensor()
    sensor.X_BS = X_BS
    sensor.hand_mass = inertia.mass
    sensor.hand_com_S = inertia.com
    sensor.hand_I_com_S = inertia.inertia
    return sensor


def sensor_slices(m: mujoco.MjModel, sensor_site: str = "ft_sensor") -> tuple[slice, slice]:
    """Where the force and torque of ``sensor_site`` lie in ``MjData.sensordata``."""
    site = site_id(m, sensor_site)
    kinds = {
        int(mujoco.mjtSensor.mjSENS_FORCE): "force",
        int(mujoco.mjtSensor.mjSENS_TORQUE): "torque",
    }
    found = {}
    for i in range(m.nsensor):
        on_site = m.sensor_objtype[i] == mujoco.mjtObj.mjOBJ_SITE and m.sensor_objid[i] == site
        if on_site and int(m.sensor_type[i]) in kinds:
            adr = int(m.sensor_adr[i])
            found[kinds[int(m.sensor_type[i])]] = slice(adr, adr + 3)
    missing = [k for k in ("force", "torque") if k not in found]
    if missing:
        raise ValueError(f"site '{sensor_site}' has no {' or '.join(missing)} sensor")
    return found["force"], found["torque"]


def load_wrist_sensor() -> _core.WristSensor:
    """The wrist sensor of the bundled arm (site ``ft_sensor``)."""
    return wrist_sensor_from_mujoco(mujoco.MjModel.from_xml_path(str(ARM_XML)))
