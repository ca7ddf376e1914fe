"""The fieldbus: the drive-bus interface, CiA 402, the simulated ER50 cell.

Speaks counts and CiA 402 words only; joint degrees never reach this package.
"""

from er50hmi.fieldbus.bus import MODE_CSP, BusInputs, BusOutputs, DriveBus
from er50hmi.fieldbus.cia402 import (
    Cia402Master,
    Command,
    DriveState,
    StatusWord,
    Wish,
    axis_error_text,
    command_of,
    decode_statusword,
    encode_statusword,
    error_text,
    state_of,
    wish_reached,
)
from er50hmi.fieldbus.simcell import SimulatedBus
from er50hmi.fieldbus.simdrive import SimDrive, SimDriveParams

__all__ = [
    "MODE_CSP", "BusInputs", "BusOutputs", "Cia402Master", "Command", "DriveBus", "DriveState",
    "SimDrive", "SimDriveParams", "SimulatedBus", "StatusWord", "Wish", "axis_error_text",
    "command_of", "decode_statusword", "encode_statusword", "error_text", "state_of",
    "wish_reached",
]
