"""Plan scheduling: motion commands waiting to be planned, planned motions waiting to run.

Owns the two queues between a motion command and its motion: commands being
planned (each plan is a generator the worker advances in the slack of its
cycles, so planning never delays a setpoint) and planned motions in order.
Each plan starts where the previous one ends. The worker pops the next motion
when the active one is done and answers the replies this module produces.
"""

from __future__ import annotations

import time
from collections import deque
from collections.abc import Callable, Generator
from dataclasses import dataclass
from typing import Any

import numpy as np

from er50hmi.kinematics.robot import Robot
from er50hmi.motion import commands as c
from er50hmi.motion.motions import (
    CartesianMotion,
    DwellMotion,
    JointLineMotion,
    Motion,
    WaitInputMotion,
)
from er50hmi.motion.path import ArcPath, LinePath, PathError
from er50hmi.motion.planner import (
    CartesianPlan,
    JointPlan,
    PlanContext,
    Rejection,
    plan_cartesian,
    plan_movej,
)
from er50hmi.motion.status import Reply, ReplyKind

Joints = tuple[float, ...]
PLANNED_COMMANDS = (c.MoveJ, c.MoveL, c.MoveC, c.Dwell, c.WaitInput, c.Home)


@dataclass
class PendingPlan:
    """A motion command being planned (or waiting for its turn to be planned)."""

    cmd: c.Command
    gen: Generator[None, None, Any] | None = None
    q_start: Joints | None = None


@dataclass(frozen=True)
class QueuedMotion:
    """A planned motion waiting for its turn."""

    cmd: c.Command
    motion: Motion


class PlannerBug(Exception):
    """An exception inside a planner: the command is refused and the worker brakes."""

    def __init__(self, cmd: c.Command, exc: BaseException) -> None:
        super().__init__(f"{cmd.type_name} {cmd.id}: {type(exc).__name__}: {exc}")
        self.cmd = cmd
        self.original = exc


class PlanScheduler:
    def __init__(self, robot: Robot, dt_s: float, emit: Callable[[Reply], None]) -> None:
        self.robot = robot
        self.dt = dt_s
        self.emit = emit
        self.planning: deque[PendingPlan] = deque()
        self.queue: deque[QueuedMotion] = deque()
        self.plan_end_q: Joints | None = None
        # The digital inputs now (the worker sets it to read its bus inputs).
        self.read_inputs: Callable[[], int] = lambda: 0

    @property
    def busy(self) -> bool:
        """Something is being planned or waits to run."""
        return bool(self.planning or self.queue)

    def __len__(self) -> int:
        return len(self.planning) + len(self.queue)

    def submit(self, cmd: c.Command) -> None:
        self.planning.append(PendingPlan(cmd))

    def pop_next(self) -> QueuedMotion | None:
        return self.queue.popleft() if self.queue else None

    def motions(self) -> list[Motion]:
        return [q.motion for q in self.queue]

    def abort(self, reason: str) -> None:
        """Reject what is being planned, fail what is queued."""
        for p in self.planning:
            self.emit(Reply(p.cmd.id, ReplyKind.REJECTED, reason, p.cmd.type_name))
        self.planning.clear()
        for q in self.queue:
            self.emit(Reply(q.cmd.id, ReplyKind.FAILED, reason, q.cmd.type_name))
        self.queue.clear()
        self.plan_end_q = None

    def plan_in_slack(self, budget_end_ns: int | None, *, cmd_q: Joints, active: bool,
                      tool: np.ndarray | None, manual: bool, override: float) -> None:
        """Advance the plans until the budget is spent (None: until all are planned).

        Raises :class:`PlannerBug` when a planner raises anything but a
        :class:`PathError` (after refusing that command).
        """
        while self.planning:
            if budget_end_ns is not None and time.monotonic_ns() >= budget_end_ns:
                return
            p = self.planning[0]
            try:
                if p.gen is None:
                    # Each plan starts where the previous one ends.
                    after = self.plan_end_q is not None and (active or bool(self.queue))
                    p.q_start = self.plan_end_q if after else cmd_q
                    p.gen = self._make_plan(p.cmd, p.q_start, PlanContext(self.robot, tool,
                                                                          manual))
                next(p.gen)
            except StopIteration as stop:
                self.planning.popleft()
                self._planned(p, stop.value, tool, override, cmd_q)
            except PathError as exc:
                self.planning.popleft()
                self.emit(Reply(p.cmd.id, ReplyKind.REJECTED, str(exc), p.cmd.type_name))
            except Exception as exc:
                self.planning.popleft()
                self.emit(Reply(p.cmd.id, ReplyKind.REJECTED,
                                f"internal planning error: {type(exc).__name__}: {exc}",
                                p.cmd.type_name))
                raise PlannerBug(p.cmd, exc) from exc

    def _make_plan(self, cmd: c.Command, q0: Joints, ctx: PlanContext
                   ) -> Generator[None, None, Any]:
        robot = self.robot
        if isinstance(cmd, c.Dwell):
            return _const(cmd.seconds)
        if isinstance(cmd, c.WaitInput):
            return _const(cmd)
        if isinstance(cmd, c.Home):
            return plan_movej(ctx, q0, robot.model.home_deg, cmd.speed_percent)
        if isinstance(cmd, c.MoveJ):
            if (cmd.joints_deg is None) == (cmd.pose is None):
                return _const(Rejection("MoveJ needs either joints or a pose"))
            if cmd.joints_deg is not None:
                return plan_movej(ctx, q0, cmd.joints_deg, cmd.speed_percent)
            target = self._ik_target(cmd.pose, q0, cmd.config, ctx.tool)  # type: ignore[arg-type]
            if isinstance(target, Rejection):
                return _const(target)
            return plan_movej(ctx, q0, target, cmd.speed_percent)
        t0 = robot.forward(q0, ctx.tool)
        if isinstance(cmd, c.MoveL):
            path = LinePath(t0, robot.pose_to_matrix(cmd.pose))
        elif isinstance(cmd, c.MoveC):
            path = ArcPath(t0, robot.pose_to_matrix(cmd.via), robot.pose_to_matrix(cmd.pose))
        else:
            return _const(Rejection(f"cannot plan {cmd.type_name}"))
        return plan_cartesian(ctx, path, q0, cmd.speed_mm_s, cmd.orient_speed_deg_s)

    def _ik_target(self, pose: tuple[float, ...], q0: Joints,
                   config: tuple[str, str, str] | None, tool: np.ndarray | None
                   ) -> Joints | Rejection:
        robot = self.robot
        t = robot.pose_to_matrix(pose)
        if config is None:
            res = robot.inverse(t, near=q0, tool=tool)
            if not res.ok or res.q_deg is None:
                return Rejection(f"MoveJ target: {res.reason}")
            return tuple(float(v) for v in res.q_deg)
        sols = [s for s in robot.inverse_all(t, tool=tool, q4_hint_deg=q0[3])
                if s.in_range and s.config == tuple(config)]
        if not sols:
            return Rejection(f"MoveJ target: no in-range solution with configuration {config}")
        best = min(sols, key=lambda s: sum((a - b) ** 2 for a, b in zip(s.q, q0, strict=True)))
        return tuple(float(v) for v in best.q)

    def _planned(self, p: PendingPlan, plan: Any, tool: np.ndarray | None, override: float,
                 cmd_q: Joints) -> None:
        cmd = p.cmd
        if isinstance(plan, Rejection):
            self.emit(Reply(cmd.id, ReplyKind.REJECTED, plan.reason, cmd.type_name))
            return
        tag = int(getattr(cmd, "tag", 0))
        motion: Motion
        if isinstance(plan, JointPlan):
            kind = "Home" if isinstance(cmd, c.Home) else "MoveJ"
            motion = JointLineMotion(cmd.id, plan, self.dt, tag, kind)
            end = plan.q1
        elif isinstance(plan, CartesianPlan):
            motion = CartesianMotion(cmd.id, plan, self.robot, tool, self.dt, tag)
            end = plan.q1
        elif isinstance(plan, c.WaitInput):
            motion = WaitInputMotion(cmd.id, plan.channel, plan.on,
                                     None if plan.timeout_s is None else float(plan.timeout_s),
                                     self.dt, self.read_inputs, tag)
            end = p.q_start if p.q_start is not None else cmd_q
        else:
            motion = DwellMotion(cmd.id, float(plan), self.dt, tag)
            end = p.q_start if p.q_start is not None else cmd_q
        motion.set_override(override)
        self.queue.append(QueuedMotion(cmd, motion))
        self.plan_end_q = tuple(end)
        self.emit(Reply(cmd.id, ReplyKind.ACCEPTED, "", cmd.type_name))


def _const(value: Any) -> Generator[None, None, Any]:
    return value
    yield  # pragma: no cover - makes this a generator
