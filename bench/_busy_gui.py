"""A busy GUI for ``bench/motion.py``: a Qt process that repaints a pyqtgraph plot.

Imitates the HMI's trend plots at their worst: ``--curves`` curves of
``--points`` points each, new data every tick, repainted at ``--hz`` (30 Hz).
Each tick replaces every curve's data and forces a full render with
``QWidget.grab()`` (with ``QT_QPA_PLATFORM=offscreen`` nothing reaches a
screen, so a plain ``update()`` would never paint). The repaint runs on the
GUI thread, as the HMI's would.

Protocol with the bench (one JSON object per line on stdout):

- ``{"ready": true, ...}`` once the first frame has been rendered;
- ``{"frames": ..., "fps": ..., "cpu_share_pct": ..., ...}`` when it ends:
  after ``--duration`` seconds, on SIGTERM/SIGINT, or when its parent dies.
"""

from __future__ import annotations

import argparse
import json
import os
import signal
import sys
import time
from collections.abc import Sequence


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--hz", type=float, default=30.0, help="repaint rate (default 30)")
    parser.add_argument("--curves", type=int, default=6)
    parser.add_argument("--points", type=int, default=2000)
    parser.add_argument("--duration", type=float, default=600.0,
                        help="hard stop after this many seconds (default 600)")
    parser.add_argument("--antialias", action="store_true", help="antialiased curves")
    args = parser.parse_args(argv)

    os.environ.setdefault("QT_QPA_PLATFORM", "offscreen")
    import numpy as np
    import pyqtgraph as pg
    from PySide6.QtCore import QTimer
    from PySide6.QtWidgets import QApplication

    app = QApplication.instance() or QApplication([sys.argv[0]])
    pg.setConfigOptions(antialias=args.antialias)
    plot = pg.PlotWidget()
    plot.resize(1280, 720)
    plot.showGrid(x=True, y=True)
    plot.addLegend()
    plot.show()
    x = np.arange(args.points, dtype=float)
    rng = np.random.default_rng(1)
    curves = [plot.plot(x, np.zeros(args.points), pen=pg.intColor(i, args.curves),
                        name=f"J{i + 1}")
              for i in range(args.curves)]

    parent = os.getppid()
    stop = {"flag": False}
    state = {"frames": 0, "phase": 0.0, "frame_max_s": 0.0, "frame_sum_s": 0.0}
    t_start = time.monotonic()
    cpu_start = time.process_time()

    def on_signal(signum: int, frame: object) -> None:
        stop["flag"] = True

    signal.signal(signal.SIGTERM, on_signal)
    signal.signal(signal.SIGINT, on_signal)

    def tick() -> None:
        if (stop["flag"] or os.getppid() != parent
                or time.monotonic() - t_start > args.duration):
            app.quit()
            return
        t0 = time.perf_counter()
        state["phase"] += 0.05
        ph = state["phase"]
        for i, curve in enumerate(curves):
            y = (np.sin(x * (0.004 + 0.001 * i) + ph * (1 + 0.2 * i)) * (10 + i)
                 + rng.standard_normal(args.points) * 0.3)
            curve.setData(x, y)
        plot.grab()  # a full render of the widget, every tick
        dt = time.perf_counter() - t0
        state["frames"] += 1
        state["frame_sum_s"] += dt
        state["frame_max_s"] = max(state["frame_max_s"], dt)
        if state["frames"] == 1:
            print(json.dumps({"ready": True, "first_frame_ms": round(dt * 1e3, 2)}),
                  flush=True)

    timer = QTimer()
    timer.setInterval(max(1, round(1000.0 / args.hz)))
    timer.timeout.connect(tick)
    timer.start()
    app.exec()
    wall = time.monotonic() - t_start
    cpu = time.process_time() - cpu_start
    n = state["frames"]
    print(json.dumps({
        "frames": n,
        "wall_s": round(wall, 3),
        "fps": round(n / wall, 2) if wall > 0 else 0.0,
        "frame_ms_mean": round(state["frame_sum_s"] / n * 1e3, 2) if n else None,
        "frame_ms_max": round(state["frame_max_s"] * 1e3, 2),
        "cpu_share_pct": round(100.0 * cpu / wall, 1) if wall > 0 else 0.0,
    }), flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
