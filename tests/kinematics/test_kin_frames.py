"""User and tool frames: pose conversions between the base and a user frame."""

from __future__ import annotations

import numpy as np
import pytest

from er50hmi.kinematics import BASE, Frame, Robot, invert, pose_in_base, pose_in_user
from er50hmi.kinematics.frames import base_from_user, user_from_base
from er50hmi.kinematics.orientation import pose_to_matrix


def _same_pose(p1, p2, conv: str = "zyz") -> None:
    np.testing.assert_allclose(pose_to_matrix(p1, conv), pose_to_matrix(p2, conv), atol=1e-9)


def test_translated_user_frame_shifts_x() -> None:
    user = Frame("table", "user", (100.0, 0.0, 0.0, 0.0, 0.0, 0.0))
    p = (1039.0, 20.0, 1620.0, 180.0, 90.0, 180.0)
    got = pose_in_user(p, user)
    np.testing.assert_allclose(got[:3], [939.0, 20.0, 1620.0], atol=1e-12)
    np.testing.assert_allclose(got[3:], p[3:], atol=1e-12)
    np.testing.assert_allclose(pose_in_base(got, user), p, atol=1e-12)


def test_rotated_user_frame() -> None:
    # User frame turned +90 deg about base z: its x is base +y, so base +x is user -y.
    user = Frame("turned", "user", (0.0, 0.0, 0.0, 90.0, 0.0, 0.0))
    got = pose_in_user((500.0, 0.0, 0.0, 0.0, 0.0, 0.0), user)
    np.testing.assert_allclose(got[:3], [0.0, -500.0, 0.0], atol=1e-9)
    _same_pose(got, (0.0, -500.0, 0.0, -90.0, 0.0, 0.0))


@pytest.mark.parametrize("conv", ["zyz", "ZYX", "XYZ", "xyz"])
def test_user_base_round_trip(conv: str) -> None:
    rng = np.random.default_rng(4)
    for _ in range(200):
        fp = tuple(np.concatenate([rng.uniform(-1000, 1000, 3), rng.uniform(-180, 180, 3)]))
        user = Frame("u", "user", fp, conv)
        p = tuple(np.concatenate([rng.uniform(-2000, 2000, 3), rng.uniform(-180, 180, 3)]))
        _same_pose(pose_in_base(pose_in_user(p, user, conv), user, conv), p, conv)
        _same_pose(pose_in_user(pose_in_base(p, user, conv), user, conv), p, conv)
        t = pose_to_matrix(p, conv)
        np.testing.assert_allclose(base_from_user(user_from_base(t, user), user), t,
                                   atol=1e-9)


def test_base_frame_is_identity() -> None:
    np.testing.assert_array_equal(BASE.matrix, np.eye(4))
    p = (100.0, 200.0, 300.0, 10.0, 20.0, 30.0)
    np.testing.assert_allclose(pose_in_user(p, BASE), p, atol=1e-12)


def test_invert() -> None:
    t = pose_to_matrix((100.0, -50.0, 700.0, 30.0, 60.0, -120.0))
    np.testing.assert_allclose(invert(t) @ t, np.eye(4), atol=1e-12)
    np.testing.assert_allclose(t @ invert(t), np.eye(4), atol=1e-12)


def test_tool_frame_moves_the_tcp(robot: Robot) -> None:
    tool = Frame("gripper", "tool", (0.0, 0.0, 200.0, 0.0, 0.0, 0.0))
    # At q = 0 the flange z points along -x: a 200 mm tool puts the TCP 200 mm back.
    tcp = robot.forward_pose([0.0] * 6, tool.matrix)
    np.testing.assert_allclose(tcp[:3], [839.0, 0.0, 1620.0], atol=1e-9)
    res = robot.inverse_pose(tcp, near=[0.0, 0.0, 0.0, 0.0, 5.0, 0.0], tool=tool.matrix)
    assert res.ok
    np.testing.assert_allclose(robot.forward_pose(res.q_deg, tool.matrix)[:3], tcp[:3],
                               atol=1e-9)


def test_frame_validation() -> None:
    with pytest.raises(ValueError, match="kind"):
        Frame("x", "world", (0.0,) * 6)
    with pytest.raises(ValueError, match="6 values"):
        Frame("x", "user", (0.0,) * 5)
