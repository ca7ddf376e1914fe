"""Zero pose, the mechanical coupling of the wrist and the drive counts."""

from __future__ import annotations

import numpy as np
import pytest

from er50hmi.kinematics import Robot


def test_flange_at_zero_joints(robot: Robot) -> None:
    t = robot.forward([0.0] * 6)
    np.testing.assert_allclose(t[:3, 3], [1039.0, 0.0, 1620.0], atol=1e-9)
    # The flange z axis points back along the forearm: -x of the base.
    np.testing.assert_allclose(t[:3, 2], [-1.0, 0.0, 0.0], atol=1e-12)
    np.testing.assert_allclose(t[3], [0.0, 0.0, 0.0, 1.0])
    np.testing.assert_allclose(t[:3, :3].T @ t[:3, :3], np.eye(3), atol=1e-12)


def test_zero_pose_reads_180_90_180_in_zyz(robot: Robot) -> None:
    assert robot.convention == "zyz"
    pose = robot.forward_pose([0.0] * 6)
    np.testing.assert_allclose(pose, [1039.0, 0.0, 1620.0, 180.0, 90.0, 180.0], atol=1e-9)


def test_forward_rows_match_forward(robot: Robot, random_q: np.ndarray) -> None:
    for q in random_q[:50]:
        np.testing.assert_allclose(np.array(robot.forward_rows(q)), robot.forward(q)[:3],
                                   atol=1e-12)


def test_home_vector_and_ranges_from_the_robot_file(robot: Robot) -> None:
    np.testing.assert_array_equal(robot.min_deg, [-180, -130, -72, -360, -120, -360])
    np.testing.assert_array_equal(robot.max_deg, [180, 70, 220, 360, 120, 360])
    assert robot.model.home_deg == (0.0,) * 6


# ---- coupling (SPEC section 2) ------------------------------------------------------------
def test_axes_from_joints_compensates_the_wrist_coupling(robot: Robot) -> None:
    m = robot.axes_from_joints([0.0, 0.0, 0.0, 90.0, 0.0, 0.0])
    assert m[:4].tolist() == [0.0, 0.0, 0.0, 90.0]
    assert m[4] == pytest.approx(90.0 / 68.0, abs=1e-12)
    assert m[4] == pytest.approx(1.3235, abs=5e-5)
    assert m[5] == pytest.approx((90.0 + 90.0 / 68.0) / 61.0, abs=1e-12)
    assert m[5] == pytest.approx(1.4971, abs=5e-5)


def test_uncompensated_move_leaves_joints_5_and_6_off(robot: Robot) -> None:
    q = robot.joints_from_axes([0.0, 0.0, 0.0, 90.0, 0.0, 0.0])
    assert q[:4].tolist() == [0.0, 0.0, 0.0, 90.0]
    assert q[4] == pytest.approx(-90.0 / 68.0, abs=1e-12)
    assert q[4] == pytest.approx(-1.3235, abs=5e-5)
    assert q[5] == pytest.approx(-90.0 / 61.0, abs=1e-12)
    assert q[5] == pytest.approx(-1.4754, abs=5e-5)


def test_joint_5_drive_turns_joint_6(robot: Robot) -> None:
    q = robot.joints_from_axes([0.0, 0.0, 0.0, 0.0, 61.0, 0.0])
    np.testing.assert_allclose(q, [0.0, 0.0, 0.0, 0.0, 61.0, -1.0], atol=1e-12)


def test_coupling_round_trip_is_exact(robot: Robot, random_q: np.ndarray) -> None:
    for q in random_q:
        back = robot.joints_from_axes(robot.axes_from_joints(q))
        np.testing.assert_allclose(back, q, rtol=0.0, atol=1e-12)
        again = robot.axes_from_joints(robot.joints_from_axes(q))
        np.testing.assert_allclose(again, q, rtol=0.0, atol=1e-12)


# ---- drive counts ------------------------------------------------------------------------
def test_counts_per_degree_from_gear_and_encoder(robot: Robot) -> None:
    model = robot.model
    for i in range(6):
        expect = model.gear_ratio[i] * model.encoder_counts_per_rev[i] / 360.0
        assert robot.counts_per_deg[i] == pytest.approx(expect, rel=1e-15)
    # 147:1 gear, 20-bit encoder: one joint-1 degree is 147 * 2^20 / 360 counts.
    assert robot.counts_from_axes([1.0, 0, 0, 0, 0, 0])[0] == round(147 * 2**20 / 360)


def test_counts_round_trip_within_one_count(robot: Robot, random_q: np.ndarray) -> None:
    resolution = 1.0 / np.array(robot.counts_per_deg)   # deg per count
    for q in random_q:
        m = robot.axes_from_joints(q)
        counts = robot.counts_from_axes(m)
        assert all(isinstance(c, int) for c in counts)
        back = robot.axes_from_counts(counts)
        assert np.all(np.abs(back - m) <= 0.5 * resolution + 1e-12)
        # Counts -> axes -> counts is exact.
        assert robot.counts_from_axes(back) == counts


def test_negative_axis_angles_give_negative_counts(robot: Robot) -> None:
    counts = robot.counts_from_axes([-10.0, -20.0, -30.0, -40.0, -50.0, -60.0])
    assert all(c < 0 for c in counts)
    np.testing.assert_allclose(robot.axes_from_counts(counts),
                               [-10.0, -20.0, -30.0, -40.0, -50.0, -60.0], atol=1e-5)
