"""The bundled files' paths and the facts read from them: the arm's MJCF, its keyframes and
its redundant joint (telesar/models/README.md gives every number), and the Damiao motors' gear
ratios. Below every layer (docs/architecture.md): the core reads its models from here."""

from pathlib import Path

import mujoco
import numpy as np

MODELS_DIR = Path(__file__).resolve().parent / "models"  # the bundled MJCF files
ARM_XML = MODELS_DIR / "telesar_arm.xml"  # the 7-DOF slave arm
SCENE_XML = MODELS_DIR / "scene.xml"  # the arm with floor, light and camera


def keyframe(name: str, path: Path | str = ARM_XML) -> np.ndarray:
    """Joint angles (nq,) [rad] of the MJCF keyframe ``name`` (e.g. "fig4", "hanging")."""
    model = mujoco.MjModel.from_xml_path(str(path))
    key = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_KEY, name)
    if key < 0:
        names = [model.key(k).name for k in range(model.nkey)]
        raise ValueError(f"unknown keyframe '{name}'; the model has {names}")
    return model.key_qpos[key].copy()


def redundant_joint(path: Path | str = ARM_XML) -> str:
    """The arm's redundant joint (the paper's PD joint, driven by the elbow sensor): the MJCF's
    ``<custom><text name="telesar_redundant_joint" data="JOINT"/>`` (its includes followed: read
    from the compiled model)."""
    model = mujoco.MjModel.from_xml_path(str(path))
    text = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_TEXT, "telesar_redundant_joint")
    if text < 0:
        raise ValueError(f'{path} names no redundant joint (<text name="telesar_redundant_joint">)')
    start = int(model.text_adr[text])
    data = bytes(model.text_data[start : start + int(model.text_size[text]) - 1])  # less its NUL
    return data.decode()


REDUNDANT_JOINT = redundant_joint()  # the bundled arm's: "shoulder_yaw"
# The Damiao motors' gear ratios (register 20), the simulated motors' and the master's rotors'.
GEAR_RATIOS = {"DM-J4310-2EC": 10.0, "DM-J4340-2EC": 40.0, "DM-J8009-2EC": 9.0}
