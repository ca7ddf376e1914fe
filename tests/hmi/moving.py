"""Moving the robot in HMI tests on a loaded machine."""

from __future__ import annotations

import time

from er50hmi.motion import commands as c


def move_joints(h, joints, speed_percent=100.0, timeout_s=60.0):
    """A held MoveJ like ``Hmi.move_joints``, resumed when the loaded test machine stalls the
    GUI thread long enough for the hold-to-run lease to lapse (the robot pauses then)."""
    ctl = h.controller
    ctl.press_hold(h)
    try:
        ctl.send(c.MoveJ(joints_deg=tuple(joints), speed_percent=speed_percent))
        end = time.monotonic() + timeout_s
        last_resume = 0.0
        while True:
            s = h.status
            if not s.moving and not s.queued and max(
                    abs(a - b) for a, b in zip(s.joints_deg, joints, strict=True)) < 0.01:
                return
            if time.monotonic() > end:
                raise AssertionError(f"MoveJ to {joints} did not arrive: {s.joints_deg}, "
                                     f"paused={s.paused} {s.pause_reason}")
            if s.paused and time.monotonic() - last_resume > 0.3:
                ctl.press_hold(h)
                ctl.send(c.Resume())
                last_resume = time.monotonic()
            h.qtbot.wait(20)
    finally:
        ctl.release_hold(h)

