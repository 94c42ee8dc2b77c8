"""Unilateral master-slave teleoperation: operator, master arm, elbow sensor, mappings, session."""

from telesar.teleop.elbow_sensor import ElbowAccelerometer, SwivelEstimate, SwivelEstimator
from telesar.teleop.mapping import PaperMapping, SwivelMapping, slave_geometry
from telesar.teleop.master import MasterArm
from telesar.teleop.operator import OperatorMotion, from_csv, scripted
from telesar.teleop.records import TeleopLog
from telesar.teleop.session import run
from telesar.teleop.swivel import ArmGeometry, solve_ik, swivel_angle

__all__ = [
    "ArmGeometry",
    "ElbowAccelerometer",
    "MasterArm",
    "OperatorMotion",
    "PaperMapping",
    "SwivelEstimate",
    "SwivelEstimator",
    "SwivelMapping",
    "TeleopLog",
    "from_csv",
    "run",
    "scripted",
    "slave_geometry",
    "solve_ik",
    "swivel_angle",
]
