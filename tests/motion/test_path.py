"""Path geometry (LinePath, ArcPath) and the along-the-path reach check."""

from __future__ import annotations

import math

import numpy as np
import pytest

from er50hmi.kinematics.orientation import pose_to_matrix
from er50hmi.motion.path import (
    ArcPath,
    LinePath,
    PathError,
    PathFailure,
    check_path,
    drive,
    find_start,
    iter_check_path,
    sample_count,
)

from .helpers import Q_GENERAL, ROBOT, rotation_angle_deg


def tf(x: float, y: float, z: float, a: float = 0.0, b: float = 0.0, c: float = 0.0
       ) -> np.ndarray:
    return pose_to_matrix((x, y, z, a, b, c), "zyz")


# ---- line ------------------------------------------------------------------------------
def test_line_positions_length_and_distance() -> None:
    line = LinePath(tf(100, 200, 300), tf(400, 600, 300))
    assert line.kind == "line"
    assert line.length_mm == pytest.approx(500.0)
    assert line.position(0.0) == pytest.approx((100, 200, 300))
    assert line.position(1.0) == pytest.approx((400, 600, 300))
    assert line.position(0.5) == pytest.approx((250, 400, 300))
    assert line.distance_mm((250, 400, 300)) == pytest.approx(0.0, abs=1e-12)
    # 7 mm off the middle, perpendicular to the line (in its plane and out of it).
    n = np.array([-0.8, 0.6, 0.0])
    assert line.distance_mm(np.array((250, 400, 300)) + 7 * n) == pytest.approx(7.0)
    assert line.distance_mm((250, 400, 307)) == pytest.approx(7.0)
    # Beyond the ends the distance is to the end point (a segment, not a line).
    assert line.distance_mm((700, 1000, 300)) == pytest.approx(500.0)
    assert line.distance_mm((100, 200, 290)) == pytest.approx(10.0)


def test_line_orientation_slerps_about_one_axis() -> None:
    t0, t1 = tf(0, 0, 0, 10, 20, 30), tf(100, 0, 0, 40, 60, -20)
    line = LinePath(t0, t1)
    total = rotation_angle_deg(t0, t1)
    assert line.angle_deg == pytest.approx(total)
    assert rotation_angle_deg(line.pose(0.0), t0) < 1e-6
    assert rotation_angle_deg(line.pose(1.0), t1) < 1e-6
    for u in (0.25, 0.5, 0.75):
        r = line.pose(u)
        # Constant-axis interpolation: the angle is shared in proportion to u.
        assert rotation_angle_deg(t0, r) == pytest.approx(u * total, abs=1e-6)
        assert rotation_angle_deg(r, t1) == pytest.approx((1 - u) * total, abs=1e-6)
    rows = line.pose_rows(0.3)
    assert np.allclose(np.array(rows), line.pose(0.3)[:3])


def test_line_with_rotation_only_is_a_path() -> None:
    line = LinePath(tf(10, 20, 30, 0, 0, 0), tf(10, 20, 30, 0, 45, 0))
    assert line.length_mm == 0.0 and line.angle_deg == pytest.approx(45.0)
    assert line.distance_mm((10, 20, 35)) == pytest.approx(5.0)


def test_coincident_line_is_a_path_error() -> None:
    with pytest.raises(PathError, match="coincide"):
        LinePath(tf(1, 2, 3, 10, 20, 30), tf(1, 2, 3.0005, 10, 20, 30))
    assert issubclass(PathError, ValueError)


# ---- arc -------------------------------------------------------------------------------
def test_arc_through_the_via_point_radius_centre_and_length() -> None:
    # Three points on the circle of radius 100 about (0, 0, 500) in the plane z = 500.
    a, v, b = tf(100, 0, 500), tf(0, 100, 500), tf(-100, 0, 500)
    arc = ArcPath(a, v, b)
    assert arc.kind == "arc"
    assert arc.radius_mm == pytest.approx(100.0)
    assert arc.centre == pytest.approx((0, 0, 500), abs=1e-9)
    assert arc.sweep == pytest.approx(math.pi)
    assert arc.length_mm == pytest.approx(100 * math.pi)
    assert arc.position(0.0) == pytest.approx((100, 0, 500), abs=1e-9)
    assert arc.position(1.0) == pytest.approx((-100, 0, 500), abs=1e-9)
    # The via point is on the arc, at its share of the sweep.
    u_via = arc.via_angle / arc.sweep
    assert u_via == pytest.approx(0.5)
    assert arc.position(u_via) == pytest.approx((0, 100, 500), abs=1e-9)
    for u in np.linspace(0, 1, 11):
        p = np.array(arc.position(u))
        assert np.linalg.norm(p - np.array(arc.centre)) == pytest.approx(100.0)
        assert p[1] >= -1e-9  # the half through the via point, not the other one


def test_arc_major_sweep_when_the_via_is_on_the_far_side() -> None:
    r = 50.0
    pts = [(r * math.cos(t), r * math.sin(t), 0.0) for t in (0.0, math.radians(200), 1.5)]
    arc = ArcPath(tf(*pts[0]), tf(*pts[1]), tf(*pts[2]))
    assert arc.radius_mm == pytest.approx(r)
    assert arc.sweep > math.pi  # round the far side to reach the end
    u_via = arc.via_angle / arc.sweep
    assert arc.position(u_via) == pytest.approx(pts[1], abs=1e-9)
    assert arc.position(1.0) == pytest.approx(pts[2], abs=1e-9)


def test_arc_distance_function() -> None:
    arc = ArcPath(tf(100, 0, 500), tf(0, 100, 500), tf(-100, 0, 500))
    assert arc.distance_mm((0, -100, 500)) == pytest.approx(0.0, abs=1e-9)  # on the circle
    assert arc.distance_mm((0, 0, 500)) == pytest.approx(100.0)  # the centre
    assert arc.distance_mm((60, 80, 503)) == pytest.approx(3.0)  # above the circle
    assert arc.distance_mm((120, 160, 500)) == pytest.approx(100.0)  # outside, in plane
    assert arc.distance_mm((0, 104, 497)) == pytest.approx(5.0)


def test_arc_orientation_goes_from_start_to_end_and_ignores_the_via() -> None:
    t0, t1 = tf(100, 0, 500, 0, 30, 0), tf(-100, 0, 500, 0, 60, 0)
    arc = ArcPath(t0, tf(0, 100, 500, 90, 90, 90), t1)
    assert rotation_angle_deg(arc.pose(0.0), t0) < 1e-6
    assert rotation_angle_deg(arc.pose(1.0), t1) < 1e-6
    assert arc.angle_deg == pytest.approx(30.0)


@pytest.mark.parametrize(("a", "v", "b", "words"), [
    ((0, 0, 0), (0, 0, 0.0005), (100, 50, 0), ("start and via", "coincide")),
    ((0, 0, 0), (100, 50, 0), (100, 50.0005, 0), ("via and end", "coincide")),
    ((0, 0, 0), (100, 50, 0), (0, 0, 0), ("start and end", "coincide")),
    ((0, 0, 0), (50, 50, 50), (100, 100, 100), ("collinear",)),
    ((0, 0, 0), (50, 0, 0.0001), (100, 0, 0), ("collinear",)),
])
def test_degenerate_arcs_are_path_errors(a, v, b, words) -> None:
    with pytest.raises(PathError) as err:
        ArcPath(tf(*a), tf(*v), tf(*b))
    text = str(err.value)
    assert "degenerate" in text
    for w in words:
        assert w in text


# ---- reach check -----------------------------------------------------------------------
def test_check_path_accepts_a_reachable_line_and_tracks_it() -> None:
    t0 = ROBOT.forward(Q_GENERAL)
    t1 = t0.copy()
    t1[:3, 3] += (-200.0, 100.0, -50.0)
    line = LinePath(t0, t1)
    chk = check_path(ROBOT, line, Q_GENERAL)
    assert chk.ok and chk.kind == "ok" and chk.fraction == 1.0
    n = sample_count(line)
    assert n == math.ceil(line.length_mm / 2.0)
    assert len(chk.samples_u) == len(chk.samples_q) == n + 1
    assert chk.samples_u[0] == 0.0 and chk.samples_u[-1] == 1.0
    assert np.all(np.diff(chk.samples_u) > 0)
    end = ROBOT.forward(chk.q_end_deg)
    assert np.linalg.norm(end[:3, 3] - t1[:3, 3]) < 1e-6
    for u, q in zip(chk.samples_u[::10], chk.samples_q[::10], strict=True):
        assert line.distance_mm(ROBOT.forward(q)[:3, 3]) < 1e-6
        assert np.linalg.norm(ROBOT.forward(q)[:3, 3] - line.position(u)) < 1e-6


def test_check_path_reports_where_a_joint_leaves_its_range() -> None:
    q0 = (0.0, -20.0, 30.0, 0.0, 115.0, 0.0)
    line = LinePath(ROBOT.forward(q0), ROBOT.forward((0.0, -20.0, 30.0, 0.0, 125.0, 0.0)))
    chk = check_path(ROBOT, line, q0)
    assert not chk.ok and chk.kind == "out_of_range" and chk.joint == 5
    assert 0.4 < chk.fraction < 0.6 and chk.value_deg > 120.0
    assert f"at {100 * chk.fraction:.1f} % of the line" in chk.reason
    assert "J5" in chk.reason and "above max 120" in chk.reason


def test_check_path_reports_where_it_crosses_the_wrist_singularity() -> None:
    q0 = (15.0, -20.0, 30.0, 10.0, 10.0, 20.0)
    line = LinePath(ROBOT.forward(q0), ROBOT.forward((15.0, -20.0, 30.0, 10.0, -10.0, 20.0)))
    chk = check_path(ROBOT, line, q0)
    assert not chk.ok and chk.kind == "singular" and chk.joint == 5
    assert chk.fraction == pytest.approx(0.5)
    assert "at 50.0 % of the line" in chk.reason and "wrist singularity" in chk.reason


def test_check_path_reports_an_unreachable_part() -> None:
    t0 = ROBOT.forward(Q_GENERAL)
    t1 = t0.copy()
    t1[:3, 3] += (2000.0, 0.0, 0.0)  # far outside the workspace
    chk = check_path(ROBOT, LinePath(t0, t1), Q_GENERAL)
    assert not chk.ok and chk.kind == "unreachable" and 0.0 < chk.fraction < 1.0
    assert "%" in chk.reason and "unreachable" in chk.reason


def test_check_path_refuses_start_joints_off_the_path() -> None:
    t0 = ROBOT.forward(Q_GENERAL)
    t1 = t0.copy()
    t1[:3, 3] += (50.0, 0.0, 0.0)
    q_off = (16.0, *Q_GENERAL[1:])
    chk = check_path(ROBOT, LinePath(t0, t1), q_off)
    assert not chk.ok and chk.kind == "start_mismatch" and "mm away" in chk.reason


def test_find_start_finds_a_feasible_configuration() -> None:
    t0 = ROBOT.forward(Q_GENERAL)
    t1 = t0.copy()
    t1[:3, 3] += (-100.0, 0.0, 0.0)
    q, chk = find_start(ROBOT, LinePath(t0, t1), Q_GENERAL)
    assert q is not None and chk.ok
    assert np.allclose(q, Q_GENERAL, atol=1e-6)  # the nearest solution is the start itself


def test_a_failure_has_a_kind_member_and_its_detail_without_the_location() -> None:
    """Callers compose messages from fields (kind, fraction, joint, detail), never by
    parsing the reason; the str Enum keeps comparisons with the old strings working."""
    q0 = (15.0, -20.0, 30.0, 10.0, 10.0, 20.0)
    line = LinePath(ROBOT.forward(q0), ROBOT.forward((15.0, -20.0, 30.0, 10.0, -10.0, 20.0)))
    chk = check_path(ROBOT, line, q0)
    assert chk.kind is PathFailure.SINGULAR and chk.kind == "singular"
    assert chk.detail.startswith("wrist singularity (J5 = ")
    assert chk.reason == f"at 50.0 % of the line: {chk.detail}"
    ok = check_path(ROBOT, LinePath(ROBOT.forward(Q_GENERAL), ROBOT.forward(Q_GENERAL) + np.array(
        [[0, 0, 0, 50.0], [0, 0, 0, 0], [0, 0, 0, 0], [0, 0, 0, 0]])), Q_GENERAL)
    assert ok.ok and ok.kind is PathFailure.OK and ok.detail == ""


def test_drive_runs_a_planning_generator_to_its_value() -> None:
    t0 = ROBOT.forward(Q_GENERAL)
    t1 = t0.copy()
    t1[:3, 3] += (50.0, 0.0, 0.0)
    line = LinePath(t0, t1)
    stepped = drive(iter_check_path(ROBOT, line, Q_GENERAL))
    assert stepped == check_path(ROBOT, line, Q_GENERAL) and stepped.ok
