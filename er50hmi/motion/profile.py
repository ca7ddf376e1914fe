"""Jerk-limited 1-DoF profiles on ruckig: the time scaling of every motion.

Owns ``PathProfile`` (u from 0 to 1 along a planned path, with override,
pause and resume acting on u alone so the motion stays on its path) and
``VelocityRamp`` (a jerk-limited ramp to a target velocity, used by jog).
Both advance one cycle per :meth:`step` and allocate nothing per cycle.
"""

from __future__ import annotations

from ruckig import ControlInterface, InputParameter, OutputParameter, Result, Ruckig


class PathProfile:
    """u(t) from 0 to 1 under velocity / acceleration / jerk limits on u."""

    def __init__(self, dt_s: float, v_max: float, a_max: float, j_max: float,
                 v_segments: tuple[float, ...] = ()) -> None:
        """``v_segments``: the allowed u-speed on each of n equal segments of the
        path; each cycle the profile takes the lowest one within a braking
        distance ahead, so it slows before (and only where) the path needs it."""
        self.v_max, self.a_max, self.j_max = v_max, a_max, j_max
        self.v_segments = v_segments
        self._v_now = v_max
        self._rk = Ruckig(1, dt_s)
        self._in = InputParameter(1)
        self._out = OutputParameter(1)
        inp = self._in
        inp.current_position = [0.0]
        inp.current_velocity = [0.0]
        inp.current_acceleration = [0.0]
        inp.target_position = [1.0]
        inp.target_velocity = [0.0]
        inp.target_acceleration = [0.0]
        inp.max_acceleration = [a_max]
        inp.max_jerk = [j_max]
        self.override = 1.0
        self.halted = False
        self.u = 0.0
        self.v = 0.0
        self.finished = False
        self._apply()

    def _apply(self) -> None:
        inp = self._in
        inp.max_velocity = [max(self._v_now * self.override, 1e-9)]
        inp.control_interface = (ControlInterface.Velocity if self.halted
                                 else ControlInterface.Position)

    def set_override(self, fraction: float) -> None:
        self.override = min(1.0, max(0.01, fraction))
        self._apply()

    def halt(self) -> None:
        """Decelerate along the path to standstill (pause / controlled stop)."""
        self.halted = True
        self._apply()

    def resume(self) -> None:
        self.halted = False
        self._apply()

    @property
    def standstill(self) -> bool:
        return abs(self.v) < 1e-12 and abs(self._in.current_acceleration[0]) < 1e-9

    def _look_ahead(self) -> None:
        seg = self.v_segments
        n = len(seg)
        if not n:
            return
        v = abs(self.v)
        a, j = self.a_max, self.j_max
        brake = (v * (v / a + a / j)) * 1.5 + 2.0 / n
        k0 = min(n - 1, int(self.u * n))
        k1 = min(n - 1, int((self.u + brake) * n))
        v_now = min(seg[k0:k1 + 1])
        if v_now != self._v_now:
            self._v_now = v_now
            self._in.max_velocity = [max(v_now * self.override, 1e-9)]

    def step(self) -> float:
        """Advance one cycle; returns the new u."""
        if self.finished:
            return self.u
        if not self.halted:
            self._look_ahead()
        res = self._rk.update(self._in, self._out)
        if res not in (Result.Working, Result.Finished):
            raise RuntimeError(f"ruckig path profile failed: {res}")
        out = self._out
        out.pass_to_input(self._in)
        u = out.new_position[0]
        self.v = out.new_velocity[0]
        if res == Result.Finished and not self.halted:
            u, self.v = 1.0, 0.0
            self.finished = True
        self.u = min(1.0, max(0.0, u))
        return self.u

    def duration_estimate_s(self) -> float:
        """The remaining time at the current limits (for progress readouts)."""
        return float(self._out.trajectory.duration) if self._out.trajectory else 0.0


class VelocityRamp:
    """A 1-DoF jerk-limited ramp of a position toward a target velocity."""

    def __init__(self, dt_s: float, position: float, a_max: float, j_max: float) -> None:
        self._rk = Ruckig(1, dt_s)
        self._in = InputParameter(1)
        self._out = OutputParameter(1)
        inp = self._in
        inp.control_interface = ControlInterface.Velocity
        inp.current_position = [position]
        inp.current_velocity = [0.0]
        inp.current_acceleration = [0.0]
        inp.target_velocity = [0.0]
        inp.target_acceleration = [0.0]
        inp.max_velocity = [1e9]
        inp.max_acceleration = [a_max]
        inp.max_jerk = [j_max]
        self.a_max, self.j_max = a_max, j_max
        self.position = position
        self.velocity = 0.0
        self.acceleration = 0.0

    def set_target_velocity(self, v: float) -> None:
        if self._in.target_velocity[0] != v:
            self._in.target_velocity = [v]

    @property
    def target_velocity(self) -> float:
        return self._in.target_velocity[0]

    def step(self) -> float:
        res = self._rk.update(self._in, self._out)
        if res not in (Result.Working, Result.Finished):
            raise RuntimeError(f"ruckig velocity ramp failed: {res}")
        out = self._out
        out.pass_to_input(self._in)
        self.position = out.new_position[0]
        self.velocity = out.new_velocity[0]
        self.acceleration = out.new_acceleration[0]
        return self.position

    def override_state(self, position: float, velocity: float) -> None:
        """Replace the state after a safety clamp (position/velocity cut)."""
        self._in.current_position = [position]
        self._in.current_velocity = [velocity]
        if abs(velocity) < abs(self.velocity):
            self._in.current_acceleration = [0.0]
        self.position, self.velocity = position, velocity

    def stopping_distance(self) -> float:
        """A conservative distance to brake from the current state."""
        v = abs(self.velocity)
        a, j = self.a_max, self.j_max
        return v * v / (2.0 * a) + v * a / j + abs(self.acceleration) ** 3 / (j * j)

    @property
    def standstill(self) -> bool:
        return abs(self.velocity) < 1e-9 and abs(self.acceleration) < 1e-6
