"""FK -> IK round trips on thousands of seeded random joint vectors."""

from __future__ import annotations

import numpy as np
import pytest

from er50hmi.kinematics import Robot

POS_TOL_MM = 1e-6
ROT_TOL = 1e-9
# Distance (deg) at which "the original vector" is the same solution.
SAME_Q_DEG = 1e-6
# Seed perturbation for the least-change pick.
PERTURB_DEG = 0.01


def _same_mod_360(a: np.ndarray, b: np.ndarray, tol: float = SAME_Q_DEG) -> bool:
    d = np.asarray(a) - np.asarray(b)
    return bool(np.all(np.abs(d - 360.0 * np.round(d / 360.0)) <= tol))


def _assert_reaches(robot: Robot, q, t: np.ndarray, tool=None) -> None:
    f = robot.forward(q, tool)
    assert np.all(np.abs(f[:3, 3] - t[:3, 3]) <= POS_TOL_MM), (q, f[:3, 3], t[:3, 3])
    assert np.all(np.abs(f[:3, :3] - t[:3, :3]) <= ROT_TOL), q


def _clear_of_singularities(robot: Robot, q: np.ndarray) -> bool:
    s = robot.singularity(q)
    return s.wrist_deg > 1.0 and s.elbow_deg > 1.0 and s.shoulder_mm > 20.0


def _check_round_trip(robot: Robot, qs: np.ndarray, tool=None) -> None:
    for q in qs:
        t = robot.forward(q, tool)
        sols = robot.inverse_all(t, tool=tool)
        assert sols, q
        for s in sols:
            assert np.all(np.isfinite(s.q))
            _assert_reaches(robot, s.q, t, tool)
            assert s.in_range == robot.in_range(s.q)
        in_range = [s for s in sols if s.in_range]
        # The vector itself is among the in-range solutions (J4/J6 aliases included,
        # so it appears with its own values, not merely modulo 360).
        assert any(np.max(np.abs(np.array(s.q) - q)) <= SAME_Q_DEG for s in in_range), q


def test_fk_ik_round_trip_flange(robot: Robot, random_q: np.ndarray) -> None:
    _check_round_trip(robot, random_q)


def test_fk_ik_round_trip_with_tool(robot: Robot, random_q: np.ndarray,
                                    tool: np.ndarray) -> None:
    _check_round_trip(robot, random_q[:1500], tool)


def test_tool_pose_is_flange_times_tool(robot: Robot, random_q: np.ndarray,
                                        tool: np.ndarray) -> None:
    for q in random_q[:100]:
        np.testing.assert_allclose(robot.forward(q, tool), robot.forward(q) @ tool, atol=1e-9)


def test_every_solution_has_consistent_flags(robot: Robot, random_q: np.ndarray) -> None:
    for q in random_q[:300]:
        for s in robot.inverse_all(robot.forward(q)):
            assert s.arm in ("front", "rear")
            assert s.elbow in ("up", "down")
            assert s.wrist == ("noflip" if s.q[4] >= 0.0 else "flip")
            assert s.config == (s.arm, s.elbow, s.wrist)
            for i, v in enumerate(s.q):
                if s.in_range:
                    assert robot.min_deg[i] - 1e-9 <= v <= robot.max_deg[i] + 1e-9
            assert s.in_range == (not s.violations)


@pytest.mark.parametrize("use_tool", [False, True])
def test_inverse_near_perturbed_seed_returns_the_original(robot: Robot, random_q: np.ndarray,
                                                          tool: np.ndarray,
                                                          use_tool: bool) -> None:
    # Vectors within ~1 deg of a singularity are skipped: there the "original" is not a
    # well-separated solution. At the stretched elbow the elbow-up and elbow-down branches
    # meet (they are 2*distance apart, comparable to the seed perturbation); near q5 = 0
    # only J4 -/+ J6 is well defined, so a tiny pose error moves J4 and J6 a lot and the
    # wrist-flip penalty is switched off inside the wrist stop band; near the J1 axis J1
    # is ill-conditioned in the same way. Elsewhere the branches are degrees apart and
    # the least-change pick must return the vector that produced the pose.
    rng = np.random.default_rng(7)
    tl = tool if use_tool else None
    checked = 0
    for q in random_q:
        if not _clear_of_singularities(robot, q):
            continue
        t = robot.forward(q, tl)
        near = q + rng.uniform(-PERTURB_DEG, PERTURB_DEG, size=6)
        res = robot.inverse(t, near=near, tool=tl)
        assert res.ok, (q, res.reason)
        assert res.kind == "ok"
        assert res.solution is not None and res.solution.in_range
        np.testing.assert_allclose(res.q_deg, q, rtol=0.0, atol=SAME_Q_DEG)
        assert res.q_deg.tolist() == list(res.solution.q)
        checked += 1
    assert checked > 2500


def test_inverse_pose_accepts_a_pose(robot: Robot, random_q: np.ndarray) -> None:
    for q in random_q[:200]:
        if not _clear_of_singularities(robot, q):
            continue
        pose = robot.forward_pose(q)
        res = robot.inverse_pose(pose, near=q)
        assert res.ok
        np.testing.assert_allclose(res.q_deg, q, atol=1e-6)


def test_pose_round_trip_through_euler_angles(robot: Robot, random_q: np.ndarray,
                                              tool: np.ndarray) -> None:
    for q in random_q[:500]:
        pose = robot.forward_pose(q, tool)
        np.testing.assert_allclose(robot.pose_to_matrix(pose), robot.forward(q, tool),
                                   atol=1e-9)
        assert 0.0 <= pose[4] <= 180.0
        assert -180.0 < pose[3] <= 180.0 and -180.0 < pose[5] <= 180.0
        assert _same_mod_360(np.array(robot.matrix_to_pose(robot.forward(q, tool))),
                             np.array(pose), 1e-9)
