"""The plots: the sample history (ring, velocities, time reset), decimation that
keeps peaks, and the live panel: curves follow the robot, pause freezes them,
CSV and PNG exports are written atomically with the expected content."""

from __future__ import annotations

import os

import numpy as np
from PySide6.QtCore import Qt
from PySide6.QtGui import QImage

from er50hmi.hmi.plots import COLUMNS, SampleHistory, peak_decimate, y_range
from er50hmi.motion.samples import SAMPLE_DTYPE
from tests.hmi.test_view3d import move_auto


def _records(t: np.ndarray, q1: np.ndarray) -> np.ndarray:
    r = np.zeros(len(t), dtype=SAMPLE_DTYPE)
    r["t_s"] = t
    r["act_q_deg"][:, 0] = q1
    r["cmd_q_deg"][:, 0] = q1
    r["tcp_speed_mm_s"] = 5.0
    return r


def test_history_ring_velocity_and_reset():
    h = SampleHistory(100)
    t = np.arange(0, 250) * 0.002
    for chunk in np.array_split(np.arange(250), 7):
        h.append(_records(t[chunk], 10.0 * t[chunk]))   # J1 at 10 deg/s
    d = h.data
    assert len(d) == 100 and h.total == 250
    assert np.all(np.diff(d[:, 0]) > 0) and d[-1, 0] == t[-1]
    vel = d[:, COLUMNS.index("vel1_deg_s")]
    np.testing.assert_allclose(vel, 10.0, rtol=1e-6)
    assert len(h.window(0.05)) == 26                  # 50 ms of 2 ms samples (both ends)
    w = h.window(0.02, end_t=t[200])
    assert w[-1, 0] == t[200] and len(w) == 11
    # A new motion process starts its clock again: the history starts again.
    h.append(_records(np.array([0.0, 0.002]), np.array([1.0, 1.0])))
    assert len(h) == 2 and h.data[0, COLUMNS.index("act_q1_deg")] == 1.0


def test_decimation_keeps_spikes_and_the_newest_time():
    rows = np.zeros((10_000, len(COLUMNS)))
    rows[:, 0] = np.arange(10_000) * 0.002
    rows[4321, COLUMNS.index("ferr3_deg")] = 0.7     # one sample spike
    out = peak_decimate(rows, 400)
    assert len(out) <= 400
    assert out[:, COLUMNS.index("ferr3_deg")].max() == 0.7
    assert out[-1, 0] == rows[-1, 0]
    # The y range stays put while the data fits, and follows when it leaves.
    assert y_range((-1.0, 1.0), -0.5, 0.6, 0.1) is None
    assert y_range((0.0, 1.0), 0.0, 0.0, 1.0) is not None   # a line on the edge moves in
    lo, hi = y_range((-1.0, 1.0), 0.0, 5.0, 0.1)
    assert lo < 0.0 and hi > 5.0


def test_plots_follow_pause_and_export(hmi, tmp_path):
    plots = hmi.window.plots
    # Over a second of history before the move (a fast move alone may span less).
    hmi.wait(lambda: plots.history.total > 600, 10, "1.2 s of samples in the plots")
    hmi.power_on()
    move_auto(hmi, (20.0, 0.0, 0.0, 0.0, 20.0, 0.0))
    hmi.wait(lambda: plots.redraw_count > 0 and not plots._dirty, 3, "a redraw")
    hmi.settle(0.2)
    # The J1 curve ends at the actual J1; the velocity curve saw the move.
    x, y = plots.pos_curves[0].getData()
    assert len(x) > 10 and x[-1] == 0.0 and x[0] < -1.0
    assert abs(y[-1] - hmi.status.joints_deg[0]) < 0.05
    _, v = plots.vel_curves[0].getData()
    assert v.max() > 5.0                              # deg/s while it moved
    _, sp = plots.speed_curve.getData()
    assert sp.max() > 10.0                            # mm/s
    assert len(x) <= 2 * plots.plot_pos.getViewBox().width() + 2   # decimated to pixels

    # Pause freezes the curves while samples keep coming; Resume lets them run.
    hmi.qtbot.mouseClick(plots.pause_button, Qt.MouseButton.LeftButton)
    assert plots.paused and plots.pause_button.text() == "Resume"
    count, total = plots.redraw_count, plots.history.total
    move_auto(hmi, (25.0, 0.0, 0.0, 0.0, 20.0, 0.0))
    assert plots.history.total > total
    assert plots.redraw_count == count
    _, y_frozen = plots.pos_curves[0].getData()
    assert abs(y_frozen[-1] - 20.0) < 0.05
    plots.window_box.setCurrentIndex(0)               # another window: still the paused moment
    _, y_frozen = plots.pos_curves[0].getData()
    assert abs(y_frozen[-1] - 20.0) < 0.05
    hmi.qtbot.mouseClick(plots.pause_button, Qt.MouseButton.LeftButton)
    hmi.wait(lambda: plots.redraw_count > count, 3, "redraws after Resume")
    hmi.wait(lambda: abs(plots.pos_curves[0].getData()[1][-1] - 25.0) < 0.05, 3, "J1 at 25")

    # CSV: the columns, the rows of the window, J1 ending at 25; no temp file left.
    out = tmp_path / "exports"
    out.mkdir()
    csv = out / "run.csv"
    csv.write_text("old contents\n")
    plots.choose_csv_path = lambda: str(csv)
    hmi.qtbot.mouseClick(plots.csv_button, Qt.MouseButton.LeftButton)
    hmi.wait(lambda: plots.exports_running == 0, 10, "the CSV export")
    assert "Saved run.csv" in plots.message.text()
    lines = csv.read_text().splitlines()
    assert lines[0].split(",") == list(COLUMNS)
    data = np.loadtxt(csv, delimiter=",", skiprows=1)
    assert data.shape[1] == len(COLUMNS) and len(data) > 100
    assert abs(data[-1, COLUMNS.index("act_q1_deg")] - 25.0) < 0.05
    assert data[-1, 0] - data[0, 0] <= plots.window_s + 0.01
    assert np.all(np.diff(data[:, 0]) > 0)

    # PNG: an image of the plots; a cancelled dialog writes nothing.
    png = out / "plots.png"
    plots.choose_png_path = lambda: str(png)
    hmi.qtbot.mouseClick(plots.png_button, Qt.MouseButton.LeftButton)
    hmi.wait(lambda: plots.exports_running == 0, 10, "the PNG export")
    img = QImage(str(png))
    assert not img.isNull() and img.width() > 300 and img.height() > 80
    plots.choose_csv_path = lambda: ""
    hmi.qtbot.mouseClick(plots.csv_button, Qt.MouseButton.LeftButton)
    assert sorted(os.listdir(out)) == ["plots.png", "run.csv"]

    # An export that cannot be written says so.
    plots.export_csv(str(tmp_path / "missing" / "x.csv"))
    hmi.wait(lambda: plots.exports_running == 0, 10, "the failed export")
    assert "Export failed" in plots.message.text()
