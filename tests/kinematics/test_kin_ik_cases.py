"""IK special cases: aliases, singular poses, unreachable and out-of-range poses,
the number of solution branches and the least-change pick."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import brentq

from er50hmi.kinematics import Robot
from er50hmi.kinematics.robot import WRIST_FLIP_PENALTY_DEG2
from er50hmi.kinematics.solver import wrist_centre

POS_TOL_MM = 1e-6
ROT_TOL = 1e-9


def _assert_reaches(robot: Robot, q, t: np.ndarray) -> None:
    f = robot.forward(q)
    assert np.all(np.abs(f[:3, 3] - t[:3, 3]) <= POS_TOL_MM), (q, f[:3, 3], t[:3, 3])
    assert np.all(np.abs(f[:3, :3] - t[:3, :3]) <= ROT_TOL), q


def _in_range_of_config(robot: Robot, q) -> list[tuple[float, ...]]:
    """In-range solutions sharing J1, J2, J3, J5 with q (its own branch)."""
    out = []
    for s in robot.inverse_all(robot.forward(q)):
        if s.in_range and np.allclose([s.q[i] for i in (0, 1, 2, 4)],
                                      [q[i] for i in (0, 1, 2, 4)], atol=1e-6):
            out.append(s.q)
    return out


# ---- aliases -------------------------------------------------------------------------------
def test_j4_alias_both_values_in_range(robot: Robot) -> None:
    sols = _in_range_of_config(robot, [10.0, -20.0, 30.0, 100.0, 40.0, 50.0])
    j4 = sorted({round(q[3], 6) for q in sols})
    assert j4 == [-260.0, 100.0]
    j6 = sorted({round(q[5], 6) for q in sols})
    assert j6 == [-310.0, 50.0]
    assert len(sols) == 4   # every J4 alias with every J6 alias


def test_j6_alias_both_values_in_range(robot: Robot) -> None:
    sols = _in_range_of_config(robot, [10.0, -20.0, 30.0, 40.0, 40.0, 100.0])
    assert sorted({round(q[5], 6) for q in sols}) == [-260.0, 100.0]
    assert sorted({round(q[3], 6) for q in sols}) == [-320.0, 40.0]


def test_j4_j6_at_zero_have_three_aliases(robot: Robot) -> None:
    sols = _in_range_of_config(robot, [0.0, 0.0, 0.0, 0.0, 30.0, 0.0])
    assert sorted({round(q[3], 6) for q in sols}) == [-360.0, 0.0, 360.0]
    assert sorted({round(q[5], 6) for q in sols}) == [-360.0, 0.0, 360.0]


def test_j3_beyond_180_comes_back_in_the_j3_range(robot: Robot) -> None:
    q = [10.0, -20.0, 200.0, 40.0, 40.0, 100.0]
    t = robot.forward(q)
    sols = [s for s in robot.inverse_all(t) if s.in_range]
    j3 = {round(s.q[2], 6) for s in sols}
    assert 200.0 in j3
    assert -160.0 not in j3   # -160 is outside [-72, 220]: the alias 200 is reported
    res = robot.inverse(t, near=q)
    assert res.ok
    np.testing.assert_allclose(res.q_deg, q, atol=1e-6)


def test_j1_at_180(robot: Robot) -> None:
    q = [180.0, -20.0, 60.0, 10.0, 40.0, 10.0]
    res = robot.inverse(robot.forward(q), near=q)
    assert res.ok
    assert abs(abs(res.q_deg[0]) - 180.0) < 1e-6
    _assert_reaches(robot, res.q_deg, robot.forward(q))


# ---- wrist singularity ---------------------------------------------------------------------
@pytest.mark.parametrize("q", [
    [0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
    [10.0, -20.0, 30.0, 0.0, 0.0, 0.0],
    [-75.0, 40.0, 120.0, 25.0, 0.0, -70.0],
    [150.0, -100.0, 10.0, -200.0, 0.0, 300.0],
])
def test_wrist_singular_pose_has_finite_solutions(robot: Robot, q) -> None:
    t = robot.forward(q)
    sols = robot.inverse_all(t)
    assert sols
    assert any(s.wrist_singular for s in sols)
    for s in sols:
        assert np.all(np.isfinite(s.q)), s
        _assert_reaches(robot, s.q, t)


def test_wrist_singular_inverse_holds_j4_at_the_near_value(robot: Robot) -> None:
    q = [10.0, -20.0, 30.0, 0.0, 0.0, 5.0]
    t = robot.forward(q)
    near = [10.0, -20.0, 30.0, 37.0, 0.2, -5.0]
    res = robot.inverse(t, near=near)
    assert res.ok
    assert res.solution is not None and res.solution.wrist_singular
    assert res.q_deg[3] == pytest.approx(37.0, abs=1e-12)     # J4 held
    assert res.q_deg[4] == pytest.approx(0.0, abs=1e-9)
    # J6 carries the rest: at q5 = 0 the J4 and J6 axes are antiparallel, only
    # q4 - q6 is defined, and it is kept.
    assert res.q_deg[3] - res.q_deg[5] == pytest.approx(q[3] - q[5], abs=1e-9)
    _assert_reaches(robot, res.q_deg, t)
    # From the home vector (the default seed) J4 stays at 0.
    home = robot.inverse(t)
    assert home.ok and home.q_deg[3] == 0.0
    _assert_reaches(robot, home.q_deg, t)


@pytest.mark.parametrize("q5", [1e-9, 1e-8, 3e-8, 1e-7, -1e-6, 1e-5, 1e-4, -1e-3])
def test_nearly_wrist_singular_pose(robot: Robot, q5: float) -> None:
    # Just outside the exact-singular band J4 is ill-conditioned (it is free at q5 = 0);
    # J6 must be computed consistently with it so that the orientation stays exact.
    for q1, q2, q3, q4, q6 in ((20.0, -30.0, 50.0, 70.0, -40.0),
                               (-130.0, 10.0, 150.0, -250.0, 123.0)):
        q = [q1, q2, q3, q4, q5, q6]
        t = robot.forward(q)
        for s in robot.inverse_all(t):
            assert np.all(np.isfinite(s.q))
            _assert_reaches(robot, s.q, t)
        res = robot.inverse(t, near=q)
        assert res.ok
        _assert_reaches(robot, res.q_deg, t)
        qb, valid = robot.inverse_batch(t[None])
        assert valid.any()
        for k in np.flatnonzero(valid[0]):
            _assert_reaches(robot, qb[0, k], t)


# ---- elbow and shoulder singularities ------------------------------------------------------
def test_elbow_stretched_angle(robot: Robot) -> None:
    # The forearm (157 mm along x3, 1017 mm along z3) in line with the upper arm.
    assert robot.elbow_stretched_q3_deg == pytest.approx(
        math.degrees(math.atan2(1017.0, 157.0)), abs=1e-12)
    assert robot.elbow_stretched_q3_deg == pytest.approx(81.22, abs=0.005)


@pytest.mark.parametrize("q_other", [
    (0.0, 0.0, 0.0, 30.0, 0.0),
    (33.0, -50.0, 100.0, -60.0, 10.0),
    (0.0, -100.0, 0.0, 30.0, 0.0),
    (-120.0, 20.0, -45.0, 80.0, 200.0),
])
def test_elbow_singular_pose_is_solved(robot: Robot, q_other) -> None:
    q1, q2, q4, q5, q6 = q_other
    q = [q1, q2, robot.elbow_stretched_q3_deg, q4, q5, q6]
    assert robot.singularity(q).elbow_deg == pytest.approx(0.0, abs=1e-9)
    t = robot.forward(q)
    sols = robot.inverse_all(t)
    assert sols, "the stretched arm is on the workspace boundary, not outside it"
    for s in sols:
        assert np.all(np.isfinite(s.q))
        _assert_reaches(robot, s.q, t)
    res = robot.inverse(t, near=q)
    assert res.ok, res.reason
    _assert_reaches(robot, res.q_deg, t)
    # acos is sqrt-sensitive at the boundary: J2/J3 are recovered to ~1e-6 deg.
    np.testing.assert_allclose(res.q_deg, q, atol=1e-4)
    qb, valid = robot.inverse_batch(t[None])
    assert valid.any()
    for k in np.flatnonzero(valid[0]):
        _assert_reaches(robot, qb[0, k], t)


def _shoulder_singular_q3(robot: Robot, q2: float = 0.0) -> float:
    """q3 that puts the wrist centre on the J1 axis (x of the wrist centre = 0 at q1 = 0)."""
    def wx(q3: float) -> float:
        m = robot.forward_rows([0.0, q2, q3, 0.0, 30.0, 0.0])
        return wrist_centre(robot.geometry, m)[0]
    return brentq(wx, 85.0, 100.0, xtol=1e-13)


def test_shoulder_singular_pose_is_solved(robot: Robot) -> None:
    q3 = _shoulder_singular_q3(robot)
    assert q3 == pytest.approx(93.40, abs=0.01)
    for q1, q4, q5, q6 in ((0.0, 20.0, 30.0, 40.0), (60.0, -100.0, -45.0, 10.0)):
        q = [q1, 0.0, q3, q4, q5, q6]
        assert robot.singularity(q).shoulder_mm == pytest.approx(0.0, abs=1e-6)
        t = robot.forward(q)
        sols = robot.inverse_all(t)
        assert sols
        for s in sols:
            assert np.all(np.isfinite(s.q))
            _assert_reaches(robot, s.q, t)
        res = robot.inverse(t, near=q)
        assert res.ok
        _assert_reaches(robot, res.q_deg, t)


def test_singularity_distances(robot: Robot) -> None:
    s = robot.singularity([10.0, -20.0, 30.0, 40.0, -25.0, 60.0])
    assert s.wrist_deg == pytest.approx(25.0, abs=1e-12)
    assert s.wrist_deg == pytest.approx(abs(-25.0))
    assert s.elbow_deg == pytest.approx(abs(30.0 - robot.elbow_stretched_q3_deg), abs=1e-9)
    assert robot.singularity([0.0] * 6).wrist_deg == 0.0
    # At q = 0 the flange z points along -x, so the wrist centre is 195 mm further out
    # than the flange (x = 1039 + 195 mm) on the x axis, 1234 mm from the J1 axis.
    assert robot.singularity([0.0] * 6).shoulder_mm == pytest.approx(1234.0, abs=1e-9)
    for q5 in (0.0, 0.3, 4.0, -7.5, 60.0):
        q = [5.0, -10.0, 40.0, 10.0, q5, 0.0]
        assert robot.singularity(q).wrist_deg == pytest.approx(abs(q5), abs=1e-12)


def test_singularity_thresholds_in_the_robot_file(robot: Robot) -> None:
    th = robot.model.singularity
    assert (th.wrist_stop_deg, th.wrist_warn_deg) == (0.5, 5.0)
    assert (th.elbow_stop_deg, th.elbow_warn_deg) == (0.5, 5.0)
    assert (th.shoulder_stop_mm, th.shoulder_warn_mm) == (10.0, 100.0)


# ---- unreachable and out of range -----------------------------------------------------------
def _annulus_miss_mm(robot: Robot, t: np.ndarray) -> float:
    """Independent distance of the wrist centre outside the reachable annulus."""
    g = robot.geometry
    w = t[:3, 3] - g.d6 * t[:3, 2]
    rho = math.hypot(w[0], w[1])
    reach = g.a2 + math.hypot(g.a3, g.d4)
    return min(math.hypot(s * rho - g.a1, w[2] - g.d1) for s in (1.0, -1.0)) - reach


@pytest.mark.parametrize("pose", [
    (5000.0, 0.0, 0.0, 0.0, 90.0, 0.0),
    (5000.0, 0.0, 0.0, 180.0, 90.0, 180.0),
    (0.0, 0.0, 4000.0, 0.0, 0.0, 0.0),
    (-2200.0, 1500.0, 300.0, 30.0, 60.0, -45.0),
])
def test_unreachable_pose(robot: Robot, pose) -> None:
    t = robot.pose_to_matrix(pose)
    assert robot.inverse_all(t) == []
    res = robot.inverse(t)
    assert not res.ok
    assert res.kind == "unreachable"
    assert res.q_deg is None
    assert res.distance_outside_mm > 0.0
    assert res.distance_outside_mm == pytest.approx(_annulus_miss_mm(robot, t), abs=1e-6)
    assert "mm" in res.reason
    assert f"{res.distance_outside_mm:.3f}" in res.reason
    qb, valid = robot.inverse_batch(t[None])
    assert not valid.any() and np.all(np.isnan(qb))


def test_unreachable_distance_of_5000_0_0(robot: Robot) -> None:
    # z of the flange along +x (b = 90): wrist centre at (4805, 0, 0); the shoulder (J2)
    # is at (217, 0, 563) and the arm reaches 900 + hypot(157, 1017) mm from it.
    res = robot.inverse(robot.pose_to_matrix((5000.0, 0.0, 0.0, 0.0, 90.0, 0.0)))
    expect = math.hypot(4805.0 - 217.0, 563.0) - 900.0 - math.hypot(157.0, 1017.0)
    assert res.distance_outside_mm == pytest.approx(expect, abs=1e-6)
    assert 2600.0 < res.distance_outside_mm < 2800.0


def test_out_of_range_pose_names_the_joint(robot: Robot) -> None:
    # J2 at -139 deg (min -130): every other branch of this pose is out of range too.
    q = [36.0, -139.0, 30.0, -96.0, -20.0, 130.0]
    t = robot.forward(q)
    sols = robot.inverse_all(t)
    assert sols and not any(s.in_range for s in sols)
    res = robot.inverse(t, near=q)
    assert not res.ok
    assert res.kind == "out_of_range"
    assert res.q_deg is None
    assert res.distance_outside_mm == 0.0
    assert "J2" in res.reason
    assert "9.000" in res.reason        # the excess, deg
    assert "-130" in res.reason         # the limit
    worst = max(res.violations, key=lambda v: v.excess_deg)
    assert worst.joint == 2
    assert worst.limit_deg == -130.0
    assert worst.excess_deg == pytest.approx(9.0, abs=1e-6)
    assert res.solution is not None and not res.solution.in_range
    _assert_reaches(robot, res.solution.q, t)


def test_out_of_range_j3(robot: Robot) -> None:
    q = [124.0, -56.0, -86.0, -72.0, 105.0, 40.0]
    res = robot.inverse(robot.forward(q), near=q)
    assert res.kind == "out_of_range"
    assert "J3" in res.reason and "14.000" in res.reason


def test_violations_describe(robot: Robot) -> None:
    v = robot.violations([0.0, 75.0, 0.0, 0.0, -125.5, 0.0])
    assert [x.joint for x in v] == [2, 5]
    assert v[0].excess_deg == pytest.approx(5.0)
    assert "J2" in v[0].describe() and "above max" in v[0].describe()
    assert "J5" in v[1].describe() and "below min" in v[1].describe()
    assert robot.in_range([0.0, 70.0, 220.0, 360.0, -120.0, -360.0])


# ---- branch count -------------------------------------------------------------------------
def test_front_only_pose_has_4_base_solutions(robot: Robot) -> None:
    # The 217 mm shoulder offset: seen from behind J1 the wrist centre is out of reach.
    t = robot.forward([0.0, -30.0, 60.0, 0.0, 30.0, 0.0])
    configs = {s.config for s in robot.inverse_all(t)}
    assert len(configs) == 4
    assert {c[0] for c in configs} == {"front"}
    assert {c[1] for c in configs} == {"up", "down"}
    assert {c[2] for c in configs} == {"noflip", "flip"}
    qb, valid = robot.inverse_batch(t[None])
    assert np.all(np.isnan(qb[0, 4:])) and not valid[0, 4:].any()


def test_well_conditioned_pose_has_8_branches(robot: Robot) -> None:
    t = robot.forward([45.0, 20.0, 60.0, 10.0, 30.0, 20.0])
    sols = robot.inverse_all(t)
    configs = {s.config for s in sols}
    assert len(configs) == 8
    for c in configs:
        qs = [s.q for s in sols if s.config == c]
        # One branch: J1, J2, J3, J5 common, J4/J6 differ only by whole turns.
        core = np.array([[q[i] for i in (0, 1, 2, 4)] for q in qs])
        assert np.ptp(core, axis=0).max() < 1e-9
        for q in qs:
            for i in (3, 5):
                assert (q[i] - qs[0][i]) / 360.0 == pytest.approx(
                    round((q[i] - qs[0][i]) / 360.0), abs=1e-9)
    # Wrist flip: q4 + 180, -q5, q6 + 180 (mod 360) on the same arm branch.
    noflip = next(s.q for s in sols if s.config == ("front", "up", "noflip"))
    flip = next(s.q for s in sols if s.config == ("front", "up", "flip"))
    assert flip[4] == pytest.approx(-noflip[4], abs=1e-9)
    for i in (3, 5):
        d = (flip[i] - noflip[i] - 180.0) % 360.0
        assert min(d, 360.0 - d) < 1e-9
    # Front/rear differ by 180 deg in J1.
    rear = next(s.q for s in sols if s.arm == "rear")
    assert abs(abs(rear[0] - noflip[0]) - 180.0) < 1e-9


def test_some_random_poses_have_only_front_solutions(robot: Robot,
                                                     random_q: np.ndarray) -> None:
    counts = {4: 0, 8: 0}
    for q in random_q[:400]:
        n = len({s.config for s in robot.inverse_all(robot.forward(q))})
        assert n in (4, 8)
        counts[n] += 1
    assert counts[4] > 0 and counts[8] > 0


# ---- least-change pick -------------------------------------------------------------------
def test_least_change_prefers_not_to_flip_the_wrist(robot: Robot) -> None:
    near = [0.0, 0.0, 0.0, 0.0, 30.0, 0.0]
    target = [0.0, 0.0, 0.0, 100.0, 5.0, 100.0]
    t = robot.forward(target)
    sols = [s for s in robot.inverse_all(t) if s.in_range]
    by_distance = min(sols, key=lambda s: float(np.sum((np.array(s.q) - near) ** 2)))
    # By plain squared distance the flipped wrist (-80, -5, -80) would win ...
    assert by_distance.wrist == "flip"
    res = robot.inverse(t, near=near)
    assert res.ok
    # ... but the flip penalty keeps the wrist unflipped.
    assert res.q_deg[4] > 0.0
    assert res.solution is not None and res.solution.wrist == "noflip"
    np.testing.assert_allclose(res.q_deg, target, atol=1e-9)
    assert WRIST_FLIP_PENALTY_DEG2 == 180.0**2


def test_least_change_picks_the_nearest_alias(robot: Robot) -> None:
    q = [10.0, -20.0, 30.0, 100.0, 40.0, 50.0]
    t = robot.forward(q)
    res = robot.inverse(t, near=[10.0, -20.0, 30.0, -250.0, 40.0, -300.0])
    assert res.ok
    np.testing.assert_allclose(res.q_deg, [10.0, -20.0, 30.0, -260.0, 40.0, -310.0],
                               atol=1e-9)
    res = robot.inverse(t, near=q)
    np.testing.assert_allclose(res.q_deg, q, atol=1e-9)


def test_default_seed_is_home(robot: Robot) -> None:
    q = [5.0, -10.0, 20.0, 30.0, 40.0, 50.0]
    t = robot.forward(q)
    a = robot.inverse(t)
    b = robot.inverse(t, near=robot.model.home_deg)
    assert a.ok and b.ok
    np.testing.assert_array_equal(a.q_deg, b.q_deg)
