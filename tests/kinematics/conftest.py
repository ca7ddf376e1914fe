"""Shared fixtures of the kinematics tests: the shipped ER50 and seeded samples."""

from __future__ import annotations

import numpy as np
import pytest

from er50hmi.kinematics import Robot, load_robot
from er50hmi.kinematics.orientation import pose_to_matrix

# A tool with every kind of offset: flange -> TCP (x, y, z mm, a, b, c deg, zyz).
TOOL_POSE = (40.0, -25.0, 180.0, 15.0, 35.0, -60.0)


@pytest.fixture(scope="session")
def robot() -> Robot:
    return load_robot()


@pytest.fixture(scope="session")
def tool() -> np.ndarray:
    return pose_to_matrix(TOOL_POSE, "zyz")


@pytest.fixture(scope="session")
def random_q(robot: Robot) -> np.ndarray:
    """3000 seeded joint vectors (deg) drawn uniformly inside the joint ranges."""
    rng = np.random.default_rng(20240611)
    return rng.uniform(robot.min_deg, robot.max_deg, size=(3000, 6))
