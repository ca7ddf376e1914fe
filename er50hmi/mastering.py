"""Mastering: record the drives' position offsets with the robot at its mechanical zero marks.

Owns the guided step that makes the joint angles of a real cell true: with
every joint at its zero mark, the raw count each absolute encoder reports
becomes that axis's ``offset_counts`` in ``cell.toml`` (saved atomically, the
previous file kept as ``cell.toml.bak``). Refused unless the robot is powered
off or stands still, and unless the controller is live. The CLI
(``er50hmi master``) and the HMI's Settings page call the same two
functions: :func:`mastering_refusal` (to enable the button / say why not) and
:func:`master_cell` (to record and save). The bus reads the offsets when it
is brought up: restart the cell (reconnect) after mastering.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from typing import Any

from er50hmi.cellconfig import CellConfig, SavedOffsets, offsets_at_zero, save_offsets

# Below this actual joint speed (deg/s) a powered robot counts as standing still (a few
# counts of quantisation noise per cycle stay well below it).
STANDSTILL_DEG_S = 0.05


class MasteringError(RuntimeError):
    """Mastering cannot be done now; the message says why."""


def mastering_refusal(status: Any) -> str:
    """'' when mastering may be done with this status snapshot, else why not."""
    if getattr(status, "controller_lost", False):
        return "the controller is lost: the drives' positions are not known"
    if getattr(status, "controller_not_responding", False):
        return "the controller is not responding"
    if getattr(status, "seq", 0) == 0:
        return "no feedback from the drives yet"
    if not status.powered:
        return ""
    if status.active_command:
        return f"the robot is moving ({status.active_command}): stop it first"
    fast = [(i, abs(v)) for i, v in enumerate(status.act_joint_vel_deg_s)
            if abs(v) > STANDSTILL_DEG_S]
    if fast:
        i, v = max(fast, key=lambda t: t[1])
        return (f"the robot is not at standstill (J{i + 1} moves at {v:.2f} deg/s): "
                "power off or wait until it stands")
    return ""


def axes_now(status: Any, robot: Any) -> list[float]:
    """The axis angles (deg) the status shows, through the wrist coupling when the
    controller compensates it (as it does by default)."""
    q = list(status.joints_deg)
    if getattr(status, "compensation", True):
        return [float(v) for v in robot.axes_from_joints(q)]
    return [float(v) for v in q]


def master_cell(status: Any, robot: Any, cfg: CellConfig,
                folder: str | os.PathLike[str]) -> SavedOffsets:
    """Record the offsets that make the present position the joints' zero and save them
    to ``folder``'s ``cell.toml`` (the old one kept as ``cell.toml.bak``). ``cfg`` is the
    configuration the running bus uses (its offsets are the ones the status was read
    through). Raises :class:`MasteringError` when refused, ``OSError`` when it cannot be
    saved."""
    why = mastering_refusal(status)
    if why:
        raise MasteringError(f"mastering refused: {why}")
    offsets = offsets_at_zero(cfg, axes_now(status, robot))
    return save_offsets(folder, cfg, offsets)


def describe(saved: SavedOffsets, joints_deg: Sequence[float]) -> list[str]:
    """Lines for the operator: per joint the old and new offset and the angle it read."""
    lines = []
    for j, new in enumerate(saved.new):
        old = saved.old[j] if j < len(saved.old) else None
        was = f"{old}" if old is not None else "none"
        lines.append(f"J{j + 1}: offset {was} -> {new} counts (read {joints_deg[j]:+.4f} deg, "
                     "now 0)")
    lines.append(f"saved {saved.path}" + (f" (the previous file kept as {saved.backup})"
                                          if saved.backup else ""))
    return lines
