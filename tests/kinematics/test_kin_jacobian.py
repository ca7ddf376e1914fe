"""The geometric Jacobian against central finite differences of the FK."""

from __future__ import annotations

import math

import numpy as np
import pytest

from er50hmi.kinematics import Robot

H_RAD = 1e-6


def _fd_jacobian(robot: Robot, q, tool=None) -> np.ndarray:
    """Columns: d(position)/dq_i in mm/rad and the angular velocity per unit dq_i."""
    jac = np.empty((6, 6))
    h_deg = math.degrees(H_RAD)
    r0 = robot.forward(q, tool)[:3, :3]
    for i in range(6):
        qp = np.array(q, dtype=float)
        qm = qp.copy()
        qp[i] += h_deg
        qm[i] -= h_deg
        tp, tm = robot.forward(qp, tool), robot.forward(qm, tool)
        jac[:3, i] = (tp[:3, 3] - tm[:3, 3]) / (2.0 * H_RAD)
        w = (tp[:3, :3] - tm[:3, :3]) / (2.0 * H_RAD) @ r0.T   # skew(omega)
        jac[3:, i] = (w[2, 1] - w[1, 2]) / 2.0, (w[0, 2] - w[2, 0]) / 2.0, \
            (w[1, 0] - w[0, 1]) / 2.0
    return jac


def _assert_close(j: np.ndarray, fd: np.ndarray) -> None:
    # Relative to each block's size: mm/rad for the position rows, 1 for the angular rows.
    pos_scale = max(np.abs(fd[:3]).max(), 1.0)
    assert np.abs(j[:3] - fd[:3]).max() <= 1e-4 * pos_scale, (j[:3], fd[:3])
    assert np.abs(j[3:] - fd[3:]).max() <= 1e-4, (j[3:], fd[3:])


def test_jacobian_matches_finite_differences(robot: Robot, random_q: np.ndarray) -> None:
    for q in random_q[:200]:
        _assert_close(robot.jacobian(q), _fd_jacobian(robot, q))


def test_jacobian_with_tool(robot: Robot, random_q: np.ndarray, tool: np.ndarray) -> None:
    for q in random_q[200:400]:
        j = robot.jacobian(q, tool)
        _assert_close(j, _fd_jacobian(robot, q, tool))
        # The angular part does not depend on the tool; the linear part does.
        np.testing.assert_allclose(j[3:], robot.jacobian(q)[3:], atol=1e-12)


def test_jacobian_at_zero(robot: Robot) -> None:
    j = robot.jacobian([0.0] * 6)
    assert j.shape == (6, 6)
    # J1 is the base z axis; the flange at (1039, 0, 1620) moves along +y at 1039 mm/rad.
    np.testing.assert_allclose(j[:, 0], [0.0, 1039.0, 0.0, 0.0, 0.0, 1.0], atol=1e-9)
    _assert_close(j, _fd_jacobian(robot, [0.0] * 6))
    # Wrist singular at home: the J4 and J6 axes are antiparallel, the Jacobian drops rank.
    assert np.allclose(j[3:, 3], -j[3:, 5], atol=1e-12)
    assert np.linalg.matrix_rank(j, tol=1e-6) == 5


@pytest.mark.parametrize("q", [[10.0, -20.0, 30.0, 40.0, 50.0, 60.0],
                               [-150.0, 60.0, 200.0, -300.0, -110.0, 350.0]])
def test_jacobian_maps_joint_rates_to_tcp_velocity(robot: Robot, q, tool: np.ndarray) -> None:
    rng = np.random.default_rng(3)
    qdot = rng.normal(size=6)                 # rad/s
    dt = 1e-7                                 # s
    q1 = np.array(q) + np.degrees(qdot * dt)
    v_fd = (robot.forward(q1, tool)[:3, 3] - robot.forward(q, tool)[:3, 3]) / dt
    v = robot.jacobian(q, tool)[:3] @ qdot
    np.testing.assert_allclose(v, v_fd, rtol=1e-4, atol=1e-3)
