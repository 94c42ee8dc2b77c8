"""The bundled MJCF models (see README.md in this folder for every number)."""

from pathlib import Path

MODELS_DIR = Path(__file__).resolve().parent
ARM_XML = MODELS_DIR / "telesar_arm.xml"  # the 7-DOF slave arm
SCENE_XML = MODELS_DIR / "scene.xml"  # the arm with floor, light and camera
