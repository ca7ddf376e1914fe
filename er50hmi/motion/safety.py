"""The safety monitor: the last line of defence on every commanded setpoint.

Owns the checks that hold whatever the motions and planners did: every joint
inside its range, every joint below its speed limit, and in MANUAL the TCP
and the flange below the reduced-speed cap (ISO 10218-1: 250 mm/s). A
violation is answered with a safe setpoint and the reason, and the worker
turns it into an error stop. It also measures the commanded TCP speed the
status reports.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from er50hmi.kinematics.robot import Robot
from er50hmi.motion.status import ErrorKind

Joints = tuple[float, ...]
Point = tuple[float, float, float]

# Monitors allow this much above a limit before they stop the robot: planners
# stay below the limits, so only a real fault (or a bug) crosses this margin.
SPEED_MONITOR_TOL = 1.02
# A commanded joint may sit this far outside its range (rounding) before it is a fault.
RANGE_TOL_DEG = 1e-6


@dataclass(frozen=True)
class Violation:
    kind: ErrorKind
    message: str
    safe_q: Joints      # the setpoint to send instead of the violating one


class SafetyMonitor:
    """Checks each cycle's setpoint against the previous one."""

    def __init__(self, robot: Robot, dt_s: float) -> None:
        self.robot = robot
        self.dt = dt_s
        self._prev_tcp: Point | None = None
        self._prev_flange: Point | None = None

    def restart_speed_watch(self) -> None:
        """The TCP 'moves' without the robot moving (tool change, power off): start afresh."""
        self._prev_tcp = self._prev_flange = None

    def check(self, q_prev: Joints, q: Joints, *, braking: bool, manual: bool,
              tool: np.ndarray | None) -> Violation | None:
        """None when ``q`` is safe to command after ``q_prev``."""
        model = self.robot.model
        lo, hi = model.min_deg, model.max_deg
        dof = self.robot.dof
        for i in range(dof):
            if q[i] < lo[i] - RANGE_TOL_DEG or q[i] > hi[i] + RANGE_TOL_DEG:
                held = tuple(min(hi[k], max(lo[k], q_prev[k])) for k in range(dof))
                return Violation(ErrorKind.RANGE,
                                 f"safety: J{i + 1} command {q[i]:.3f} deg outside its range",
                                 held)
        if not braking:
            for i in range(dof):
                rate = abs(q[i] - q_prev[i]) / self.dt
                if rate > model.max_speed_deg_s[i] * SPEED_MONITOR_TOL:
                    return Violation(ErrorKind.JOINT_SPEED,
                                     f"safety: J{i + 1} commanded at {rate:.1f} deg/s, above "
                                     f"its {model.max_speed_deg_s[i]:g} deg/s", q_prev)
        if not manual:
            self.restart_speed_watch()
            return None
        pt, pf = self.tcp_and_flange(q, tool)
        speed = 0.0
        if self._prev_tcp is not None and self._prev_flange is not None:
            speed = max(math.dist(pt, self._prev_tcp), math.dist(pf, self._prev_flange))
            speed /= self.dt
        self._prev_tcp, self._prev_flange = pt, pf
        cap = model.manual_tcp_speed_max_mm_s
        if not braking and speed > cap * SPEED_MONITOR_TOL:
            return Violation(ErrorKind.MANUAL_SPEED,
                             f"safety: MANUAL speed {speed:.1f} mm/s above {cap:g} mm/s",
                             q_prev)
        return None

    def tcp_and_flange(self, q: Joints, tool: np.ndarray | None) -> tuple[Point, Point]:
        mf = self.robot.forward_rows(q)
        pf = (mf[0][3], mf[1][3], mf[2][3])
        if tool is None:
            return pf, pf
        mt = self.robot.forward_rows(q, tool)
        return (mt[0][3], mt[1][3], mt[2][3]), pf

    def commanded_speed(self, cmd_q: Joints, cmd_v: list[float],
                        tool: np.ndarray | None) -> float:
        """Commanded TCP / flange speed (mm/s) of the last cycle."""
        prev = tuple(a - v * self.dt for a, v in zip(cmd_q, cmd_v, strict=True))
        pt0, pf0 = self.tcp_and_flange(prev, tool)
        pt1, pf1 = self.tcp_and_flange(cmd_q, tool)
        return max(math.dist(pt0, pt1), math.dist(pf0, pf1)) / self.dt
