"""Fixtures of the motion tests (helpers live in tests/motion/helpers.py)."""

from __future__ import annotations

from pathlib import Path

import pytest

from er50hmi.kinematics import Robot

from .helpers import ROBOT


@pytest.fixture(scope="session")
def robot() -> Robot:
    return ROBOT


@pytest.fixture
def rec_path(tmp_path: Path) -> Path:
    """Where a test records its cycles (CSV)."""
    return tmp_path / "cycles.csv"
