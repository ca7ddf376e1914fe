"""Active motions: what the worker steps once per cycle.

Owns the per-cycle generation of commanded joints for each kind of motion:
planned joint lines (MoveJ, Home), planned Cartesian paths (MoveL, MoveC),
dwell, joint jog and Cartesian jog. Every motion exposes the same small
interface: ``step(q_prev) -> q``, ``halt()`` / ``resume()`` for a controlled
stop on the path, ``release()`` for a jog button, ``set_override()``, and the
flags ``done`` and ``failed``. Nothing here allocates more than a few tuples
per cycle; planning happened before (``planner``).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

import numpy as np

from er50hmi.kinematics import solver
from er50hmi.kinematics.orientation import axis_angle_rows
from er50hmi.kinematics.robot import Robot
from er50hmi.motion.commands import CartesianAxis
from er50hmi.motion.planner import CartesianPlan, JointPlan
from er50hmi.motion.profile import PathProfile, VelocityRamp
from er50hmi.motion.speeds import (
    CART_JOG_ACCEL,
    CART_JOG_JERK,
    CART_JOG_ROT_ACCEL,
    CART_JOG_ROT_JERK,
    JOG_ACCEL_SHARE,
)

Joints = tuple[float, ...]

# Joint jog: start braking for the range limit this much before the ramp's own
# stopping distance (factor, plus a pad in deg), so it stops before the limit.
JOG_LIMIT_MARGIN = 1.5
JOG_LIMIT_PAD_DEG = 0.02
# ... and then creeps the rest at this speed until it is this close (less than the
# guards' AT_LIMIT_DEG, so a further jog toward the limit is refused).
JOG_LIMIT_CREEP_DEG_S = 1.0
JOG_LIMIT_ARRIVED_DEG = 0.04
# Cartesian jog near a singularity: stop when the speed scale falls to this;
# never creep slower than this share of the mode's speed while slowing; stop
# when the joints allow less than this share of it.
CART_STOP_SCALE = 0.02
CART_MIN_SPEED_SHARE = 0.1
CART_STALL_SHARE = 0.05
# Cartesian jog: no joint above this share of its speed limit, and none closer to
# its range limit than a pad plus this many cycles of its current step.
CART_JOINT_SPEED_SHARE = 0.95
CART_RANGE_PAD_DEG = 0.5
CART_RANGE_LOOKAHEAD_CYCLES = 20
# Cartesian-jog steps smaller than this (mm or deg of the ramp) are no step.
CART_NO_STEP = 1e-15


class Motion:
    """Base: bookkeeping shared by every motion."""

    kind = "motion"
    continuous = False  # ContinuousMotion (jog) rather than DiscreteMotion
    # Set when the motion ends unfulfilled without an error stop (a WaitInput's
    # timeout): the worker aborts the queue behind it and fails it with this reason.
    timed_out = ""

    def __init__(self, command_id: int, tag: int = 0) -> None:
        self.id = command_id
        self.tag = tag
        self.done = False
        self.failed = ""
        self.warning = ""
        self.halted = False
        self.released = False      # a jog button let go (continuous motions)
        self.abort_reason = ""     # set when the motion is to end after its stop

    def step(self, q_prev: Joints) -> Joints:
        return q_prev

    def halt(self) -> None:
        self.halted = True

    def resume(self) -> None:
        self.halted = False

    def release(self) -> None:
        """Jog button released / lease expired: ramp to a stop and finish."""
        self.halt()

    def set_override(self, fraction: float) -> None:
        return None

    @property
    def standstill(self) -> bool:
        return True

    @property
    def progress(self) -> float:
        return 1.0 if self.done else 0.0

    @property
    def start_q(self) -> Joints | None:
        """The joints the motion was planned from (None: starts anywhere)."""
        return None


class PathMotion(Motion):
    """A planned motion timed by a :class:`PathProfile` on its path parameter u:
    pause, resume and override act on u alone, so it stays on its path."""

    profile: PathProfile

    def halt(self) -> None:
        super().halt()
        self.profile.halt()

    def resume(self) -> None:
        super().resume()
        self.profile.resume()

    def set_override(self, fraction: float) -> None:
        self.profile.set_override(fraction)

    @property
    def standstill(self) -> bool:
        return self.profile.standstill

    @property
    def progress(self) -> float:
        return self.profile.u


class JointLineMotion(PathMotion):
    """MoveJ / Home: a synchronised joint line, u(t) from a jerk-limited profile."""

    kind = "MoveJ"

    def __init__(self, command_id: int, plan: JointPlan, dt_s: float, tag: int = 0,
                 kind: str = "MoveJ") -> None:
        super().__init__(command_id, tag)
        self.kind = kind
        self.q0, self.q1 = plan.q0, plan.q1
        self._dq = tuple(b - a for a, b in zip(plan.q0, plan.q1, strict=True))
        lim = plan.limits
        self.profile = PathProfile(dt_s, lim.v, lim.a, lim.j)

    @property
    def start_q(self) -> Joints | None:
        return self.q0

    def step(self, q_prev: Joints) -> Joints:
        u = self.profile.step()
        if self.profile.finished:
            self.done = True
            return self.q1
        q0, dq = self.q0, self._dq
        return (q0[0] + u * dq[0], q0[1] + u * dq[1], q0[2] + u * dq[2],
                q0[3] + u * dq[3], q0[4] + u * dq[4], q0[5] + u * dq[5])


class CartesianMotion(PathMotion):
    """MoveL / MoveC: the TCP follows the planned path; IK every cycle."""

    def __init__(self, command_id: int, plan: CartesianPlan, robot: Robot,
                 tool: np.ndarray | None, dt_s: float, tag: int = 0) -> None:
        super().__init__(command_id, tag)
        self.kind = "MoveL" if plan.path.kind == "line" else "MoveC"
        self.plan = plan
        self.robot = robot
        self.tool = tool
        lim = plan.limits
        self.profile = PathProfile(dt_s, lim.v, lim.a, lim.j, lim.v_segments)

    @property
    def start_q(self) -> Joints | None:
        return self.plan.q0

    def step(self, q_prev: Joints) -> Joints:
        u = self.profile.step()
        if self.profile.finished:
            self.done = True
        res = self.robot.inverse(self.plan.path.pose_rows(u), near=q_prev, tool=self.tool)
        if not res.ok or res.q_deg is None:
            self.failed = f"{self.kind} left its planned path at {100 * u:.1f} %: {res.reason}"
            return q_prev
        q = res.solution.q if res.solution is not None else tuple(res.q_deg)
        return tuple(float(v) for v in q)


class DwellMotion(Motion):
    """Wait: hold still for a time of the worker's clock (simulated time works)."""

    kind = "Dwell"

    def __init__(self, command_id: int, seconds: float, dt_s: float, tag: int = 0) -> None:
        super().__init__(command_id, tag)
        self.total = max(0.0, seconds)
        self.left = self.total
        self.dt = dt_s

    def step(self, q_prev: Joints) -> Joints:
        if not self.halted:
            self.left -= self.dt
            if self.left <= 1e-12:
                self.done = True
        return q_prev

    @property
    def progress(self) -> float:
        return 1.0 if self.total == 0 else 1.0 - max(0.0, self.left) / self.total


class WaitInputMotion(Motion):
    """WaitInput: hold still until a digital input reads the wished state, or fail
    after the timeout (worker time). Halted (paused), it neither counts nor ends."""

    kind = "WaitInput"

    def __init__(self, command_id: int, channel: int, on: bool, timeout_s: float | None,
                 dt_s: float, read_inputs: Callable[[], int], tag: int = 0) -> None:
        super().__init__(command_id, tag)
        self.channel = channel
        self.on = on
        self.mask = 1 << (channel - 1)
        self.want = self.mask if on else 0
        self.timeout_s = timeout_s
        self.waited_s = 0.0
        self.dt = dt_s
        self.read_inputs = read_inputs

    def step(self, q_prev: Joints) -> Joints:
        if self.halted or self.done or self.timed_out:
            return q_prev
        if self.read_inputs() & self.mask == self.want:
            self.done = True
            return q_prev
        self.waited_s += self.dt
        t = self.timeout_s
        if t is not None and self.waited_s >= t - 1e-9:
            self.timed_out = (f"DI{self.channel} did not turn {'on' if self.on else 'off'} "
                              f"within {t:g} s")
        return q_prev

    @property
    def progress(self) -> float:
        if self.done:
            return 1.0
        t = self.timeout_s
        return 0.0 if not t else min(1.0, self.waited_s / t)


def _tcp_rate_caps(robot: Robot, q: Joints, tool: np.ndarray | None, axis: int) -> float:
    """mm/s at TCP and flange per deg/s of one joint (the larger of the two)."""
    frames = solver.joint_frames(robot.geometry, robot._theta(q))
    z, o = frames[axis]
    pf = frames[6][1]
    points = [pf]
    if tool is not None:
        m = robot.forward_rows(q, tool)
        points.append((m[0][3], m[1][3], m[2][3]))
    worst = 0.0
    for p in points:
        rx, ry, rz = p[0] - o[0], p[1] - o[1], p[2] - o[2]
        cx = z[1] * rz - z[2] * ry
        cy = z[2] * rx - z[0] * rz
        cz = z[0] * ry - z[1] * rx
        worst = max(worst, math.sqrt(cx * cx + cy * cy + cz * cz))
    return worst * math.pi / 180.0


class JointJogMotion(Motion):
    """MC_Jog on one axis: continuous while held, jerk-limited start and stop,
    braking in time to stop at the joint range, never beyond it."""

    kind = "JogJoint"
    continuous = True

    def __init__(self, command_id: int, robot: Robot, axis: int, direction: int,
                 speed_deg_s: float, q_start: Joints, dt_s: float,
                 manual_cap_mm_s: float | None, tool: np.ndarray | None) -> None:
        super().__init__(command_id)
        m = robot.model
        self.robot, self.tool = robot, tool
        self.axis = axis - 1
        self.direction = 1 if direction > 0 else -1
        self.speed = speed_deg_s
        self.dt = dt_s
        self.cap = manual_cap_mm_s
        i = self.axis
        self.lo, self.hi = m.min_deg[i], m.max_deg[i]
        self.ramp = VelocityRamp(dt_s, q_start[i], m.max_accel_deg_s2[i] * JOG_ACCEL_SHARE,
                                 m.max_jerk_deg_s3[i] * JOG_ACCEL_SHARE)
        self.ramp.set_target_velocity(self.direction * self.speed)
        self.released = False
        self.at_limit = False

    def release(self) -> None:
        self.released = True
        self.ramp.set_target_velocity(0.0)

    def halt(self) -> None:
        super().halt()
        self.release()

    def step(self, q_prev: Joints) -> Joints:
        i = self.axis
        ramp = self.ramp
        v_allowed = self.speed
        if self.cap is not None:
            rate = _tcp_rate_caps(self.robot, q_prev, self.tool, i)
            if rate > 1e-9:
                v_allowed = min(v_allowed, self.cap / rate)
        limit = self.hi if self.direction > 0 else self.lo
        remaining = abs(limit - ramp.position)
        arrived = remaining <= JOG_LIMIT_ARRIVED_DEG
        if not self.released:
            braking_zone = ramp.stopping_distance() * JOG_LIMIT_MARGIN + JOG_LIMIT_PAD_DEG
            if not self.at_limit and remaining <= braking_zone:
                self.at_limit = True
                self.warning = f"J{i + 1} stopped at its range limit {limit:g} deg"
            if not self.at_limit:
                ramp.set_target_velocity(self.direction * v_allowed)
            elif arrived or remaining <= braking_zone:
                ramp.set_target_velocity(0.0)
            else:
                # Braked with a margin, short of the limit: the rest at a creep, so the
                # joint ends at the limit and the guards refuse a jog further toward it.
                ramp.set_target_velocity(self.direction * min(v_allowed, JOG_LIMIT_CREEP_DEG_S))
        pos = ramp.step()
        # Hard guarantees: never beyond the range, never above the manual cap.
        prev = q_prev[i]
        max_step = v_allowed * self.dt
        step_ = pos - prev
        if abs(step_) > max_step * 1.0001 and self.cap is not None:
            pos = prev + math.copysign(max_step, step_)
            ramp.override_state(pos, math.copysign(v_allowed, step_))
        if pos > self.hi or pos < self.lo:
            pos = min(self.hi, max(self.lo, pos))
            ramp.override_state(pos, 0.0)
        if ramp.standstill and (self.released or (self.at_limit and arrived)):
            self.done = True
        q = list(q_prev)
        q[i] = pos
        return tuple(q)

    @property
    def standstill(self) -> bool:
        return self.ramp.standstill


class CartesianJogMotion(Motion):
    """Cartesian jog: the target pose moves at the mode's speed along / about an
    axis of the selected frame; IK every cycle with least-change selection.

    Each cycle the jog speed (and the ramp's acceleration) is limited so that
    the joint rates it needs, through the Jacobian here and one braking
    distance ahead, stay within 80 % of the joints' limits: near a singularity
    the jog slows by itself. Inside the singularity stop band, or when the next
    step would still exceed a joint speed, reach a joint range, change the
    configuration or be unreachable, the jog brakes in joint space within the
    joints' acceleration limits and stops with a message naming the cause. It
    never flips the wrist or jumps.
    """

    kind = "JogCartesian"
    continuous = True
    SHARE = 0.8

    def __init__(self, command_id: int, robot: Robot, axis: CartesianAxis, direction: int,
                 frame_rot: Sequence[Sequence[float]], tool_frame: bool, speed: float,
                 q_start: Joints, dt_s: float, tool: np.ndarray | None,
                 manual_cap_mm_s: float | None) -> None:
        super().__init__(command_id)
        self.robot, self.tool = robot, tool
        self.rotational = axis in (CartesianAxis.A, CartesianAxis.B, CartesianAxis.C)
        k = {"X": 0, "Y": 1, "Z": 2, "A": 0, "B": 1, "C": 2}[axis.value]
        self.tool_frame = tool_frame
        # The axis as a unit vector: in base coordinates for base / user
        # frames, in TCP coordinates for the tool frame.
        self.dir_local = [0.0, 0.0, 0.0]
        self.dir_local[k] = 1.0 if direction > 0 else -1.0
        self.frame_rot = [list(map(float, row)) for row in frame_rot]
        self.dt = dt_s
        self.speed = speed
        self.cap = manual_cap_mm_s
        if self.rotational:
            self.a_base, self.j_base = CART_JOG_ROT_ACCEL, CART_JOG_ROT_JERK
        else:
            self.a_base, self.j_base = CART_JOG_ACCEL, CART_JOG_JERK
        self.ramp = VelocityRamp(dt_s, 0.0, self.a_base, self.j_base)
        self.ramp.set_target_velocity(speed)
        m = robot.forward_rows(q_start, tool)
        self.p = [m[0][3], m[1][3], m[2][3]]
        self.r = [row[:3] for row in m]
        start = robot.inverse(m, near=q_start, tool=tool)
        self.config = start.solution.config if start.ok and start.solution else None
        self.released = False
        self.stopping_cause = ""
        self.thr = robot.model.singularity
        self.brake: EStopRamp | None = None
        self._q_before: Joints = tuple(q_start)
        model = robot.model
        self._vmax = model.max_speed_deg_s
        self._amax = model.max_accel_deg_s2

    def release(self) -> None:
        self.released = True
        self.ramp.set_target_velocity(0.0)

    def halt(self) -> None:
        super().halt()
        self.release()

    def _stop_for(self, cause: str) -> None:
        if not self.stopping_cause:
            self.stopping_cause = cause
            self.warning = cause
        self.ramp.set_target_velocity(0.0)

    def _axis_base(self) -> list[float]:
        d = self.dir_local
        r = self.r if self.tool_frame else self.frame_rot
        return [r[0][0] * d[0] + r[0][1] * d[1] + r[0][2] * d[2],
                r[1][0] * d[0] + r[1][1] * d[1] + r[1][2] * d[2],
                r[2][0] * d[0] + r[2][1] * d[1] + r[2][2] * d[2]]

    def _pose_after(self, delta: float) -> list[list[float]]:
        ax = self._axis_base()
        p, r = self.p, self.r
        if not self.rotational:
            return [[r[0][0], r[0][1], r[0][2], p[0] + ax[0] * delta],
                    [r[1][0], r[1][1], r[1][2], p[1] + ax[1] * delta],
                    [r[2][0], r[2][1], r[2][2], p[2] + ax[2] * delta]]
        rot = axis_angle_rows(ax, math.radians(delta))
        nr = [[sum(rot[i][k] * r[k][j] for k in range(3)) for j in range(3)] for i in range(3)]
        return [nr[0] + [p[0]], nr[1] + [p[1]], nr[2] + [p[2]]]

    def _signed_gain(self, q: Joints) -> tuple[float, ...] | None:
        """deg/s of each joint per unit of jog speed (mm/s or deg/s) at q; None if singular."""
        ax = self._axis_base()
        twist = np.zeros(6)
        if self.rotational:
            twist[3:] = np.radians(ax)      # rad/s per deg/s, about an axis through the TCP
        else:
            twist[:3] = ax                  # mm/s per mm/s
        try:
            qdot = np.linalg.solve(self.robot.jacobian(q, self.tool), twist)
        except np.linalg.LinAlgError:
            return None
        return tuple(np.degrees(qdot).tolist())

    def _speed_window(self, q: Joints, w_old: Sequence[float], s_guess: float
                      ) -> tuple[float, float, str]:
        """The jog speeds s this cycle may take so that every joint stays within
        SHARE of its speed limit and changes its speed by at most SHARE of its
        acceleration limit: (lowest, highest, the joint that binds).

        The gain is the mean of the tangents at both ends of the step (the chord
        this cycle really takes): near a singularity it grows by a percent per
        cycle, which the start tangent alone would miss."""
        g0 = self._signed_gain(q)
        if g0 is None:
            return 1.0, 0.0, "the Jacobian is singular"
        q_end = tuple(a + b * s_guess * self.dt for a, b in zip(q, g0, strict=True))
        g1 = self._signed_gain(q_end)
        if g1 is None:
            return 1.0, 0.0, "the Jacobian is singular"
        g = [(a + b) / 2.0 for a, b in zip(g0, g1, strict=True)]
        lo, hi, why = 0.0, math.inf, ""
        dt = self.dt
        for i in range(len(g)):
            gi = g[i]
            if abs(gi) < 1e-12:
                continue
            vmax = self.SHARE * self._vmax[i]
            dv = self.SHARE * self._amax[i] * dt
            a, b = sorted(((w_old[i] - dv) / gi, (w_old[i] + dv) / gi))
            b = min(b, vmax / abs(gi))
            if b < hi:
                hi, why = b, f"J{i + 1}"
            lo = max(lo, a)
        return lo, hi, why

    def _singularity_scale(self, q: Joints) -> tuple[float, str]:
        sd = self.robot.singularity(q)
        t = self.thr
        worst, cause = 1.0, ""
        for dist, stop, warn, name, hint in (
            (sd.wrist_deg, t.wrist_stop_deg, t.wrist_warn_deg, "wrist",
             "jog J5 away from 0 first"),
            (sd.elbow_deg, t.elbow_stop_deg, t.elbow_warn_deg, "elbow",
             "jog J3 away from the stretched arm first"),
            (sd.shoulder_mm, t.shoulder_stop_mm, t.shoulder_warn_mm, "shoulder",
             "jog J1/J2 to move the wrist off the J1 axis first"),
        ):
            if dist < warn:
                f = max(0.0, (dist - stop) / (warn - stop))
                if f < worst:
                    worst, cause = f, f"near the {name} singularity: {hint}"
        return worst, cause

    def _start_brake(self, q_prev: Joints, cause: str) -> Joints:
        """Brake in joint space from the current joint speeds, within their limits."""
        v = [(a - b) / self.dt for a, b in zip(q_prev, self._q_before, strict=True)]
        self._stop_for(cause)
        self.brake = EStopRamp(self.robot, q_prev, v, self.dt, share=self.SHARE)
        return self.brake.step()

    def step(self, q_prev: Joints) -> Joints:
        q_out = self._step(q_prev)
        self._q_before = q_prev
        return q_out

    def _step(self, q_prev: Joints) -> Joints:
        if self.brake is not None:
            q = self.brake.step()
            if self.brake.standstill:
                self.done = True
            return q
        robot = self.robot
        ramp = self.ramp
        if not self.released and not self.stopping_cause:
            f, cause = self._singularity_scale(q_prev)
            if f <= CART_STOP_SCALE:
                self._stop_for(f"jog stopped {cause}")
            else:
                if cause:
                    self.warning = f"slowing {cause}"
                ramp.set_target_velocity(self.speed * min(1.0, CART_MIN_SPEED_SHARE + f) if cause
                                         else self.speed)
        prev_s = ramp.position
        ramp.step()
        # The joint-space window this cycle: near a singularity the joints, not
        # the Cartesian ramp, decide how fast the jog may go.
        w_old = [(a - b) / self.dt for a, b in zip(q_prev, self._q_before, strict=True)]
        lo, hi, joint = self._speed_window(q_prev, w_old, ramp.velocity)
        v = ramp.velocity
        if lo > hi + 1e-12:
            return self._start_brake(q_prev, f"jog stopped near a singularity: {joint} would "
                                             "exceed its acceleration limit")
        if v > hi or v < lo:
            v = min(hi, max(lo, v))
            ramp.override_state(prev_s + v * self.dt, v)
            if not self.stopping_cause and not self.released and hi < CART_STALL_SHARE * self.speed:
                self._stop_for(f"jog stopped: {joint} speed limit reached "
                               "(near a singularity)")
        s_now = ramp.position
        delta = s_now - prev_s
        if abs(delta) < CART_NO_STEP:
            if (self.released or self.stopping_cause) and ramp.standstill:
                self.done = True
            return q_prev
        pose = self._pose_after(delta)
        res = robot.inverse(pose, near=q_prev, tool=self.tool)
        cause = ""
        q_new: Joints | None = None
        if not res.ok or res.solution is None:
            cause = f"jog stopped: {res.reason}"
        else:
            q_new = tuple(float(v) for v in res.solution.q)
            if self.config is not None and res.solution.config != self.config:
                cause = "jog stopped: the next step would change the configuration (singularity)"
            else:
                m = robot.model
                share = CART_JOINT_SPEED_SHARE
                for i in range(robot.dof):
                    rate = abs(q_new[i] - q_prev[i]) / self.dt
                    if rate > m.max_speed_deg_s[i] * share:
                        cause = (f"jog stopped: J{i + 1} would exceed its speed limit "
                                 f"({rate:.0f} deg/s > {share * 100:g} % of "
                                 f"{m.max_speed_deg_s[i]:g} deg/s)")
                        break
                    margin = (CART_RANGE_PAD_DEG
                              + abs(q_new[i] - q_prev[i]) * CART_RANGE_LOOKAHEAD_CYCLES)
                    if q_new[i] > m.max_deg[i] - margin or q_new[i] < m.min_deg[i] + margin:
                        cause = f"jog stopped: J{i + 1} at its range limit"
                        break
        if cause or q_new is None:
            return self._start_brake(q_prev, cause)
        self.p = [pose[0][3], pose[1][3], pose[2][3]]
        self.r = [row[:3] for row in pose]
        if (self.released or self.stopping_cause) and ramp.standstill:
            self.done = True
        return q_new

    @property
    def standstill(self) -> bool:
        if self.brake is not None:
            return self.brake.standstill
        return self.ramp.standstill


class EStopRamp:
    """Category 1 stop: every joint decelerates at its max acceleration
    (the jerk limit may be ignored), independently, to standstill."""

    def __init__(self, robot: Robot, q: Joints, v: Sequence[float], dt_s: float,
                 share: float = 1.0) -> None:
        self.q = list(q)
        self.v = list(v)
        self.dt = dt_s
        self.a = tuple(a * share for a in robot.model.max_accel_deg_s2)
        self.lo, self.hi = robot.model.min_deg, robot.model.max_deg

    def step(self) -> Joints:
        dt = self.dt
        for i in range(len(self.v)):
            v = self.v[i]
            if v == 0.0:
                continue
            dv = self.a[i] * dt
            nv = v - dv if v > 0 else v + dv
            if (nv > 0) != (v > 0) or nv == 0.0:
                nv = 0.0
            self.q[i] += 0.5 * (v + nv) * dt
            self.q[i] = min(self.hi[i], max(self.lo[i], self.q[i]))
            self.v[i] = nv
        return tuple(self.q)

    @property
    def standstill(self) -> bool:
        return all(v == 0.0 for v in self.v)
