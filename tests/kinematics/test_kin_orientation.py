"""Euler conventions of the (a, b, c) pose angles, against scipy and as properties."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from er50hmi.kinematics.orientation import (
    euler_to_matrix,
    matrix_to_euler,
    matrix_to_pose,
    pose_to_matrix,
    rotation_angle_deg,
)

# Our name -> scipy's sequence for Rotation.from_euler(seq, [a, b, c]).
SCIPY_SEQ = {"zyz": "zyz", "ZYX": "ZYX", "XYZ": "XYZ", "xyz": "xyz"}
# Gimbal-lock values of b per convention.
LOCKS = {"zyz": (0.0, 180.0), "ZYX": (90.0, -90.0), "XYZ": (90.0, -90.0), "xyz": (90.0, -90.0)}
CONVENTIONS = tuple(SCIPY_SEQ)
TOL = 1e-9

angle = st.floats(min_value=-180.0, max_value=180.0, allow_nan=False)
# Offsets from gimbal lock, deg: 1e-7 .. 1e-3.
near_offset = st.floats(min_value=-7.0, max_value=-3.0).map(lambda e: 10.0**e)
PROPERTY = settings(max_examples=300, deadline=None)


def _b_range(conv: str) -> tuple[float, float]:
    return (0.0, 180.0) if conv == "zyz" else (-90.0, 90.0)


@st.composite
def euler_cases(draw, conv: str) -> tuple[float, float, float]:
    """(a, b, c) with b generic, exactly at gimbal lock, or within 1e-7..1e-3 deg of it."""
    lo, hi = _b_range(conv)
    kind = draw(st.sampled_from(["generic", "lock", "near"]))
    if kind == "generic":
        b = draw(st.floats(min_value=lo, max_value=hi))
    else:
        lock = draw(st.sampled_from(LOCKS[conv]))
        b = lock
        if kind == "near":
            off = draw(near_offset)
            b = lock + off if lock == lo else lock - off   # stay inside [lo, hi]
    return draw(angle), b, draw(angle)


def _m(angles, conv) -> np.ndarray:
    return np.array(euler_to_matrix(*angles, conv))


def _wrap(x: float) -> float:
    return (x + 180.0) % 360.0 - 180.0


def _assert_readback_range(conv: str, e: tuple[float, float, float]) -> None:
    a, b, c = e
    lo, hi = _b_range(conv)
    assert lo <= b <= hi
    assert -180.0 < a <= 180.0
    assert -180.0 < c <= 180.0


# ---- against scipy ---------------------------------------------------------------------
@pytest.mark.parametrize("conv", CONVENTIONS)
def test_euler_to_matrix_matches_scipy(conv: str) -> None:
    rng = np.random.default_rng(11)
    for a, b, c in rng.uniform(-180.0, 180.0, size=(500, 3)):
        ref = Rotation.from_euler(SCIPY_SEQ[conv], [a, b, c], degrees=True).as_matrix()
        np.testing.assert_allclose(_m((a, b, c), conv), ref, atol=1e-14)


@pytest.mark.parametrize("conv", CONVENTIONS)
def test_matrix_to_euler_matches_scipy_away_from_lock(conv: str) -> None:
    rots = Rotation.random(500, random_state=5)
    for rot in rots:
        ref = rot.as_euler(SCIPY_SEQ[conv], degrees=True)
        if min(abs(ref[1] - lock) for lock in LOCKS[conv]) < 1.0:
            continue
        got = matrix_to_euler(rot.as_matrix(), conv)
        np.testing.assert_allclose([_wrap(got[0] - ref[0]), got[1] - ref[1],
                                    _wrap(got[2] - ref[2])], 0.0, atol=1e-9)


def test_zyz_is_about_fixed_axes() -> None:
    # R = Rz(c)·Ry(b)·Rz(a): a first about base z, then base y, then base z.
    a, b, c = 20.0, 30.0, 40.0
    ref = (Rotation.from_euler("z", c, degrees=True) * Rotation.from_euler("y", b, degrees=True)
           * Rotation.from_euler("z", a, degrees=True)).as_matrix()
    np.testing.assert_allclose(_m((a, b, c), "zyz"), ref, atol=1e-14)


def test_spec_zero_pose_orientation() -> None:
    # The flange at q = 0: x up, y along y, z along -x of the base.
    r = np.array([[0.0, 0.0, -1.0], [0.0, 1.0, 0.0], [1.0, 0.0, 0.0]])
    assert matrix_to_euler(r, "zyz") == pytest.approx((180.0, 90.0, 180.0), abs=1e-12)


# ---- properties -------------------------------------------------------------------------
@pytest.mark.parametrize("conv", CONVENTIONS)
@PROPERTY
@given(data=st.data())
def test_matrix_euler_matrix_round_trip(conv: str, data) -> None:
    angles = data.draw(euler_cases(conv))
    r = _m(angles, conv)
    e = matrix_to_euler(r, conv)
    _assert_readback_range(conv, e)
    assert np.abs(_m(e, conv) - r).max() <= TOL
    # Reading back the read-back angles gives the same angles.
    e2 = matrix_to_euler(_m(e, conv), conv)
    assert np.allclose([_wrap(e2[0] - e[0]), e2[1] - e[1], _wrap(e2[2] - e[2])], 0.0,
                       atol=1e-6)


quaternion = st.tuples(*[st.floats(min_value=-1.0, max_value=1.0)] * 4).filter(
    lambda q: sum(v * v for v in q) > 1e-3)


@pytest.mark.parametrize("conv", CONVENTIONS)
@PROPERTY
@given(q=quaternion)
def test_round_trip_of_arbitrary_rotation_matrices(conv: str, q) -> None:
    r = Rotation.from_quat(q).as_matrix()
    e = matrix_to_euler(r, conv)
    _assert_readback_range(conv, e)
    assert np.abs(_m(e, conv) - r).max() <= TOL


@pytest.mark.parametrize("conv", CONVENTIONS)
@PROPERTY
@given(a=angle, c=angle, exponent=st.floats(min_value=-11.5, max_value=-3.0),
       side=st.sampled_from([0, 1]), q=quaternion)
def test_round_trip_near_lock_with_rounding_noise(conv: str, a: float, c: float,
                                                  exponent: float, side: int, q) -> None:
    # Matrices that come out of a chain of products (FK, frame changes) carry an absolute
    # rounding error in every entry, the tiny ones near gimbal lock included. The read-back
    # must still reproduce the matrix: the angle that is well defined there (a + c or
    # a - c) has to come from the entries of order 1.
    lock = LOCKS[conv][side]
    lo, _ = _b_range(conv)
    off = np.degrees(10.0**exponent)
    b = lock + off if lock == lo else lock - off
    r = _m((a, b, c), conv)
    r1 = Rotation.from_quat(q).as_matrix()
    r = r1 @ (r1.T @ r)
    e = matrix_to_euler(r, conv)
    _assert_readback_range(conv, e)
    assert np.abs(_m(e, conv) - r).max() <= TOL


@pytest.mark.parametrize("conv", CONVENTIONS)
@PROPERTY
@given(a=angle, c=angle, data=st.data())
def test_readback_at_gimbal_lock_documented_free_angle(conv: str, a: float, c: float,
                                                        data) -> None:
    b = data.draw(st.sampled_from(LOCKS[conv]))
    r = _m((a, b, c), conv)
    e = matrix_to_euler(r, conv)
    assert e[1] == b
    assert np.abs(_m(e, conv) - r).max() <= TOL
    # Which angle is set to 0 and what the other one carries.
    if conv == "zyz":      # a = 0; c carries a + c (b = 0) or c - a (b = 180)
        assert e[0] == 0.0
        expect = c + a if b == 0.0 else c - a
        assert abs(_wrap(e[2] - expect)) < 1e-9
    elif conv == "ZYX":    # c = 0; a carries a - c (b = 90) or a + c (b = -90)
        assert e[2] == 0.0
        expect = a - c if b > 0 else a + c
        assert abs(_wrap(e[0] - expect)) < 1e-9
    elif conv == "XYZ":    # c = 0; a carries a + c (b = 90) or a - c (b = -90)
        assert e[2] == 0.0
        expect = a + c if b > 0 else a - c
        assert abs(_wrap(e[0] - expect)) < 1e-9
    else:                  # xyz: a = 0; c carries c - a (b = 90) or c + a (b = -90)
        assert e[0] == 0.0
        expect = c - a if b > 0 else c + a
        assert abs(_wrap(e[2] - expect)) < 1e-9


@pytest.mark.parametrize("conv", CONVENTIONS)
def test_readback_of_boundary_angles(conv: str) -> None:
    lo, hi = _b_range(conv)
    for a, c in ((180.0, 180.0), (-180.0, -180.0), (0.0, 0.0), (-180.0, 90.0)):
        for b in (lo, hi, (lo + hi) / 2.0):
            e = matrix_to_euler(_m((a, b, c), conv), conv)
            _assert_readback_range(conv, e)
            assert np.abs(_m(e, conv) - _m((a, b, c), conv)).max() <= TOL
    # -180 reads back as +180 (the range is half-open).
    mid = (lo + hi) / 2.0 if conv != "zyz" else 45.0
    e = matrix_to_euler(_m((-180.0, mid, -180.0), conv), conv)
    assert e[0] == pytest.approx(180.0, abs=1e-12) and e[2] == pytest.approx(180.0, abs=1e-12)


# ---- poses ---------------------------------------------------------------------------
@pytest.mark.parametrize("conv", CONVENTIONS)
def test_pose_matrix_round_trip(conv: str) -> None:
    rng = np.random.default_rng(2)
    for _ in range(200):
        p = np.concatenate([rng.uniform(-2000, 2000, 3), rng.uniform(-180, 180, 3)])
        t = pose_to_matrix(p, conv)
        assert t.shape == (4, 4)
        np.testing.assert_array_equal(t[:3, 3], p[:3])
        np.testing.assert_array_equal(t[3], [0.0, 0.0, 0.0, 1.0])
        back = matrix_to_pose(t, conv)
        np.testing.assert_allclose(back[:3], p[:3], atol=0.0)
        np.testing.assert_allclose(pose_to_matrix(back, conv), t, atol=1e-12)
        # Nested lists work as well as arrays.
        assert matrix_to_pose(t.tolist(), conv) == back


def test_unknown_convention_is_rejected() -> None:
    with pytest.raises(ValueError, match="zyx"):
        euler_to_matrix(0.0, 0.0, 0.0, "zyx")
    with pytest.raises(ValueError, match="zyx"):
        matrix_to_euler(np.eye(3), "zyx")


def test_rotation_angle_deg() -> None:
    r1 = Rotation.from_euler("zyz", [10, 20, 30], degrees=True).as_matrix()
    r2 = r1 @ Rotation.from_rotvec([0.0, 0.0, np.radians(25.0)]).as_matrix()
    assert rotation_angle_deg(r1, r2) == pytest.approx(25.0, abs=1e-6)
    assert rotation_angle_deg(r1, r1) == pytest.approx(0.0, abs=1e-5)


@settings(max_examples=50, deadline=None)
@given(st.lists(st.tuples(st.floats(-180, 180), st.sampled_from([0.0, 1e-14, 30.0, 90.0,
                                                                 179.9999999, 180.0]),
                          st.floats(-180, 180)), min_size=1, max_size=20),
       st.sampled_from(["zyz", "ZYX", "xyz", "XYZ"]))
def test_the_batch_conversion_equals_the_scalar_one(angles, convention) -> None:
    from er50hmi.kinematics.orientation import matrices_to_euler

    rots = np.array([euler_to_matrix(a, b, c, convention) for a, b, c in angles])
    batch = matrices_to_euler(rots, convention)
    scalar = np.array([matrix_to_euler(r, convention) for r in rots])
    assert np.allclose(batch, scalar, atol=1e-9), (batch, scalar)
