"""The vectorised IK against the scalar one."""

from __future__ import annotations

import numpy as np

from er50hmi.kinematics import Robot

BRANCHES = [(arm, elbow, wrist) for arm in ("front", "rear") for elbow in ("up", "down")
            for wrist in ("noflip", "flip")]


def _mod360(d: np.ndarray) -> np.ndarray:
    return d - 360.0 * np.round(d / 360.0)


def test_batch_solutions_reach_the_poses(robot: Robot, random_q: np.ndarray) -> None:
    t = np.stack([robot.forward(q) for q in random_q])
    qb, valid = robot.inverse_batch(t)
    assert qb.shape == (len(random_q), 8, 6)
    assert valid.shape == (len(random_q), 8) and valid.dtype == bool
    assert np.all(np.isfinite(qb[valid]))
    for n in range(len(random_q)):
        for k in np.flatnonzero(valid[n]):
            f = robot.forward(qb[n, k])
            assert np.abs(f[:3, 3] - t[n, :3, 3]).max() <= 1e-6
            assert np.abs(f[:3, :3] - t[n, :3, :3]).max() <= 1e-9
            assert robot.in_range(qb[n, k])
        # The vector itself is one of the valid branches (J4/J6 modulo 360).
        d = qb[n][valid[n]] - random_q[n]
        d[:, [3, 5]] = _mod360(d[:, [3, 5]])
        assert np.any(np.abs(d).max(axis=1) <= 1e-6), random_q[n]
    # J4 and J6 come back in (-180, 180].
    assert np.all(np.abs(qb[valid][:, [3, 5]]) <= 180.0)


def test_batch_agrees_with_inverse_all(robot: Robot, random_q: np.ndarray) -> None:
    for q in random_q[:300]:
        t = robot.forward(q)
        qb, valid = robot.inverse_batch(t[None])
        sols = robot.inverse_all(t)
        in_range = {s.config: s for s in sols if s.in_range}
        reachable = {s.config for s in sols}
        for k, config in enumerate(BRANCHES):
            assert valid[0, k] == (config in in_range), (q, config)
            assert np.all(np.isnan(qb[0, k])) == (config not in reachable)
            if valid[0, k]:
                d = qb[0, k] - np.array(in_range[config].q)
                d[[3, 5]] = _mod360(d[[3, 5]])
                assert np.abs(d).max() <= 1e-9, (q, config)


def test_batch_branch_order_and_flags(robot: Robot) -> None:
    q = [45.0, 20.0, 60.0, 10.0, 30.0, 20.0]
    qb, valid = robot.inverse_batch(robot.forward(q)[None])
    assert valid[0].all()
    sols = robot.inverse_all(robot.forward(q))
    for k, config in enumerate(BRANCHES):
        s = next(s for s in sols if s.config == config)
        np.testing.assert_allclose(qb[0, k, [0, 1, 2, 4]], [s.q[i] for i in (0, 1, 2, 4)],
                                   atol=1e-9)
        assert (qb[0, k, 4] >= 0.0) == (config[2] == "noflip")


def test_batch_singular_wrist(robot: Robot) -> None:
    q = [10.0, -20.0, 30.0, 0.0, 0.0, 25.0]
    t = robot.forward(q)
    qb, valid = robot.inverse_batch(t[None])
    assert valid.any()
    for k in np.flatnonzero(valid[0]):
        assert np.all(np.isfinite(qb[0, k]))
        f = robot.forward(qb[0, k])
        np.testing.assert_allclose(f, t, atol=1e-9)
        if abs(qb[0, k, 4]) < 1e-9:
            assert qb[0, k, 3] == 0.0    # documented: J4 = 0 at a singular wrist


def test_batch_mixed_reachable_and_unreachable(robot: Robot) -> None:
    t = np.stack([robot.forward([0.0, 0.0, 0.0, 0.0, 30.0, 0.0]),
                  robot.pose_to_matrix((5000.0, 0.0, 0.0, 0.0, 90.0, 0.0))])
    qb, valid = robot.inverse_batch(t)
    assert valid[0].any()
    assert not valid[1].any() and np.all(np.isnan(qb[1]))
