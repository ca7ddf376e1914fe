"""HMI benchmark: the real window on the simulated cell, under Xvfb (Mesa llvmpipe).

Run from the repository root::

    python bench/hmi.py            # 30 s window (about 2 minutes in all)
    python bench/hmi.py --quick    # 10 s window

Prints ONE JSON object with flat keys whose names carry the unit.

What runs
---------
The bench starts a private Xvfb, then the HMI in a child process (this file
with ``--child``): the real window of ``er50hmi.hmi.main.build`` with the 3D
view and plots docked and visible, the Program page shown, on its own motion
process (2 ms, SCHED_FIFO requested). The child:

1. reports when its window first painted and when the motion process was up
   (``hmi_first_frame_s``, ``hmi_connected_s``: from the parent's clock just
   before it started the child — a cold start of the interpreter included);
2. jogs J1 from the Joint jog page: press and release the J1 +/- HoldButtons
   with QTest mouse events, 0.8 s each, ``JOG_TRIALS`` times, in MANUAL;
   ``jog_start_latency_ms_*`` = press event to the first sample whose commanded
   J1 changed; ``jog_stop_latency_ms_*`` = release event to the first braking
   sample (commanded speed below 0.999 x the speed before the release);
3. E-stop: in AUTOMATIC, a J1 MoveJ of 180 deg at 100 %, the window's E-stop
   button clicked in cruise, ``ESTOP_TRIALS`` times; ``hmi_estop_latency_ms_*`` =
   press event to the first braking sample;
4. runs the reference experiment (``programs/paper_experiment.txt``) in
   AUTOMATIC through the program Executor with the window as it is (3D view
   following the joints, TCP trace, plots) for the window length, after a
   ``ResetCycleStats``: ``hmi_refresh_hz_median`` (controller timer ticks per
   second, median over 1 s bins), ``hmi_3d_fps_median`` (3D frames drawn per
   second while the robot moves), ``hmi_plot_hz_median`` (plot redraws per
   second), ``hmi_stall_max_ms`` (the largest gap of a 5 ms probe timer in the
   GUI thread, minus its period), ``hmi_cpu_percent`` (the HMI process's CPU time,
   all its threads, llvmpipe's included, over the window, % of one core) and
   ``cycle_lateness_p99_us_with_hmi`` (the worker's lateness p99 over the window).

Then the parent runs the same experiment for the same time on a headless motion
process (``cycle_lateness_p99_us_without_hmi``), the same machine, right after.
Samples' ``mono_s`` is the worker's ``time.monotonic()``: one clock with the
child's on Linux, so event-to-sample latencies are direct differences.

Targets (issue #9 §12): first frame <= 1.5 s, connected <= 2.5 s, refresh >= 60 Hz,
3D >= 25 fps, plots >= 10 Hz, stall <= 50 ms, CPU <= 70 %, jog start/stop p99 <= 20 ms,
E-stop p99 <= 15 ms, cycle lateness p99 with the HMI <= 200 µs.
"""

from __future__ import annotations

import argparse
import itertools
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "bench"))

from _client import first_braking, percentile  # noqa: E402
from _targets import finish, missed_targets  # noqa: E402

JOG_TRIALS = 20
JOG_HOLD_S = 0.8   # long enough to reach the jog speed: the stop is judged from cruise
ESTOP_TRIALS = 8
PERIOD_S = 0.002
PROBE_MS = 5
TARGETS = (
    ("hmi_first_frame_s", "<=", 1.5), ("hmi_connected_s", "<=", 2.5),
    ("hmi_refresh_hz_median", ">=", 60.0), ("hmi_3d_fps_median", ">=", 25.0),
    ("hmi_plot_hz_median", ">=", 10.0), ("hmi_stall_max_ms", "<=", 50.0),
    ("hmi_cpu_percent", "<=", 70.0), ("jog_start_latency_ms_p99", "<=", 20.0),
    ("jog_stop_latency_ms_p99", "<=", 20.0), ("hmi_estop_latency_ms_p99", "<=", 15.0),
    ("cycle_lateness_p99_us_with_hmi", "<=", 200.0),
)


def _cpu_s() -> float:
    with open("/proc/self/stat", encoding="ascii") as f:
        fields = f.read().rsplit(")", 1)[1].split()
    tick = os.sysconf("SC_CLK_TCK")
    return (int(fields[11]) + int(fields[12])) / tick


def _per_second(times: Sequence[float], t0: float, t1: float) -> float | None:
    """Median of the counts in whole 1 s bins of [t0, t1)."""
    n = int(t1 - t0)
    if n < 1:
        return None
    bins = [0] * n
    for t in times:
        k = int(t - t0)
        if 0 <= k < n:
            bins[k] += 1
    return float(statistics.median(bins))


def _summary(prefix: str, values: Sequence[float]) -> dict[str, Any]:
    if not values:
        return {f"{prefix}_n": 0, f"{prefix}_median": None, f"{prefix}_p99": None,
                f"{prefix}_max": None}
    return {f"{prefix}_n": len(values),
            f"{prefix}_median": round(statistics.median(values), 3),
            f"{prefix}_p99": round(percentile(values, 99.0), 3),
            f"{prefix}_max": round(max(values), 3)}


def _compile_experiment(robot: Any, tools: Any) -> Any:
    from er50hmi.program.compiler import compile_program

    path = ROOT / "programs" / "paper_experiment.txt"
    res = compile_program(path.read_text(encoding="utf-8"), file=str(path), robot=robot,
                          tools=dict(tools))
    if res.program is None:
        raise RuntimeError(f"the reference experiment does not compile: {res.diagnostics}")
    return res.program


# ---- the child: the HMI itself ---------------------------------------------------------------
class _Child:
    def __init__(self, t_parent: float, window_s: float) -> None:
        self.t_parent = t_parent
        self.window_s = window_s
        self.out: dict[str, Any] = {}
        self.samples: list[Any] = []

    def run(self) -> dict[str, Any]:
        from PySide6.QtCore import QEvent, QObject, QTimer

        from er50hmi.app import CellChoice
        from er50hmi.hmi.display import set_application_attributes
        from er50hmi.hmi.main import HmiOptions, build

        set_application_attributes()
        tmp = Path(tempfile.mkdtemp(prefix="er50hmi-bench-"))
        (tmp / "programs").mkdir()
        opts = HmiOptions(choice=CellChoice(cell_dir=str(tmp / "cell"), period_s=PERIOD_S),
                          programs_dir=str(tmp / "programs"), lang="en", page="program")
        app, window, ctx = build(opts, connect=True)    # as er50hmi starts it
        self.app, self.window, self.ctx = app, window, ctx
        window.confirm_close = lambda: True
        first: list[float] = []

        class PaintWatch(QObject):
            def eventFilter(self, obj: QObject, e: QEvent) -> bool:
                if e.type() == QEvent.Type.Paint and not first:
                    QTimer.singleShot(0, lambda: first.append(time.monotonic())
                                      if not first else None)
                return False

        watch = PaintWatch()
        window.installEventFilter(watch)
        window.resize(1600, 1000)
        window.show()
        ctl = ctx.controller
        ctl.samples_arrived.connect(self.samples.append)
        self._wait(lambda: bool(first), 20, "the first frame")
        self.out["hmi_first_frame_s"] = round(first[0] - self.t_parent, 3)
        self._wait(lambda: ctl.connected, 30, "the motion process")
        self.out["hmi_connected_s"] = round(time.monotonic() - self.t_parent, 3)
        try:
            self._jogs()
            self._estops()
            self._experiment()
        finally:
            window.close()
        return self.out

    # helpers
    def _wait(self, pred: Any, timeout_s: float, what: str) -> None:
        end = time.monotonic() + timeout_s
        while not pred():
            if time.monotonic() > end:
                raise RuntimeError(f"timed out waiting for {what}")
            self.app.processEvents()
            time.sleep(0.002)

    def _pump(self, seconds: float) -> None:
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            self.app.processEvents()
            time.sleep(0.002)

    def _records(self, since_mono: float) -> Any:
        import numpy as np

        recs = [r for r in self.samples if len(r) and r["mono_s"][-1] >= since_mono - 1.0]
        return np.concatenate(recs) if recs else np.zeros(0)

    def _flush_samples(self) -> None:
        # The sample ring flushes its batch when the robot is idle; wait for it.
        self._pump(0.3)

    def _send_ok(self, cmd: Any, pred: Any, what: str, timeout_s: float = 20.0) -> None:
        self.ctx.controller.send(cmd)
        self._wait(lambda: pred(self.ctx.controller.status), timeout_s, what)

    def _ready(self, mode: Any) -> None:
        from er50hmi.motion import commands as c

        ctl = self.ctx.controller
        st = ctl.status
        if st.estop_latched or st.group_state.name == "ERROR_STOP":
            self._wait(lambda: not ctl.status.braking, 10, "braking to end")
            self._send_ok(c.Reset(), lambda s: not s.estop_latched, "reset")
        if ctl.status.mode is not mode:
            self._send_ok(c.SetMode(mode=mode), lambda s: s.mode is mode, "mode")
        if not ctl.status.powered:
            self._send_ok(c.Power(on=True), lambda s: s.powered and
                          s.group_state.name == "STANDBY", "power on")

    def _moveto(self, joints: tuple[float, ...], speed: float = 100.0) -> None:
        from er50hmi.motion import commands as c

        ctl = self.ctx.controller
        self._ready(c.OperatingMode.AUTOMATIC)
        self._send_ok(c.MoveJ(joints_deg=joints, speed_percent=speed), lambda s: s.moving,
                      "MoveJ start", 5)
        self._wait(lambda: not ctl.status.moving, 30, "MoveJ end")

    def _jog_buttons(self) -> tuple[Any, Any]:
        from er50hmi.hmi.widgets import HoldButton

        page = self.window.pages["jog-joint"]
        plus = minus = None
        for b in page.findChildren(HoldButton):
            name = (b.objectName() + " " + b.text()).replace(" ", "")
            if "J1" in name and ("+" in name or "plus" in name.lower()):
                plus = b
            elif "J1" in name and ("-" in name or "−" in name or "minus" in name.lower()):
                minus = b
        if plus is None or minus is None:
            raise RuntimeError("the Joint jog page has no J1 +/- HoldButtons")
        return plus, minus

    def _jogs(self) -> None:
        from PySide6.QtCore import QPoint, Qt
        from PySide6.QtTest import QTest

        from er50hmi.motion import commands as c

        ctl = self.ctx.controller
        self._moveto((0.0, 0.0, 0.0, 0.0, 30.0, 0.0))
        self._send_ok(c.SetMode(mode=c.OperatingMode.MANUAL),
                      lambda s: s.mode is c.OperatingMode.MANUAL, "MANUAL")
        self._send_ok(c.SetSpeedMode(mode=c.SpeedMode.MIDDLE),
                      lambda s: s.speed_mode is c.SpeedMode.MIDDLE, "speed mode")
        self.window.show_page("jog-joint")
        self._pump(0.3)
        plus, minus = self._jog_buttons()
        starts: list[float] = []
        stops: list[float] = []
        errors: list[str] = []
        for i in range(JOG_TRIALS):
            button = plus if i % 2 == 0 else minus
            self._wait(lambda b=button: b.isEnabled(), 5, "the jog button enabled")
            center = QPoint(button.width() // 2, button.height() // 2)
            t_press = time.monotonic()
            QTest.mousePress(button, Qt.MouseButton.LeftButton, Qt.KeyboardModifier.NoModifier,
                             center)
            self._pump(JOG_HOLD_S)
            t_release = time.monotonic()
            QTest.mouseRelease(button, Qt.MouseButton.LeftButton,
                               Qt.KeyboardModifier.NoModifier, center)
            self._wait(lambda: not ctl.status.moving, 5, "the jog to stop")
            self._flush_samples()
            rec = self._records(t_press)
            try:
                import numpy as np

                q = rec["cmd_q_deg"][:, 0]
                mono = rec["mono_s"]
                moved = np.nonzero((mono[1:] > t_press) & (q[1:] != q[:-1]))[0]
                if not len(moved):
                    raise ValueError("J1 never moved after the press")
                starts.append((float(mono[1:][moved[0]]) - t_press) * 1000.0)
                (t_brake, _), _v = first_braking(rec, t_release, PERIOD_S)
                stops.append((t_brake - t_release) * 1000.0)
            except (ValueError, KeyError, IndexError) as exc:
                errors.append(str(exc))
            self.samples.clear()
        self.out.update(_summary("jog_start_latency_ms", starts))
        self.out.update(_summary("jog_stop_latency_ms", stops))
        if errors:
            self.out["jog_first_error"] = errors[0]

    def _estops(self) -> None:
        from PySide6.QtCore import QPoint, Qt
        from PySide6.QtTest import QTest

        from er50hmi.motion import commands as c

        ctl = self.ctx.controller
        button = self.window.safety.estop
        lat: list[float] = []
        errors: list[str] = []
        a = (-90.0, 10.0, 30.0, 0.0, 60.0, 0.0)
        b = (90.0, 10.0, 30.0, 0.0, 60.0, 0.0)
        for _ in range(ESTOP_TRIALS):
            self._moveto(a)
            self._send_ok(c.MoveJ(joints_deg=b, speed_percent=100.0),
                          lambda s: s.moving and s.progress > 0.3, "cruise", 10)
            center = QPoint(button.width() // 2, button.height() // 2)
            t = time.monotonic()
            QTest.mousePress(button, Qt.MouseButton.LeftButton, Qt.KeyboardModifier.NoModifier,
                             center)
            QTest.mouseRelease(button, Qt.MouseButton.LeftButton,
                               Qt.KeyboardModifier.NoModifier, center)
            self._wait(lambda: ctl.status.estop_latched and not ctl.status.braking, 10,
                       "the e-stop ramp")
            self._flush_samples()
            try:
                (t_brake, _), _v = first_braking(self._records(t), t, PERIOD_S)
                lat.append((t_brake - t) * 1000.0)
            except (ValueError, KeyError) as exc:
                errors.append(str(exc))
            self.samples.clear()
        self.out.update(_summary("hmi_estop_latency_ms", lat))
        if errors:
            self.out["estop_first_error"] = errors[0]

    def _experiment(self) -> None:
        from PySide6.QtCore import QTimer

        from er50hmi.motion import commands as c
        from er50hmi.program.executor import Executor

        ctl = self.ctx.controller
        self._ready(c.OperatingMode.AUTOMATIC)
        self.window.show_page("program")
        program = _compile_experiment(self.ctx.robot, self.ctx.plan.tools)
        ex = Executor(ctl.cell, program)
        probe: list[float] = []
        timer = QTimer()
        timer.setInterval(PROBE_MS)
        timer.timeout.connect(lambda: probe.append(time.monotonic()))
        ctl.send(c.ResetCycleStats())
        self._pump(0.2)
        view = getattr(self.window.view3d, "glwin", self.window.view3d)
        plots = self.window.plots
        timer.start()
        cpu0, t0 = _cpu_s(), time.monotonic()
        verdict = ex.run()
        if not verdict:
            raise RuntimeError(f"the experiment did not start: {verdict.reason}")
        # The window's own time histories are short rings (seconds): drained as they go.
        sources = {"ticks": ctl.tick_times, "frames": getattr(view, "frame_times", None),
                   "plots": getattr(plots, "redraw_times", None)}
        seen: dict[str, list[float]] = {k: [] for k in sources}
        moving_s: list[float] = []
        while time.monotonic() - t0 < self.window_s:
            if ctl.status.moving:
                moving_s.append(time.monotonic())
            self.app.processEvents()
            for key, ring in sources.items():
                if ring:
                    last = seen[key][-1] if seen[key] else t0
                    seen[key].extend(t for t in ring if t > last)
            time.sleep(0.001)
        ticks = seen["ticks"]
        t1 = time.monotonic()
        cpu1 = _cpu_s()
        timer.stop()
        status = ctl.status
        state_in_window = ex.state.value
        ex.stop()
        self._pump(0.5)
        gaps = [b - a for a, b in itertools.pairwise(probe)]
        frame_times = [t for t in seen["frames"] if t0 <= t < t1]
        plot_times = [t for t in seen["plots"] if t0 <= t < t1]
        self.out.update({
            "hmi_window_s": round(t1 - t0, 2),
            "hmi_refresh_hz_median": _per_second(ticks, t0, t1),
            "hmi_3d_fps_median": _per_second(frame_times, t0, t1)
            if hasattr(view, "frame_times") else None,
            "hmi_plot_hz_median": _per_second(plot_times, t0, t1)
            if hasattr(plots, "redraw_times") else None,
            "hmi_stall_max_ms": round(max(gaps) * 1000.0 - PROBE_MS, 2) if gaps else None,
            "hmi_cpu_percent": round((cpu1 - cpu0) / (t1 - t0) * 100.0, 1),
            "cycle_lateness_p99_us_with_hmi": round(status.cycle.lateness_p99_us, 1),
            "cycle_overruns_with_hmi": status.cycle.overruns,
            "realtime_with_hmi": status.cycle.realtime,
            "experiment_state_in_window": state_in_window,
            "experiment_moving_s": round(len({int(t - t0) for t in moving_s}), 1),
            "experiment_message": ex.status().message,
        })


def _child_main(t_parent: float, window_s: float, out_path: str) -> int:
    try:
        out = _Child(t_parent, window_s).run()
    except Exception as exc:  # reported to the parent, which prints it
        out = {"child_error": f"{type(exc).__name__}: {exc}"}
    Path(out_path).write_text(json.dumps(out), encoding="utf-8")
    return 0


# ---- the parent --------------------------------------------------------------------------------
def _without_hmi(window_s: float) -> dict[str, Any]:
    from er50hmi.app import CellChoice, plan_cell
    from er50hmi.motion import commands as c
    from er50hmi.motion.cell import Cell
    from er50hmi.program.executor import Executor

    plan = plan_cell(CellChoice())
    cell = Cell(transport="process", period_s=PERIOD_S, realtime=True,
                mode=c.OperatingMode.AUTOMATIC).start()
    try:
        cell.call(c.Power(on=True))
        ex = Executor(cell, _compile_experiment(plan.robot, plan.tools))
        cell.call(c.ResetCycleStats())
        ex.run()
        cell.keep_alive(window_s)
        st = cell.status()
        ex.stop()
        cell.keep_alive(0.5)
        return {"cycle_lateness_p99_us_without_hmi": round(st.cycle.lateness_p99_us, 1),
                "cycle_overruns_without_hmi": st.cycle.overruns}
    finally:
        cell.close()


def run(window_s: float) -> dict[str, Any]:
    from er50hmi.hmi.display import start_xvfb

    xvfb = start_xvfb()
    env = {**os.environ, "DISPLAY": xvfb.display, "QT_QPA_PLATFORM": "xcb"}
    fd, out_name = tempfile.mkstemp(prefix="er50hmi-bench-", suffix=".json")
    os.close(fd)
    try:
        t_parent = time.monotonic()
        proc = subprocess.run([sys.executable, __file__, "--child", "--t-parent",
                               repr(t_parent), "--window", str(window_s), "--out",
                               out_name], env=env, timeout=600, check=False)
        text = Path(out_name).read_text(encoding="utf-8")
        result: dict[str, Any] = json.loads(text) if text else {
            "child_error": f"the HMI child exited {proc.returncode} without a result"}
    finally:
        os.unlink(out_name)
        xvfb.stop()
    result.update(_without_hmi(window_s))
    result["machine_cpus"] = os.cpu_count()
    return result


def missed(out: dict[str, Any]) -> list[str]:
    found = []
    if "child_error" in out:
        found.append(f"the HMI run failed: {out['child_error']}")
    checks = []
    for key, op, target in TARGETS:
        value = out.get(key)
        if value is None:
            found.append(f"{key} not measured")
        else:
            checks.append((key, float(value), op, target))
    return found + missed_targets(checks)


def main(argv: Sequence[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--quick", action="store_true", help="a 10 s window")
    p.add_argument("--window", type=float, default=None, help="window length in s")
    p.add_argument("--no-fail", action="store_true", help="exit 0 on missed targets")
    p.add_argument("--child", action="store_true", help=argparse.SUPPRESS)
    p.add_argument("--t-parent", type=float, default=0.0, help=argparse.SUPPRESS)
    p.add_argument("--out", default="", help=argparse.SUPPRESS)
    args = p.parse_args(argv)
    window_s = args.window or (10.0 if args.quick else 30.0)
    if args.child:
        return _child_main(args.t_parent, window_s, args.out)
    result = run(window_s)
    finish(result, missed(result), ["--no-fail"] if args.no_fail else [])
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
