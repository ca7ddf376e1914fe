"""Kinematics of the ER50: robot file, DH forward kinematics, closed-form
inverse kinematics, orientation conventions, frames, coupling, Jacobian,
TCP and user-frame calibration.

Pure functions over numbers: no Qt, no threads, no time, no drives.
"""

from er50hmi.kinematics.calibration import (
    ToolCalibration,
    UserFrameCalibration,
    calibrate_tcp,
    calibrate_user_frame,
    tool_pose_from_tcp,
)
from er50hmi.kinematics.frames import BASE, Frame, invert, pose_in_base, pose_in_user
from er50hmi.kinematics.orientation import (
    euler_to_matrix,
    matrix_to_euler,
    matrix_to_pose,
    pose_to_matrix,
)
from er50hmi.kinematics.robot import (
    IKResult,
    IKSolution,
    RangeViolation,
    Robot,
    SingularityDistances,
    load_robot,
)
from er50hmi.kinematics.robotfile import RobotFileError, RobotModel, load_robot_model

__all__ = [
    "BASE",
    "Frame",
    "IKResult",
    "IKSolution",
    "RangeViolation",
    "Robot",
    "RobotFileError",
    "RobotModel",
    "SingularityDistances",
    "ToolCalibration",
    "UserFrameCalibration",
    "calibrate_tcp",
    "calibrate_user_frame",
    "euler_to_matrix",
    "invert",
    "load_robot",
    "load_robot_model",
    "matrix_to_euler",
    "matrix_to_pose",
    "pose_in_base",
    "pose_in_user",
    "pose_to_matrix",
    "tool_pose_from_tcp",
]
