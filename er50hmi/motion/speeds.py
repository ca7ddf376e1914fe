"""Speed modes and jog parameters (documented in docs/motion.md).

Owns the Slow / Middle / High table. There is no free speed entry on the jog
pages: the operator picks a mode. In MANUAL the TCP and the flange are held
below the robot file's reduced speed (250 mm/s) on top of these numbers.
"""

from __future__ import annotations

from dataclasses import dataclass

from er50hmi.motion.commands import SpeedMode


@dataclass(frozen=True)
class JogSpeeds:
    joint_percent: float       # of each joint's max speed
    linear_mm_s: float         # Cartesian translation jog
    angular_deg_s: float       # Cartesian rotation jog


SPEED_MODES: dict[SpeedMode, JogSpeeds] = {
    SpeedMode.SLOW: JogSpeeds(joint_percent=2.0, linear_mm_s=10.0, angular_deg_s=2.0),
    SpeedMode.MIDDLE: JogSpeeds(joint_percent=8.0, linear_mm_s=50.0, angular_deg_s=10.0),
    SpeedMode.HIGH: JogSpeeds(joint_percent=25.0, linear_mm_s=250.0, angular_deg_s=30.0),
}

# Jog ramps use this share of each joint's acceleration and jerk limits.
JOG_ACCEL_SHARE = 0.5
# Cartesian jog ramp (mm/s^2, mm/s^3; rotation: deg/s^2, deg/s^3).
CART_JOG_ACCEL = 500.0
CART_JOG_JERK = 5000.0
CART_JOG_ROT_ACCEL = 60.0
CART_JOG_ROT_JERK = 600.0
# Hold-to-run: a lease not renewed for this long expires.
LEASE_TIMEOUT_S = 0.1
# Margin kept below the manual speed cap by planners (the monitor allows the cap).
MANUAL_PLAN_SHARE = 0.98
