"""Planning: turns MoveJ / MoveL / MoveC into checked, time-scalable plans.

Owns the limits of each motion on its path parameter u: the TCP speed,
acceleration and jerk, the orientation speed, every joint's speed and
acceleration along the path, and in MANUAL the reduced speed at the TCP and
at the flange. Plans are generators that yield every few IK samples so the
worker can spread planning over the slack of its cycles; they return a plan
or a :class:`Rejection` naming where and why.
"""

from __future__ import annotations

import math
from collections.abc import Generator, Sequence
from dataclasses import dataclass

import numpy as np

from er50hmi.kinematics.robot import Robot
from er50hmi.motion.path import CartesianPath, drive, iter_check_path, iter_find_start
from er50hmi.motion.speeds import MANUAL_PLAN_SHARE

# Shares of each joint's limits a planned path may use: the rest is kept
# for the curvature terms that finite-difference estimates can miss.
JOINT_SPEED_SHARE = 0.97
JOINT_ACCEL_SHARE = 0.5
JOINT_JERK_SHARE = 0.5
MOVEJ_SAMPLES = 64
# A MoveJ's speed is a share of every joint's maximum speed: above 0, at most all of it.
MOVEJ_SPEED_MAX_PERCENT = 100.0


@dataclass(frozen=True)
class Rejection:
    reason: str


@dataclass(frozen=True)
class ULimits:
    """Limits on the path parameter u (1/s, 1/s^2, 1/s^3).

    ``v`` is the highest u-speed anywhere on the path; ``v_segments``, when
    given, the allowed u-speed on each of its equal-length segments (the
    profile looks ahead one braking distance and slows only where needed).
    """

    v: float
    a: float
    j: float
    limited_by: str = ""
    v_segments: tuple[float, ...] = ()


@dataclass(frozen=True)
class PlanContext:
    robot: Robot
    tool: np.ndarray | None
    manual: bool

    @property
    def manual_cap_mm_s(self) -> float:
        return self.robot.model.manual_tcp_speed_max_mm_s * MANUAL_PLAN_SHARE


@dataclass(frozen=True)
class JointPlan:
    q0: tuple[float, ...]
    q1: tuple[float, ...]
    limits: ULimits


@dataclass(frozen=True)
class CartesianPlan:
    path: CartesianPath
    q0: tuple[float, ...]
    q1: tuple[float, ...]
    limits: ULimits
    speed_mm_s: float


def _flange_and_tcp_rate(ctx: PlanContext, qs: Sequence[Sequence[float]], du: float
                         ) -> Generator[None, None, list[float]]:
    """|dp/du| (mm per unit u) per segment, the larger of TCP and flange."""
    robot, tool = ctx.robot, ctx.tool
    rates: list[float] = []
    prev_f = prev_t = None
    for k, q in enumerate(qs):
        if k % 4 == 3:
            yield
        mf = robot.forward_rows(q)
        pf = (mf[0][3], mf[1][3], mf[2][3])
        if tool is not None:
            mt = robot.forward_rows(q, tool)
            pt = (mt[0][3], mt[1][3], mt[2][3])
        else:
            pt = pf
        if prev_f is not None and prev_t is not None:
            rates.append(max(math.dist(pf, prev_f), math.dist(pt, prev_t)) / du)
        prev_f, prev_t = pf, pt
    return rates


def _joint_limits(ctx: PlanContext, qs: Sequence[Sequence[float]], du: float,
                  v_u: float, a_u: float, j_u: float, why: str,
                  rate: Sequence[float] | None = None) -> ULimits:
    """The u limits under every joint's speed / acceleration / jerk, per segment.

    ``rate`` (mm per unit u, per segment) adds MANUAL's cap at TCP and flange.
    Each segment's speed limit is the minimum over it and its neighbours, since
    the samples only bracket the true derivatives.
    """
    m = ctx.robot.model
    n = len(qs)
    arr = np.asarray(qs, dtype=float)
    d1 = np.abs(np.diff(arr, axis=0)) / du                       # |dq/du| per segment, deg
    d2 = (np.abs(np.diff(arr, n=2, axis=0)) / (du * du)) if n > 2 else np.zeros((1, 6))
    vmax = np.array(m.max_speed_deg_s) * JOINT_SPEED_SHARE
    amax = np.array(m.max_accel_deg_s2)
    jmax = np.array(m.max_jerk_deg_s3) * JOINT_JERK_SHARE
    q1max = d1.max(axis=0)
    moving = q1max > 1e-12
    if moving.any():
        a_u = min(a_u, float((JOINT_ACCEL_SHARE * amax[moving] / q1max[moving]).min()))
        j_u = min(j_u, float((jmax[moving] / q1max[moving]).min()))
    with np.errstate(divide="ignore"):
        v_joint = np.where(d1 > 1e-12, vmax / np.maximum(d1, 1e-300), np.inf)   # (n-1, 6)
        # q'' u'^2 must stay within the other half of the acceleration.
        v_curv = np.where(d2 > 1e-12, np.sqrt((1.0 - JOINT_ACCEL_SHARE) * amax
                                              / np.maximum(d2, 1e-300)), np.inf)
    seg = np.minimum(v_joint.min(axis=1), v_u)
    which = np.argmin(v_joint, axis=1)
    if n > 2:
        curv = v_curv.min(axis=1)                 # at the inner samples 1..n-2
        seg[:-1] = np.minimum(seg[:-1], curv)     # segment k ends at sample k+1
        seg[1:] = np.minimum(seg[1:], curv)
    if rate is not None:
        r = np.asarray(rate, dtype=float)
        seg = np.minimum(seg, np.where(r > 1e-9, ctx.manual_cap_mm_s / np.maximum(r, 1e-300),
                                       np.inf))
    widened = seg.copy()
    widened[1:] = np.minimum(widened[1:], seg[:-1])
    widened[:-1] = np.minimum(widened[:-1], seg[1:])
    k = int(np.argmin(widened))
    v_top = float(widened.max())
    v_min = float(widened[k])
    if v_min < v_u * 0.999:
        if rate is not None and abs(v_min - ctx.manual_cap_mm_s / max(rate[k], 1e-300)) < 1e-12:
            why = "MANUAL reduced speed (250 mm/s)"
        elif v_joint[k].min() <= v_min * 1.000001:
            why = f"J{int(which[k]) + 1} speed limit"
        else:
            why = "joint acceleration along the path"
    return ULimits(min(v_top, v_u), a_u, j_u, why, tuple(float(v) for v in widened))


def plan_movej(ctx: PlanContext, q0: Sequence[float], q1: Sequence[float],
               speed_percent: float) -> Generator[None, None, JointPlan | Rejection]:
    """A synchronised joint-space line q0 -> q1: all axes start and end together."""
    robot = ctx.robot
    q0t = tuple(float(v) for v in q0)
    q1t = tuple(float(v) for v in q1)
    viol = robot.violations(q1t)
    if viol:
        return Rejection(f"MoveJ target out of range: {viol[0].describe()}")
    if not 0.0 < speed_percent <= MOVEJ_SPEED_MAX_PERCENT:
        return Rejection(f"MoveJ speed {speed_percent:g} % is outside 0 < speed <= "
                         f"{MOVEJ_SPEED_MAX_PERCENT:g}")
    yield
    frac = speed_percent / 100.0
    m = robot.model
    dq = [abs(b - a) for a, b in zip(q0t, q1t, strict=True)]
    if max(dq) < 1e-9:
        return JointPlan(q0t, q1t, ULimits(1e3, 1e4, 1e5, "no motion"))
    v_u = a_u = j_u = math.inf
    why = ""
    for i in range(len(dq)):
        if dq[i] > 1e-12:
            vi = m.max_speed_deg_s[i] * frac / dq[i]
            if vi < v_u:
                v_u, why = vi, f"J{i + 1} speed ({speed_percent:g} %)"
            a_u = min(a_u, m.max_accel_deg_s2[i] / dq[i])
            j_u = min(j_u, m.max_jerk_deg_s3[i] / dq[i])
    if ctx.manual:
        n = MOVEJ_SAMPLES
        qs = [tuple(a + (b - a) * k / n for a, b in zip(q0t, q1t, strict=True))
              for k in range(n + 1)]
        rates = yield from _flange_and_tcp_rate(ctx, qs, 1.0 / n)
        rate = max(rates)
        if rate > 1e-9 and ctx.manual_cap_mm_s / rate < v_u:
            v_u, why = ctx.manual_cap_mm_s / rate, "MANUAL reduced speed (250 mm/s)"
    return JointPlan(q0t, q1t, ULimits(v_u, a_u, j_u, why))


def plan_cartesian(ctx: PlanContext, path: CartesianPath, q0: Sequence[float],
                   speed_mm_s: float, orient_speed_deg_s: float | None
                   ) -> Generator[None, None, CartesianPlan | Rejection]:
    """Check the path with IK along it, then derive the u limits."""
    robot = ctx.robot
    cart = robot.model.cartesian
    if speed_mm_s <= 0.0 or speed_mm_s > cart.max_tcp_speed_mm_s:
        return Rejection(f"{path.kind} speed {speed_mm_s:g} mm/s is outside "
                         f"0 < speed <= {cart.max_tcp_speed_mm_s:g} mm/s")
    w = orient_speed_deg_s if orient_speed_deg_s is not None else cart.max_orient_speed_deg_s
    if w <= 0.0 or w > cart.max_orient_speed_deg_s:
        return Rejection(f"orientation speed {w:g} deg/s is outside "
                         f"0 < speed <= {cart.max_orient_speed_deg_s:g} deg/s")
    check = yield from iter_check_path(robot, path, q0, ctx.tool)
    if not check.ok:
        # Say whether another start configuration would do (the planner finds it).
        q_alt, _ = yield from iter_find_start(robot, path, q0, ctx.tool)
        hint = ""
        if q_alt is not None and max(abs(a - b) for a, b in zip(q_alt, q0, strict=True)) > 1e-6:
            res = robot.inverse(path.pose_rows(0.0), near=q_alt, tool=ctx.tool)
            cfg = "/".join(res.solution.config) if res.solution else ""
            hint = ("; the path is feasible from the start configuration "
                    f"J = ({', '.join(f'{v:.3f}' for v in q_alt)}) [{cfg}]: "
                    "MoveJ there first")
        return Rejection(check.reason + hint)
    assert check.q_end_deg is not None
    length, angle = path.length_mm, path.angle_deg
    v_u = a_u = j_u = math.inf
    why = ""
    if length > 1e-9:
        v_u, why = speed_mm_s / length, f"programmed speed {speed_mm_s:g} mm/s"
        a_u = cart.max_tcp_accel_mm_s2 / length
        j_u = cart.max_tcp_jerk_mm_s3 / length
    if angle > 1e-9:
        if w / angle < v_u:
            v_u, why = w / angle, f"orientation speed {w:g} deg/s"
        a_u = min(a_u, cart.max_orient_accel_deg_s2 / angle)
        j_u = min(j_u, cart.max_orient_jerk_deg_s3 / angle)
    qs = check.samples_q
    du = 1.0 / (len(qs) - 1)
    rates = (yield from _flange_and_tcp_rate(ctx, qs, du)) if ctx.manual else None
    yield
    lim = _joint_limits(ctx, qs, du, v_u, a_u, j_u, why, rates)
    return CartesianPlan(path, tuple(float(v) for v in q0), check.q_end_deg, lim, speed_mm_s)


def run_to_end(gen: Generator[None, None, object]) -> object:
    """Run a plan generator to completion (headless / tests)."""
    return drive(gen)
