"""Shared fixtures of the program tests: the shipped ER50 and the case folders."""

from __future__ import annotations

import pytest

from er50hmi.kinematics import Robot, load_robot


@pytest.fixture(scope="session")
def robot() -> Robot:
    return load_robot()
