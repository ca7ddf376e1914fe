"""Safety-relevant values of the robot file: bounds, wrong types, nesting, mutation.

The hypothesis property mutates the shipped er50.toml (wrong types, nan,
inf, 1e300, negatives, nested tables, huge lists, deleted and added keys)
and requires either a model whose values are inside the physical bounds or
a RobotFileError naming the file and a mutated key.
"""

from __future__ import annotations

import copy
import dataclasses
import datetime as dt
import math
import os
import re
import tempfile
import tomllib
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from er50hmi.kinematics import Robot, RobotFileError, load_robot_model
from er50hmi.kinematics.robotfile import SCHEMA, RobotModel
from er50hmi.paths import default_robot_file

SHIPPED = default_robot_file()
TEXT = SHIPPED.read_text(encoding="utf-8")
DOC = tomllib.loads(TEXT)


def _variant(tmp_path: Path, old: str, new: str) -> Path:
    assert old in TEXT, old
    path = tmp_path / "robot.toml"
    path.write_text(TEXT.replace(old, new, 1), encoding="utf-8")
    return path


def _error(path: Path) -> str:
    with pytest.raises(RobotFileError) as info:
        load_robot_model(path)
    msg = str(info.value)
    assert msg.startswith(f"{path}: "), msg
    return msg


# ---- the bounds the issue names ---------------------------------------------------

@pytest.mark.parametrize(("old", "new", "key", "text"), [
    # ISO 10218-1: the manual (reduced-speed) cap is never above 250 mm/s.
    ("manual_tcp_speed_max_mm_s = 250.0", "manual_tcp_speed_max_mm_s = 5000",
     "safety.manual_tcp_speed_max_mm_s", "<= 250 mm/s"),
    ("manual_tcp_speed_max_mm_s = 250.0", "manual_tcp_speed_max_mm_s = 250.001",
     "safety.manual_tcp_speed_max_mm_s", "ISO 10218-1"),
    ("manual_tcp_speed_max_mm_s = 250.0", "manual_tcp_speed_max_mm_s = 0",
     "safety.manual_tcp_speed_max_mm_s", "> 0"),
    ("max_deg = [180.0,", "max_deg = [1e300,", "joints.max_deg[0]", "<= 720 deg"),
    ("max_deg = [180.0,", "max_deg = [720.5,", "joints.max_deg[0]", "<= 720 deg"),
    ("min_deg = [-180.0,", "min_deg = [-721,", "joints.min_deg[0]", ">= -720"),
    ("ratio_4_to_5 = -0.014705882352941176", "ratio_4_to_5 = 1e6",
     "coupling.ratio_4_to_5", "<= 1"),
    ("ratio_4_to_6 = -0.01639344262295082", "ratio_4_to_6 = -1.5",
     "coupling.ratio_4_to_6", ">= -1"),
    ("ratio_5_to_6 = -0.01639344262295082", "ratio_5_to_6 = 1e-6",
     "coupling.ratio_5_to_6", "0 (not coupled) or at least 0.001"),
    ("max_speed_deg_s = [170.0,", "max_speed_deg_s = [0.0,", "joints.max_speed_deg_s[0]",
     "> 0"),
    ("max_speed_deg_s = [170.0,", "max_speed_deg_s = [-170.0,",
     "joints.max_speed_deg_s[0]", "> 0"),
    ("max_speed_deg_s = [170.0,", "max_speed_deg_s = [10200.0,",
     "joints.max_speed_deg_s[0]", "<= 3600 deg/s"),
    ("max_accel_deg_s2 = [500.0,", "max_accel_deg_s2 = [-1.0,",
     "joints.max_accel_deg_s2[0]", "> 0"),
    ("max_jerk_deg_s3 = [5000.0,", "max_jerk_deg_s3 = [1e300,",
     "joints.max_jerk_deg_s3[0]", "<= 3.6e+06"),
    ("gear_ratio = [147.0,", "gear_ratio = [0.0068,", "drives.gear_ratio[0]", ">= 1"),
    ("encoder_counts_per_rev = [1048576,", "encoder_counts_per_rev = [0,",
     "drives.encoder_counts_per_rev[0]", "whole number >= 1"),
    ("encoder_counts_per_rev = [1048576,", "encoder_counts_per_rev = [-5,",
     "drives.encoder_counts_per_rev[0]", "whole number >= 1"),
    ("following_error_limit_deg = [2.0,", "following_error_limit_deg = [0.0,",
     "drives.following_error_limit_deg[0]", "> 0"),
    ("following_error_limit_deg = [2.0,", "following_error_limit_deg = [45.0,",
     "drives.following_error_limit_deg[0]", "<= 20 deg"),
    ("position_gain_per_s = [120.0,", "position_gain_per_s = [5000.0,",
     "drives.position_gain_per_s[0]", "<= 1000 1/s"),
    ("velocity_feedforward = [0.95,", "velocity_feedforward = [1.5,",
     "drives.velocity_feedforward[0]", "<= 1"),
    ("wrist_stop_deg = 0.5", "wrist_stop_deg = 0", "singularity.wrist_stop_deg", "> 0"),
    ("elbow_warn_deg = 5.0", "elbow_warn_deg = 95.0", "singularity.elbow_warn_deg",
     "<= 90 deg"),
    ("shoulder_warn_mm = 100.0", "shoulder_warn_mm = 1e300",
     "singularity.shoulder_warn_mm", "<= 2000 mm"),
    ("max_tcp_speed_mm_s = 2000.0", "max_tcp_speed_mm_s = -1",
     "cartesian.max_tcp_speed_mm_s", "> 0"),
    ("max_orient_speed_deg_s = 180.0", "max_orient_speed_deg_s = 1e300",
     "cartesian.max_orient_speed_deg_s", "<= 3600"),
    ("d_mm = 563.0", "d_mm = 1e300", "dh.0.d_mm", "<= 10000 mm"),
    ("d_mm = 563.0", "d_mm = -1e300", "dh.0.d_mm", ">= -10000 and <= 10000 mm"),
    ("theta_offset_deg = 90.0", "theta_offset_deg = 1e20", "dh.1.theta_offset_deg",
     "<= 360 deg"),
    ("pose = [0.0, 0.0, 0.0,", "pose = [0.0, 0.0, 1e300,", "tool.pose[2]", "<= 10000 mm"),
    ("pose = [0.0, 0.0, 0.0, 0.0,", "pose = [0.0, 0.0, 0.0, 1e9,", "tool.pose[3]",
     "<= 360 deg"),
    ("home_deg = [0.0,", "home_deg = [-190.0,", "joints.home_deg[0]",
     "joints.min_deg[0] .. joints.max_deg[0] = [-180.0, 180.0]"),
    ("dof = 6", "dof = 7", "robot.dof", "must be a whole number 6"),
])
def test_values_outside_their_bounds_are_refused(tmp_path: Path, old: str, new: str,
                                                 key: str, text: str) -> None:
    msg = _error(_variant(tmp_path, old, new))
    assert f"key '{key}'" in msg, msg
    assert text in msg, msg
    assert "(value: " in msg, msg


@pytest.mark.parametrize(("old", "new"), [
    ("manual_tcp_speed_max_mm_s = 250.0", "manual_tcp_speed_max_mm_s = 100.0"),
    ("max_deg = [180.0,", "max_deg = [720.0,"),            # the bound itself is allowed
    ("min_deg = [-180.0,", "min_deg = [-720,"),            # integers are numbers
    ("d_mm = 195.0", "d_mm = -195.0"),                     # DH geometry may be negative
    ("pose = [0.0, 0.0, 0.0,", "pose = [-40.0, 25.0, -180.0,"),
    ("ratio_4_to_5 = -0.014705882352941176", "ratio_4_to_5 = 0.0"),   # not coupled
    ("ratio_4_to_6 = -0.01639344262295082", "ratio_4_to_6 = 1.0"),
    ("gear_ratio = [147.0,", "gear_ratio = [1,"),          # direct drive
])
def test_values_inside_their_bounds_load(tmp_path: Path, old: str, new: str) -> None:
    model = load_robot_model(_variant(tmp_path, old, new))
    _assert_inside_bounds(model)


def test_int32_drive_counts_are_checked_across_keys(tmp_path: Path) -> None:
    # 2^32 counts per turn is a valid encoder, but over J1's 180 deg with a
    # 147:1 gear it needs 3.2e11 counts, which the drives' INT32 cannot hold.
    path = _variant(tmp_path, "encoder_counts_per_rev = [1048576,",
                    "encoder_counts_per_rev = [4294967296,")
    msg = _error(path)
    assert "key 'drives.encoder_counts_per_rev[0]'" in msg
    assert "drives.gear_ratio[0] = 147" in msg and "32-bit position" in msg


def test_forearm_of_zero_length_is_refused(tmp_path: Path) -> None:
    text = TEXT.replace("a_mm = 157.0", "a_mm = 0.0").replace("d_mm = 1017.0", "d_mm = 0.0")
    path = tmp_path / "robot.toml"
    path.write_text(text, encoding="utf-8")
    msg = _error(path)
    assert "key 'dh.3.d_mm'" in msg and "forearm" in msg


# ---- wrong types, nesting, unknown keys -------------------------------------------

@pytest.mark.parametrize(("old", "new", "key", "text"), [
    ("min_deg = [-180.0, -130.0, -72.0, -360.0, -120.0, -360.0]", "min_deg = {a = 1}",
     "joints.min_deg", "must be a list of 6 numbers, not a table"),
    ("min_deg = [-180.0,", "min_deg = [{x = {y = {z = [1]}}},", "joints.min_deg[0]",
     "must be a number, not a table"),
    ("d_mm = 563.0", "d_mm = [[[[[[1.0]]]]]]", "dh.0.d_mm", "must be a number, not a list"),
    ("d_mm = 563.0", "d_mm = 1979-05-27T07:32:00", "dh.0.d_mm", "must be a number, "
     "not a datetime"),
    ("d_mm = 563.0", "d_mm = true", "dh.0.d_mm", "must be a number, not a boolean"),
    ("d_mm = 563.0", f"d_mm = 1{'0' * 400}", "dh.0.d_mm", "<= 10000 mm"),
    ("gear_ratio = [147.0, 153.0, 153.0, 76.0, 80.0, 50.0]",
     f"gear_ratio = [{', '.join(['1.0'] * 20000)}]", "drives.gear_ratio",
     "must have 6 entries, has 20000"),
    ('convention = "zyz"', "convention = 5", "orientation.convention", "not a number"),
    ('name = "flange"', 'name = ["flange"]', "tool.name", "not a list"),
    ('name = "flange"', 'name = "two\\nlines"', "tool.name", "one line"),
    ('name = "flange"', 'name = "a \\"quoted\\" tool"', "tool.name", "without '\"'"),
    ('name = "flange"', f'name = "{"x" * 65}"', "tool.name", "at most 64 characters"),
    ("max_deg = [180.0,", "max_degs = [180.0,", "joints.max_deg",
     "missing: expected a list of 6 numbers, each >= -720 and <= 720 deg"),
    ("[coupling]\n", "[couplings]\n", "coupling", "unknown table(s) 'couplings'"),
    ("ratio_4_to_5 = -0.014705882352941176", "ratio_4_to_5 = -0.014705882352941176\n"
     "ratio_4_to_7 = 0.5", "coupling.ratio_4_to_7", "unknown key (a typo?)"),
    ("dof = 6", "dof = 6\n\n[extra]\nvalue = 1", "extra", "unknown table or key"),
    ("a_mm = 217.0", "a_mm = 217.0\nlength_mm = 3", "dh.0.length_mm", "unknown key"),
])
def test_wrong_types_and_shapes_name_the_key(tmp_path: Path, old: str, new: str, key: str,
                                             text: str) -> None:
    msg = _error(_variant(tmp_path, old, new))
    assert f"key '{key}'" in msg, msg
    assert text in msg, msg
    assert len(msg) < 600, msg   # values are shown shortened, never in full


def _without(table: str, end: str) -> str:
    start = TEXT.index(table)
    return TEXT[:start] + TEXT[TEXT.index(end, start):]


@pytest.mark.parametrize(("text", "message"), [
    ("dh = [1, 2, 3, 4, 5, 6]\n" + _without("[[dh]]", "[joints]"),
     "key 'dh.0': must be a [[dh]] table, not a number (value: 1)"),
    ("dh = 5\n" + _without("[[dh]]", "[joints]"),
     "key 'dh': must be 6 [[dh]] tables, not a number (value: 5)"),
    (_without("[[dh]]", "[joints]").replace("[joints]", "[dh]\nd_mm = 1.0\n\n[joints]"),
     "key 'dh': must be 6 [[dh]] tables (double brackets), not one [dh] table"),
    ("joints = [1, 2]\n" + _without("[joints]", "[coupling]"),
     "key 'joints': must be a [joints] table, not a list (value: [1, 2])"),
    ("safety = 250.0\n" + _without("[safety]", "manual_tcp_speed_max_mm_s = 250.0")
     .replace("manual_tcp_speed_max_mm_s = 250.0", ""),
     "key 'safety': must be a [safety] table, not a number (value: 250.0)"),
])
def test_a_table_of_the_wrong_kind(tmp_path: Path, text: str, message: str) -> None:
    path = tmp_path / "robot.toml"
    path.write_text(text, encoding="utf-8")
    assert message in _error(path)


@pytest.mark.parametrize("value", [
    "[" * 5000 + "]" * 5000,                     # tomllib alone: RecursionError
    "{a = " * 5000 + "1" + "}" * 5000,
])
def test_deep_nesting_is_refused_before_parsing(tmp_path: Path, value: str) -> None:
    msg = _error(_variant(tmp_path, "d_mm = 563.0", f"d_mm = {value}"))
    assert "key 'dh.0.d_mm' (line 19): values nested deeper than 32 levels" in msg


def test_long_dotted_key_is_refused_before_parsing(tmp_path: Path) -> None:
    # tomllib needs memory quadratic in the parts of one dotted key (100,000: > 30 GB).
    msg = _error(_variant(tmp_path, "[safety]", "[safety]\nx" + ".a" * 100_000 + " = 1"))
    assert "key 'safety.x.a.a" in msg and "more than 32 dotted parts" in msg
    assert len(msg) < 300


def test_only_regular_small_files_are_read(tmp_path: Path) -> None:
    fifo = tmp_path / "robot.fifo"
    os.mkfifo(fifo)
    assert "not a regular file" in _error(fifo)          # and does not block
    assert "not a regular file" in _error(tmp_path)
    big = tmp_path / "big.toml"
    big.write_text(TEXT + "#" * 1_000_000, encoding="utf-8")
    assert "a robot file has at most 1000000" in _error(big)
    with pytest.raises(RobotFileError, match="embedded null byte"):
        load_robot_model(tmp_path / "a\0b.toml")


# ---- the property -----------------------------------------------------------------

def _paths(node: Any, prefix: tuple[Any, ...] = ()) -> list[tuple[Any, ...]]:
    out = []
    items = node.items() if isinstance(node, dict) else enumerate(node)
    for k, v in items:
        out.append((*prefix, k))
        if isinstance(v, (dict, list)):
            out.extend(_paths(v, (*prefix, k)))
    return out


PATHS = _paths(DOC)


def _walk(doc: Any, path: tuple[Any, ...]) -> Any:
    for p in path:
        doc = doc[p]
    return doc


def _name(path: tuple[Any, ...]) -> str:
    """The loader's spelling of a path: dh.2.d_mm, joints.min_deg[3]."""
    out = str(path[0])
    for depth, p in enumerate(path[1:], start=1):
        out += f".{p}" if not isinstance(p, int) or depth == 1 else f"[{p}]"
    return out


def _nested(depth: int) -> Any:
    value: Any = 1.0
    for i in range(depth):
        value = [value] if i % 2 else {"k": value}
    return value


BAD_VALUES = st.one_of(
    st.sampled_from([math.nan, math.inf, -math.inf, 1e300, -1e300, 0, 0.0, -1, 10**400,
                     True, False, "", "563", [], {}, [0.0] * 10_000, dt.datetime(2020, 1, 1),
                     _nested(3), _nested(40)]),
    st.floats(allow_nan=True, allow_infinity=True),
    st.integers(-10**20, 10**20),
    st.text(max_size=10),
    st.lists(st.floats(-1e6, 1e6), max_size=12),
    st.dictionaries(st.sampled_from(["a", "d_mm", "x"]), st.floats(-10, 10), max_size=2),
    st.integers(1, 60).map(_nested),
)
NEW_KEYS = st.text(alphabet=st.sampled_from(list("abcxyz_-019 éß")), min_size=1, max_size=12)


@st.composite
def mutated(draw: st.DrawFn) -> tuple[dict[str, Any], list[str]]:
    doc = copy.deepcopy(DOC)
    touched: list[str] = []
    for _ in range(draw(st.integers(1, 3))):
        path = draw(st.sampled_from(PATHS))
        try:
            parent = _walk(doc, path[:-1])
            old = parent[path[-1]]
        except (KeyError, IndexError, TypeError):
            continue   # an earlier mutation removed or replaced it
        if not isinstance(parent, (dict, list)):
            continue   # ... with a string, which indexes too
        op = draw(st.sampled_from(["replace", "replace", "replace", "scale", "delete", "add"]))
        if op == "add" and isinstance(old, dict):
            key = draw(NEW_KEYS)
            old[key] = draw(BAD_VALUES)
            touched.append(_name((*path, key)))
            continue
        if op == "delete":
            del parent[path[-1]]
        elif op == "scale" and isinstance(old, (int, float)) and not isinstance(old, bool):
            parent[path[-1]] = old * draw(st.sampled_from([-1, -1e6, 1e6, 1e-9, 1.0001]))
        else:
            parent[path[-1]] = draw(BAD_VALUES)
        touched.append(_name(path))
    return doc, touched


def _toml_value(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (int, float, dt.datetime)):
        return v.isoformat() if isinstance(v, dt.datetime) else repr(v)
    if isinstance(v, str):
        return _toml_string(v)
    if isinstance(v, list):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    return "{" + ", ".join(f"{_toml_string(k)} = {_toml_value(x)}" for k, x in v.items()) + "}"


def _toml_string(s: str) -> str:
    out = []
    for c in s:
        if c.isascii() and c.isprintable() and c not in '"\\':
            out.append(c)
        else:
            out.append(f"\\U{ord(c):08x}")
    return '"' + "".join(out) + '"'


def _dump(doc: dict[str, Any]) -> str:
    """TOML text of ``doc``: every top-level value on one line, inline tables below."""
    return "".join(f"{_toml_string(k)} = {_toml_value(v)}\n" for k, v in doc.items())


def _related(key: str, touched: list[str], msg: str) -> bool:
    for m in touched:
        if key == m or any(key.startswith(m + s) or m.startswith(key + s) for s in ".["):
            return True
        if m in msg:   # a check across keys names the other key too
            return True
    return False


def _assert_inside_bounds(model: RobotModel) -> None:
    """The bounds of issue 7 section 3, stated independently of the loader's table."""
    for lo, hi in zip(model.min_deg, model.max_deg, strict=True):
        assert -720.0 <= lo < hi <= 720.0
    for h, lo, hi in zip(model.home_deg, model.min_deg, model.max_deg, strict=True):
        assert lo <= h <= hi
    for v in (*model.max_speed_deg_s, *model.max_accel_deg_s2, *model.max_jerk_deg_s3,
              *model.gear_ratio, *model.following_error_limit_deg, *model.position_gain_per_s,
              *vars(model.cartesian).values(), *vars(model.singularity).values()):
        assert math.isfinite(v) and v > 0.0
    assert 0.0 < model.manual_tcp_speed_max_mm_s <= 250.0
    for r in (model.ratio_4_to_5, model.ratio_4_to_6, model.ratio_5_to_6):
        assert math.isfinite(r) and abs(r) <= 1.0
    assert all(isinstance(c, int) and c > 0 for c in model.encoder_counts_per_rev)
    assert all(0.0 <= f <= 1.0 for f in model.velocity_feedforward)
    for row in model.dh:
        assert all(math.isfinite(x) for x in vars(row).values())
    assert all(math.isfinite(x) for x in model.tool_pose)
    # And every key is inside the bound the loader's table states for it.
    for key, spec in SCHEMA.items():
        if spec.kind in ("number", "vector") and key.startswith(("joints.", "drives.")):
            values = getattr(model, key.split(".", 1)[1])
            for i, v in enumerate(values):
                assert spec.bound(i).admits(v), (key, i, v)


@settings(max_examples=300, deadline=None,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
@given(mutated())
def test_mutated_robot_files_load_inside_bounds_or_name_file_and_key(
        case: tuple[dict[str, Any], list[str]]) -> None:
    doc, touched = case
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "mutant.toml"
        path.write_text(_dump(doc), encoding="utf-8")
        try:
            model = load_robot_model(path)
        except RobotFileError as exc:
            msg = str(exc)
            assert msg.startswith(f"{path}: key '"), msg
            key = re.match(rf"{re.escape(str(path))}: key '(.*?)'", msg)
            assert key is not None and _related(key.group(1), touched, msg), (touched, msg)
            assert len(msg) < 1000, msg
            return
    _assert_inside_bounds(model)
    pose = Robot(model).forward(model.home_deg)
    assert np.isfinite(pose).all()


def test_dump_of_the_shipped_document_loads_unchanged(tmp_path: Path) -> None:
    path = tmp_path / "dumped.toml"
    path.write_text(_dump(DOC), encoding="utf-8")
    shipped = load_robot_model(SHIPPED)
    assert load_robot_model(path) == dataclasses.replace(shipped, source=str(path))
