"""Where er50hmi finds its shipped files (robot files, forms, programs) and where the
cell folder (what the user edits: tool and user frames, later settings) lives.

The shipped files live in the checkout's top-level ``resources/``, ``ui/`` and
``programs/`` folders. An editable install finds them beside the package; a wheel
carries the same three folders inside the package as ``er50hmi/shipped/``
(pyproject.toml's package-dir mapping, docs/packaging.md), found there first.
``ER50HMI_ROOT`` overrides both. Shipped files are read-only resources; everything a
user changes goes to the cell folder (:func:`default_cell_dir`, or ``--cell-dir``),
never next to them.
"""

from __future__ import annotations

import os
from pathlib import Path

from platformdirs import user_config_dir

# Overrides the default cell folder (a test suite, or a kiosk that keeps it elsewhere).
CELL_DIR_ENV = "ER50HMI_CELL_DIR"


def project_root() -> Path:
    """The folder holding ``resources/``, ``ui/`` and ``programs/``."""
    env = os.environ.get("ER50HMI_ROOT")
    if env:
        return Path(env)
    package = Path(__file__).resolve().parent
    # Only a built wheel has er50hmi/shipped/; the checkout keeps the folders at its top.
    shipped = package / "shipped"
    return shipped if shipped.is_dir() else package.parent


def resources_dir() -> Path:
    return project_root() / "resources"


def default_robot_file() -> Path:
    return resources_dir() / "robots" / "er50.toml"


def icon_file() -> Path:
    """The application icon (window icon; packaging/ installs the same drawing)."""
    return resources_dir() / "icons" / "er50hmi.svg"


def example_programs_dir() -> Path:
    return project_root() / "programs"


def ui_dir() -> Path:
    return project_root() / "ui"


def default_cell_dir() -> Path:
    """The cell folder when ``--cell-dir`` is not given: ``$ER50HMI_CELL_DIR``, else
    ``user_config_dir("er50hmi")/cells/default`` (``~/.config/er50hmi/cells/default`` on
    Linux). Only a save creates it."""
    env = os.environ.get(CELL_DIR_ENV)
    if env:
        return Path(env)
    return Path(user_config_dir("er50hmi")) / "cells" / "default"
