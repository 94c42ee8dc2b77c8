"""Hardware: the robot configuration and the CAN bus budget (CANopen drives to follow)."""

from telesar.hw.bus_load import bus_load, frame_bits
from telesar.hw.config import RobotConfig, load_config

__all__ = ["RobotConfig", "bus_load", "frame_bits", "load_config"]
