"""TCP (4-point) and user-frame (3-point) calibration: known tools and frames recovered
from the real ER50 model with touch noise, degenerate inputs refused with the reason."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from er50hmi.kinematics import Frame, Robot, invert
from er50hmi.kinematics.calibration import (
    DEFAULT_TCP_TOLERANCE_MM,
    MIN_PAIR_ANGLE_DEG,
    MIN_SPREAD_DEG,
    calibrate_tcp,
    calibrate_user_frame,
    tool_pose_from_tcp,
)
from er50hmi.kinematics.orientation import pose_to_matrix, rotation_angle_deg
from er50hmi.kinematics.robotfile import CONVENTIONS

TCP_MM = np.array([12.5, -30.0, 180.0])
TIP_MM = np.array([1300.0, 100.0, 1000.0])
NOISE_MM = 0.02        # uniform per coordinate of every recorded flange position
NOISE_DEG = 0.001      # orientation noise of every recorded flange pose
PROPERTY = settings(max_examples=150, deadline=None)


def _tool() -> np.ndarray:
    t = np.eye(4)
    t[:3, 3] = TCP_MM
    return t


def _tcp_orientations(n: int, tilt_deg: float, seed: int, spin_deg: float = 90.0
                      ) -> list[np.ndarray]:
    """n TCP orientations: tool z pointing down, tilted by tilt_deg towards n azimuths,
    each turned about the tool axis by a random angle up to spin_deg (as an operator would)."""
    rng = np.random.default_rng(seed)
    down = Rotation.from_euler("y", 180.0, degrees=True)
    out = []
    for k in range(n):
        az = 2.0 * math.pi * k / n
        tilt = Rotation.from_rotvec(math.radians(tilt_deg) * np.array([math.cos(az),
                                                                       math.sin(az), 0.0]))
        spin = Rotation.from_euler("z", rng.uniform(-spin_deg, spin_deg), degrees=True)
        out.append((tilt * down * spin).as_matrix())
    return out


def _touch_joints(robot: Robot, rotations: list[np.ndarray]) -> list[np.ndarray]:
    """In-range joints that put the TCP of the tool on TIP_MM in each orientation."""
    joints = []
    for rot in rotations:
        tcp2base = np.eye(4)
        tcp2base[:3, :3], tcp2base[:3, 3] = rot, TIP_MM
        res = robot.inverse(tcp2base @ invert(_tool()), near=[0.0, 0.0, 0.0, 0.0, 90.0, 0.0])
        assert res.ok, res.reason
        np.testing.assert_allclose(robot.forward(res.q_deg, _tool())[:3, 3], TIP_MM, atol=1e-9)
        joints.append(res.q_deg)
    return joints


def _noisy(flanges: list[np.ndarray], rng: np.random.Generator) -> list[np.ndarray]:
    out = []
    for f in flanges:
        g = f.copy()
        g[:3, 3] += rng.uniform(-NOISE_MM, NOISE_MM, 3)
        axis = rng.normal(size=3)
        turn = Rotation.from_rotvec(math.radians(NOISE_DEG) * axis / np.linalg.norm(axis))
        g[:3, :3] = f[:3, :3] @ turn.as_matrix()
        out.append(g)
    return out


@pytest.fixture(scope="module")
def touches(robot: Robot) -> dict[tuple[int, float], list[np.ndarray]]:
    """Flange poses (Robot.forward of in-range joints) for n = 4..8 at 30 and 45 deg tilt."""
    out = {}
    for n in range(4, 9):
        for tilt in (30.0, 45.0):
            joints = _touch_joints(robot, _tcp_orientations(n, tilt, seed=n))
            out[(n, tilt)] = [robot.forward(q) for q in joints]
    return out


# ---- TCP ------------------------------------------------------------------------------
@pytest.mark.parametrize("n", range(4, 9))
def test_known_tcp_recovered_exactly_from_exact_poses(touches, n: int) -> None:
    res = calibrate_tcp(touches[(n, 30.0)])
    assert res.ok, res.reason
    np.testing.assert_allclose(res.tcp_offset_mm, TCP_MM, atol=1e-6)
    np.testing.assert_allclose(res.tip_base_mm, TIP_MM, atol=1e-6)
    assert len(res.residuals_mm) == n
    assert res.max_residual_mm < 1e-6
    assert res.max_pair_angle_deg >= MIN_PAIR_ANGLE_DEG
    assert res.spread_deg >= MIN_SPREAD_DEG
    assert 1.0 <= res.condition_number < 10.0


@pytest.mark.parametrize("tilt", [30.0, 45.0])
@pytest.mark.parametrize("n", range(4, 9))
def test_known_tcp_recovered_from_noisy_poses(touches, n: int, tilt: float) -> None:
    flanges = touches[(n, tilt)]
    rng = np.random.default_rng(100 + n)
    errors, uncertainties, estimates = [], [], []
    for _ in range(30):
        res = calibrate_tcp(_noisy(flanges, rng))
        assert res.ok, res.reason
        # One touch error is at most 0.035 mm (0.02 per coordinate) plus 0.003 mm from
        # the 0.001 deg orientation noise at 180 mm: so are the residuals.
        assert len(res.residuals_mm) == n
        assert res.max_residual_mm <= 0.07
        assert res.rms_residual_mm <= res.max_residual_mm
        errors.append(float(np.linalg.norm(np.subtract(res.tcp_offset_mm, TCP_MM))))
        uncertainties.append(res.tcp_uncertainty_mm)
        estimates.append(res.tcp_offset_mm)
        assert np.linalg.norm(np.subtract(res.tip_base_mm, TIP_MM)) <= 0.08
    # A single calibration is off by about the touch error (the least-squares gain is
    # 1 to 2 for orientations this far apart; measured RMS 0.011 to 0.024 mm): 0.01 mm
    # from 0.02 mm noise holds for the mean of the 30 calibrations, which has no bias.
    assert max(errors) <= 0.06
    assert float(np.sqrt(np.mean(np.square(errors)))) <= 0.03
    assert np.linalg.norm(np.mean(estimates, axis=0) - TCP_MM) <= 0.01
    # The uncertainty reported to the operator covers the true error (three times the
    # one-sigma value estimated from only 3N - 6 residual components: measured 28..30/30).
    covered = sum(e <= 3.0 * u for e, u in zip(errors, uncertainties, strict=True))
    assert covered >= 26


def test_calibrated_tool_puts_the_tcp_on_the_tip(robot: Robot) -> None:
    joints = _touch_joints(robot, _tcp_orientations(5, 40.0, seed=7))
    res = calibrate_tcp([robot.forward(q) for q in joints])
    assert res.ok, res.reason
    for conv in CONVENTIONS:
        pose = tool_pose_from_tcp(res.tcp_offset_mm, conv)
        assert pose[3:] == (0.0, 0.0, 0.0)
        tool = Frame("probe", "tool", pose, conv)
        for q in joints:
            np.testing.assert_allclose(robot.forward(q, tool.matrix)[:3, 3], TIP_MM, atol=1e-6)


def test_tool_pose_keeps_a_given_orientation() -> None:
    rot = pose_to_matrix((0.0, 0.0, 0.0, 15.0, 35.0, -60.0))[:3, :3]
    pose = tool_pose_from_tcp(TCP_MM, "zyz", rotation=rot)
    m = Frame("t", "tool", pose).matrix
    np.testing.assert_allclose(m[:3, :3], rot, atol=1e-12)
    np.testing.assert_allclose(m[:3, 3], TCP_MM, atol=1e-12)
    with pytest.raises(ValueError, match="3 finite numbers"):
        tool_pose_from_tcp((1.0, math.nan, 2.0))
    with pytest.raises(ValueError, match="convention"):
        tool_pose_from_tcp(TCP_MM, "abc")
    with pytest.raises(ValueError, match="rotation"):
        tool_pose_from_tcp(TCP_MM, rotation=2.0 * np.eye(3))


@pytest.mark.parametrize(("n", "bad"), [(4, 0), (4, 2), (6, 5)])
def test_a_point_off_the_tip_is_refused_and_named(touches, n: int, bad: int) -> None:
    flanges = _noisy(touches[(n, 30.0)], np.random.default_rng(bad))
    flanges[bad] = flanges[bad].copy()
    flanges[bad][:3, 3] += (2.0, -1.5, 1.0)    # the tip was bumped before this touch
    res = calibrate_tcp(flanges)
    assert not res.ok
    assert res.kind == "residual"
    assert res.suspect_index == bad
    assert f"point {bad + 1} fits worst" in res.reason
    assert f"tolerance {DEFAULT_TCP_TOLERANCE_MM:g} mm" in res.reason
    assert res.max_residual_mm > DEFAULT_TCP_TOLERANCE_MM
    assert f"largest residual {res.max_residual_mm:.3f} mm" in res.reason
    assert len(res.residuals_mm) == n and res.tcp_offset_mm is not None
    # A caller with a coarser tolerance gets the (poor) solution.
    assert calibrate_tcp(flanges, tolerance_mm=5.0).ok


def test_fewer_than_four_poses_refused(touches) -> None:
    res = calibrate_tcp(touches[(4, 30.0)][:3])
    assert (res.ok, res.kind) == (False, "too_few")
    assert res.reason == ("4 flange poses needed (the same tip touched from 4 orientations), "
                          "got 3")


def test_identical_orientations_refused(robot: Robot) -> None:
    # The same orientation, the flange moved: no information on the TCP at all.
    base = robot.forward([0.0, 0.0, 0.0, 0.0, 90.0, 0.0])
    flanges = []
    for dx in (0.0, 10.0, 20.0, 30.0):
        f = base.copy()
        f[0, 3] += dx
        flanges.append(f)
    res = calibrate_tcp(flanges)
    assert (res.ok, res.kind) == (False, "too_similar")
    assert "the largest angle between two of the 4 poses is 0.0 deg" in res.reason
    assert f"at least {MIN_PAIR_ANGLE_DEG:g} deg needed" in res.reason


def test_small_tilts_refused_with_the_measured_angle(robot: Robot) -> None:
    rotations = _tcp_orientations(4, 6.0, seed=3, spin_deg=5.0)
    res = calibrate_tcp([robot.forward(q) for q in _touch_joints(robot, rotations)])
    assert (res.ok, res.kind) == (False, "too_similar")
    assert res.max_pair_angle_deg < MIN_PAIR_ANGLE_DEG
    assert f"is {res.max_pair_angle_deg:.1f} deg (points " in res.reason


def test_turning_only_joint_6_refused(robot: Robot) -> None:
    # J6 alone turns the flange about its own z: the TCP's z offset is not observable.
    flanges = [robot.forward([5.0, -10.0, 20.0, 0.0, 60.0, q6]) for q6 in (0, 90, 180, 270)]
    res = calibrate_tcp(flanges)
    assert (res.ok, res.kind) == (False, "one_axis")
    assert res.max_pair_angle_deg == pytest.approx(180.0)
    np.testing.assert_allclose(res.weakest_axis, (0.0, 0.0, 1.0), atol=1e-9)
    assert "along the flange direction (0.00, 0.00, 1.00) they differ by 0.0 deg" in res.reason
    assert "tilt the tool about a second axis" in res.reason


def test_non_finite_and_malformed_poses_refused(touches) -> None:
    flanges = [f.copy() for f in touches[(4, 30.0)]]
    flanges[2][1, 3] = math.nan
    res = calibrate_tcp(flanges)
    assert (res.kind, res.reason) == ("not_finite", "point 3 of 4: entry [1][3] of its flange "
                                                    "pose is nan")
    flanges[2] = touches[(4, 30.0)][2].copy()
    flanges[1][:3, :3] *= 1.01
    res = calibrate_tcp(flanges)
    assert res.kind == "bad_input" and res.reason.startswith("point 2 of 4: the flange pose "
                                                             "is not a rigid transform")
    res = calibrate_tcp(np.zeros((4, 3, 4)))
    assert (res.kind, res.reason) == ("bad_input", "flange poses: expected N 4x4 transforms, "
                                                   "got an array of shape (4, 3, 4)")
    assert calibrate_tcp([np.eye(4), np.eye(3)]).kind == "bad_input"
    for tol in (0.0, -1.0, math.inf, math.nan, "1", True):
        res = calibrate_tcp(touches[(4, 30.0)], tolerance_mm=tol)
        assert res.kind == "bad_input" and "residual tolerance" in res.reason


quaternion = st.lists(st.floats(-1.0, 1.0), min_size=4, max_size=4).filter(
    lambda q: float(np.linalg.norm(q)) > 0.1)


@PROPERTY
@given(quats=st.lists(quaternion, min_size=4, max_size=8),
       tcp=st.lists(st.floats(-300.0, 300.0), min_size=3, max_size=3),
       tip=st.lists(st.floats(-2000.0, 2000.0), min_size=3, max_size=3))
def test_any_orientations_give_the_tcp_or_a_refusal(quats, tcp, tip) -> None:
    # Whatever the orientations: either the exact TCP or a refusal whose measured spread
    # is below its threshold, never a wrong answer.
    rots = Rotation.from_quat(np.array(quats)).as_matrix()
    flanges = []
    for r in rots:
        f = np.eye(4)
        f[:3, :3], f[:3, 3] = r, np.array(tip) - r @ np.array(tcp)
        flanges.append(f)
    res = calibrate_tcp(flanges)
    if res.ok:
        np.testing.assert_allclose(res.tcp_offset_mm, tcp, atol=1e-6)
        np.testing.assert_allclose(res.tip_base_mm, tip, atol=1e-6)
    elif res.kind == "too_similar":
        assert res.max_pair_angle_deg < MIN_PAIR_ANGLE_DEG
    else:
        assert res.kind == "one_axis" and res.spread_deg < MIN_SPREAD_DEG
    assert res.max_pair_angle_deg == pytest.approx(
        max(rotation_angle_deg(a, b) for i, a in enumerate(rots) for b in rots[i + 1:]))


# ---- user frame -------------------------------------------------------------------------
def test_user_frame_from_three_exact_points() -> None:
    # A table turned +90 deg about base z: its +x is base +y, its +y base -x.
    res = calibrate_user_frame((1000.0, 200.0, 300.0), (1000.0, 700.0, 300.0),
                               (600.0, 450.0, 300.0))
    assert res.ok, res.reason
    np.testing.assert_allclose(res.user2base, pose_to_matrix((1000.0, 200.0, 300.0,
                                                              90.0, 0.0, 0.0)), atol=1e-12)
    assert res.x_length_mm == pytest.approx(500.0)
    assert res.xy_distance_mm == pytest.approx(400.0)
    assert res.xy_angle_deg == pytest.approx(math.degrees(math.atan2(400.0, 250.0)))
    np.testing.assert_allclose(res.frame("table").matrix, res.user2base, atol=1e-12)


@st.composite
def user_frames(draw):
    origin = np.array(draw(st.lists(st.floats(-2000.0, 2000.0), min_size=3, max_size=3)))
    rot = Rotation.from_quat(np.array(draw(quaternion))).as_matrix()
    x_len = draw(st.floats(600.0, 1500.0))
    along = draw(st.floats(-500.0, 1500.0))
    off = draw(st.floats(600.0, 1500.0))
    conv = draw(st.sampled_from(CONVENTIONS))
    seed = draw(st.integers(0, 2**32 - 1))
    return origin, rot, x_len, along, off, conv, seed


@PROPERTY
@given(case=user_frames())
def test_known_user_frame_recovered_from_noisy_points(case) -> None:
    origin, rot, x_len, along, off, conv, seed = case
    user2base = np.eye(4)
    user2base[:3, :3], user2base[:3, 3] = rot, origin
    points = [origin, origin + x_len * rot[:, 0], origin + along * rot[:, 0] + off * rot[:, 1]]
    exact = calibrate_user_frame(*points, convention=conv)
    assert exact.ok, exact.reason
    np.testing.assert_allclose(exact.user2base, user2base, atol=1e-9)

    noise = np.random.default_rng(seed).uniform(-NOISE_MM, NOISE_MM, (3, 3))
    res = calibrate_user_frame(*(p + e for p, e in zip(points, noise, strict=True)),
                               convention=conv)
    assert res.ok, res.reason
    # The origin is the touched origin: its error is that touch's error, nothing added.
    np.testing.assert_allclose(res.user2base[:3, 3], points[0] + noise[0], atol=1e-9)
    assert np.linalg.norm(res.user2base[:3, 3] - origin) <= NOISE_MM * math.sqrt(3.0) + 1e-9
    # With the points >= 600 mm apart the axes are within 0.01 deg.
    assert rotation_angle_deg(res.user2base, user2base) <= 0.01
    # Round trip: the pose through Frame(kind="user") is the 4x4.
    np.testing.assert_allclose(Frame("u", "user", res.pose, conv).matrix, res.user2base,
                               atol=1e-9)
    # The touched points, seen in the frame: +x on the x axis, the xy point on the +y side.
    seen = [invert(res.user2base) @ np.append(p + e, 1.0) for p, e in zip(points, noise,
                                                                          strict=True)]
    np.testing.assert_allclose(seen[1][1:3], 0.0, atol=1e-9)
    assert seen[1][0] > 0.0 and seen[2][1] > 0.0
    assert abs(seen[2][2]) < 1e-9


@pytest.mark.parametrize(("points", "names", "distance"), [
    (((0, 0, 0), (3, 0, 4), (0, 500, 0)), "the origin and the +x point", "5.000"),
    (((0, 0, 0), (500, 0, 0), (0, 0, 0.5)), "the origin and the xy-plane point", "0.500"),
    (((0, 0, 0), (500, 0, 0), (500, 9, 0)), "the +x point and the xy-plane point", "9.000"),
])
def test_coincident_points_refused_naming_them(points, names: str, distance: str) -> None:
    res = calibrate_user_frame(*points)
    assert (res.ok, res.kind) == (False, "coincident")
    assert res.reason.startswith(f"{names} are {distance} mm apart; at least 10 mm needed")
    with pytest.raises(ValueError, match="not calibrated"):
        res.frame("table")


def test_collinear_points_refused_with_the_measured_distance() -> None:
    res = calibrate_user_frame((0.0, 0.0, 0.0), (500.0, 0.0, 0.0), (1000.0, 3.0, 4.0))
    assert (res.ok, res.kind) == (False, "collinear")
    assert res.xy_distance_mm == pytest.approx(5.0)
    assert "the xy-plane point is 5.000 mm from the x axis line (0.29 deg off +x" in res.reason
    assert "at least 10 mm needed" in res.reason
    # Behind the origin on the x line is on the line, too.
    assert calibrate_user_frame((0, 0, 0), (500, 0, 0), (-300, 0, 1)).kind == "collinear"


def test_non_finite_and_malformed_points_refused() -> None:
    res = calibrate_user_frame((0.0, 0.0, 0.0), (500.0, math.inf, 0.0), (0.0, 500.0, 0.0))
    assert (res.kind, res.reason) == ("not_finite", "+x point: y is inf")
    res = calibrate_user_frame((0.0, 0.0, 0.0), (500.0, 0.0, 0.0), (0.0, 500.0, math.nan))
    assert (res.kind, res.reason) == ("not_finite", "xy-plane point: z is nan")
    res = calibrate_user_frame((0.0, 0.0), (500.0, 0.0, 0.0), (0.0, 500.0, 0.0))
    assert (res.kind, res.reason) == ("bad_input", "origin: expected 3 numbers (x, y, z mm), "
                                                   "got (0.0, 0.0)")
    assert calibrate_user_frame((0, 0, 0), "abc", (0, 500, 0)).kind == "bad_input"
    res = calibrate_user_frame((0, 0, 0), (500, 0, 0), (0, 500, 0), convention="zxz")
    assert res.kind == "bad_input" and "unknown orientation convention 'zxz'" in res.reason


@pytest.mark.parametrize("n", [24, 36])
def test_known_tcp_recovered_to_a_hundredth_from_many_noisy_touches(robot: Robot,
                                                                    n: int) -> None:
    """0.01 mm from 0.02 mm touch noise in every single calibration: with enough touches
    from clearly different orientations (the error falls as sqrt(2 / (N - 1)))."""
    flanges = [robot.forward(q) for q in _touch_joints(robot, _tcp_orientations(n, 45.0, 7))]
    rng = np.random.default_rng(1000 + n)
    worst = 0.0
    for _ in range(30):
        res = calibrate_tcp(_noisy(flanges, rng))
        assert res.ok, res.reason
        assert len(res.residuals_mm) == n and res.max_residual_mm <= 0.07
        worst = max(worst, float(np.linalg.norm(np.subtract(res.tcp_offset_mm, TCP_MM))))
    assert worst <= 0.01, worst
