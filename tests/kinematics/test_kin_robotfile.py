"""The robot file loader: the shipped file and every kind of broken copy."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from er50hmi.kinematics import RobotFileError, load_robot, load_robot_model
from er50hmi.paths import default_robot_file

SHIPPED = default_robot_file()


def _variant(tmp_path: Path, old: str, new: str, count: int = 1) -> Path:
    """A copy of the shipped robot file with the first ``count`` ``old`` replaced."""
    text = SHIPPED.read_text(encoding="utf-8")
    assert old in text, old
    path = tmp_path / "er50_broken.toml"
    path.write_text(text.replace(old, new, count), encoding="utf-8")
    return path


def _error(path: Path) -> str:
    with pytest.raises(RobotFileError) as info:
        load_robot_model(path)
    msg = str(info.value)
    assert str(path) in msg
    return msg


def test_shipped_file_loads() -> None:
    model = load_robot_model()
    assert model.source == str(SHIPPED)
    assert model.name == "EFORT ER50"
    assert [r.d_mm for r in model.dh] == [563.0, 0.0, 0.0, 1017.0, 0.0, 195.0]
    assert [r.a_mm for r in model.dh] == [217.0, 900.0, 157.0, 0.0, 0.0, 0.0]
    assert [r.alpha_deg for r in model.dh] == [90.0, 0.0, 90.0, 90.0, 90.0, 0.0]
    assert [r.theta_offset_deg for r in model.dh] == [0.0, 90.0, 0.0, 0.0, 0.0, 0.0]
    assert model.ratio_4_to_5 == pytest.approx(-1.0 / 68.0, rel=1e-15)
    assert model.ratio_4_to_6 == pytest.approx(-1.0 / 61.0, rel=1e-15)
    assert model.ratio_5_to_6 == pytest.approx(-1.0 / 61.0, rel=1e-15)
    assert model.convention == "zyz"
    assert model.tool_pose == (0.0,) * 6
    assert load_robot(SHIPPED).model == model


def test_unchanged_copy_loads(tmp_path: Path) -> None:
    path = _variant(tmp_path, "[robot]", "[robot]")
    model = load_robot_model(path)
    assert model.source == str(path)


def test_missing_key(tmp_path: Path) -> None:
    path = _variant(tmp_path, "max_deg = [180.0, 70.0, 220.0, 360.0, 120.0, 360.0]", "")
    msg = _error(path)
    assert "'joints.max_deg'" in msg and "missing" in msg


def test_missing_dh_value(tmp_path: Path) -> None:
    path = _variant(tmp_path, "a_mm = 900.0", "")
    msg = _error(path)
    assert "'dh.1.a_mm'" in msg and "missing" in msg


def test_missing_table(tmp_path: Path) -> None:
    text = SHIPPED.read_text(encoding="utf-8")
    start = text.index("[coupling]")
    end = text.index("[drives]")
    path = tmp_path / "no_coupling.toml"
    path.write_text(text[:start] + text[end:], encoding="utf-8")
    msg = _error(path)
    assert "'coupling'" in msg and "missing" in msg


def test_string_for_a_number(tmp_path: Path) -> None:
    path = _variant(tmp_path, "d_mm = 563.0", 'd_mm = "563"')
    msg = _error(path)
    assert "'dh.0.d_mm'" in msg and "must be a number" in msg and "'563'" in msg


def test_string_in_a_vector(tmp_path: Path) -> None:
    path = _variant(tmp_path, "gear_ratio = [147.0, 153.0, 153.0,",
                    'gear_ratio = [147.0, 153.0, "fast",')
    msg = _error(path)
    assert "'drives.gear_ratio[2]'" in msg and "'fast'" in msg


def test_boolean_is_not_a_number(tmp_path: Path) -> None:
    path = _variant(tmp_path, "ratio_4_to_5 = -0.014705882352941176", "ratio_4_to_5 = true")
    msg = _error(path)
    assert "'coupling.ratio_4_to_5'" in msg and "True" in msg


@pytest.mark.parametrize("token", ["nan", "inf", "-inf"])
def test_non_finite_scalar(tmp_path: Path, token: str) -> None:
    path = _variant(tmp_path, "a_mm = 217.0", f"a_mm = {token}")
    msg = _error(path)
    assert "'dh.0.a_mm'" in msg and "finite" in msg
    assert re.search(r"\(value: -?(nan|inf)\)", msg), msg


def test_non_finite_in_a_vector(tmp_path: Path) -> None:
    path = _variant(tmp_path, "max_speed_deg_s = [170.0, 160.0, 170.0,",
                    "max_speed_deg_s = [170.0, 160.0, inf,")
    msg = _error(path)
    assert "'joints.max_speed_deg_s[2]'" in msg and "finite" in msg and "inf" in msg


def test_joint_range_min_not_below_max(tmp_path: Path) -> None:
    path = _variant(tmp_path, "min_deg = [-180.0, -130.0, -72.0,",
                    "min_deg = [-180.0, -130.0, 230.0,")
    msg = _error(path)
    assert "'joints.min_deg[2]'" in msg and "230.0" in msg and "220.0" in msg


def test_joint_range_min_equal_max(tmp_path: Path) -> None:
    path = _variant(tmp_path, "min_deg = [-180.0, -130.0,", "min_deg = [-180.0, 70.0,")
    msg = _error(path)
    assert "'joints.min_deg[1]'" in msg and "70.0" in msg


def test_wrong_list_length(tmp_path: Path) -> None:
    path = _variant(tmp_path, "gear_ratio = [147.0, 153.0, 153.0, 76.0, 80.0, 50.0]",
                    "gear_ratio = [147.0, 153.0, 153.0, 76.0, 80.0]")
    msg = _error(path)
    assert "'drives.gear_ratio'" in msg and "6 entries, has 5" in msg
    assert "[147.0, 153.0, 153.0, 76.0, 80.0]" in msg


def test_wrong_number_of_dh_rows(tmp_path: Path) -> None:
    text = SHIPPED.read_text(encoding="utf-8")
    last = text.rindex("[[dh]]")
    path = tmp_path / "five_rows.toml"
    path.write_text(text[:last] + text[text.index("[joints]"):], encoding="utf-8")
    msg = _error(path)
    assert "'dh'" in msg and "(value: 5)" in msg


def test_home_outside_range(tmp_path: Path) -> None:
    path = _variant(tmp_path, "home_deg = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]",
                    "home_deg = [0.0, 0.0, 0.0, 0.0, 150.0, 0.0]")
    msg = _error(path)
    assert "'joints.home_deg[4]'" in msg and "150.0" in msg


def test_unknown_convention(tmp_path: Path) -> None:
    path = _variant(tmp_path, 'convention = "zyz"', 'convention = "zyx"')
    msg = _error(path)
    assert "'orientation.convention'" in msg and "'zyx'" in msg


def test_non_er50_structure(tmp_path: Path) -> None:
    path = _variant(tmp_path, "a_mm = 0.0\nalpha_deg = 90.0", "a_mm = 25.0\nalpha_deg = 90.0")
    msg = _error(path)
    assert "'dh.3.a_mm'" in msg and "25.0" in msg and "spherical wrist" in msg


def test_encoder_counts_must_be_integers(tmp_path: Path) -> None:
    path = _variant(tmp_path, "encoder_counts_per_rev = [1048576,",
                    "encoder_counts_per_rev = [1048576.5,")
    msg = _error(path)
    assert "'drives.encoder_counts_per_rev[0]'" in msg and "1048576.5" in msg


def test_missing_file(tmp_path: Path) -> None:
    path = tmp_path / "nowhere.toml"
    msg = _error(path)
    assert "not found" in msg


def test_invalid_toml(tmp_path: Path) -> None:
    path = tmp_path / "garbage.toml"
    path.write_text("[robot\nname = 'x'\n", encoding="utf-8")
    msg = _error(path)
    assert "not valid TOML" in msg


def test_not_utf8(tmp_path: Path) -> None:
    path = tmp_path / "latin1.toml"
    path.write_bytes(SHIPPED.read_bytes().replace(b"EFORT ER50", "ÉFORT".encode("latin-1")))
    msg = _error(path)
    assert "UTF-8" in msg


def test_error_is_a_value_error() -> None:
    assert issubclass(RobotFileError, ValueError)
