"""Suite-wide fixtures: offscreen Qt, and no worker thread or motion process left behind."""

from __future__ import annotations

import multiprocessing
import os
import tempfile
import threading
import time

import pytest

os.environ.setdefault("QT_QPA_PLATFORM", "offscreen")
# The suite never reads or writes the developer's own cell folder (frames, settings).
os.environ["ER50HMI_CELL_DIR"] = tempfile.mkdtemp(prefix="er50hmi-test-cell-")


def _ours() -> list[str]:
    names = [t.name for t in threading.enumerate() if t.name.startswith("er50-")]
    names += [p.name for p in multiprocessing.active_children()]
    return names


@pytest.fixture(autouse=True)
def no_leftover_workers():
    """Fails any test that leaves a motion worker thread or a motion process running."""
    yield
    deadline = time.monotonic() + 5.0
    left = _ours()
    while left and time.monotonic() < deadline:
        time.sleep(0.05)
        left = _ours()
    assert not left, f"test left these running: {left}"
