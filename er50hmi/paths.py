"""Where er50hmi finds its shipped files (robot files, forms, programs).

The project is installed editable from its checkout, so the top-level
``resources/``, ``ui/`` and ``programs/`` folders sit beside the package.
``ER50HMI_ROOT`` overrides the location (packaging sets it).
"""

from __future__ import annotations

import os
from pathlib import Path


def project_root() -> Path:
    env = os.environ.get("ER50HMI_ROOT")
    if env:
        return Path(env)
    return Path(__file__).resolve().parent.parent


def resources_dir() -> Path:
    return project_root() / "resources"


def default_robot_file() -> Path:
    return resources_dir() / "robots" / "er50.toml"


def example_programs_dir() -> Path:
    return project_root() / "programs"


def ui_dir() -> Path:
    return project_root() / "ui"
