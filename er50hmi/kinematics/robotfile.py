"""The robot description file: loading and validating ``resources/robots/*.toml``.

Owns the schema of the robot file and turns it into an immutable
:class:`RobotModel`. Every problem is reported as one :class:`RobotFileError`
whose message names the file, the key and the offending value; nothing in the
kinematic table has a silent default.
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from er50hmi.paths import default_robot_file

DOF = 6
CONVENTIONS = ("zyz", "ZYX", "XYZ", "xyz")


class RobotFileError(ValueError):
    """A robot file that cannot be used; the message names file, key and value."""


@dataclass(frozen=True)
class DHRow:
    d_mm: float
    a_mm: float
    alpha_deg: float
    theta_offset_deg: float


@dataclass(frozen=True)
class SingularityThresholds:
    wrist_stop_deg: float
    wrist_warn_deg: float
    elbow_stop_deg: float
    elbow_warn_deg: float
    shoulder_stop_mm: float
    shoulder_warn_mm: float


@dataclass(frozen=True)
class CartesianLimits:
    max_tcp_speed_mm_s: float
    max_tcp_accel_mm_s2: float
    max_tcp_jerk_mm_s3: float
    max_orient_speed_deg_s: float
    max_orient_accel_deg_s2: float
    max_orient_jerk_deg_s3: float


@dataclass(frozen=True)
class RobotModel:
    """Everything the robot file says, validated; angles in degrees."""

    source: str
    name: str
    dh: tuple[DHRow, ...]
    min_deg: tuple[float, ...]
    max_deg: tuple[float, ...]
    max_speed_deg_s: tuple[float, ...]
    max_accel_deg_s2: tuple[float, ...]
    max_jerk_deg_s3: tuple[float, ...]
    home_deg: tuple[float, ...]
    ratio_4_to_5: float
    ratio_4_to_6: float
    ratio_5_to_6: float
    gear_ratio: tuple[float, ...]
    encoder_counts_per_rev: tuple[int, ...]
    following_error_limit_deg: tuple[float, ...]
    position_gain_per_s: tuple[float, ...]
    velocity_feedforward: tuple[float, ...]
    convention: str
    tool_name: str
    tool_pose: tuple[float, ...]
    singularity: SingularityThresholds
    cartesian: CartesianLimits
    manual_tcp_speed_max_mm_s: float


class _Reader:
    """Typed access to the parsed TOML that reports file, key and value."""

    def __init__(self, path: str, data: dict[str, Any]) -> None:
        self.path = path
        self.data = data

    def fail(self, key: str, problem: str, value: Any = None) -> RobotFileError:
        shown = "" if value is None else f" (value: {value!r})"
        return RobotFileError(f"{self.path}: key '{key}': {problem}{shown}")

    def raw(self, key: str) -> Any:
        node: Any = self.data
        walked: list[str] = []
        for part in key.split("."):
            walked.append(part)
            if isinstance(node, list):
                idx = int(part)
                if idx >= len(node):
                    raise self.fail(".".join(walked), "missing")
                node = node[idx]
                continue
            if not isinstance(node, dict) or part not in node:
                raise self.fail(".".join(walked), "missing")
            node = node[part]
        return node

    def number(self, key: str, *, positive: bool = False, nonneg: bool = False) -> float:
        value = self.raw(key)
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise self.fail(key, "must be a number", value)
        value = float(value)
        if not math.isfinite(value):
            raise self.fail(key, "must be finite", value)
        if positive and value <= 0:
            raise self.fail(key, "must be > 0", value)
        if nonneg and value < 0:
            raise self.fail(key, "must be >= 0", value)
        return value

    def string(self, key: str) -> str:
        value = self.raw(key)
        if not isinstance(value, str) or not value.strip():
            raise self.fail(key, "must be a non-empty string", value)
        return value

    def vector(self, key: str, n: int = DOF, *, positive: bool = False,
               nonneg: bool = False) -> tuple[float, ...]:
        value = self.raw(key)
        if not isinstance(value, list):
            raise self.fail(key, f"must be a list of {n} numbers", value)
        if len(value) != n:
            raise self.fail(key, f"must have {n} entries, has {len(value)}", value)
        out = []
        for i, item in enumerate(value):
            if isinstance(item, bool) or not isinstance(item, (int, float)):
                raise self.fail(f"{key}[{i}]", "must be a number", item)
            item = float(item)
            if not math.isfinite(item):
                raise self.fail(f"{key}[{i}]", "must be finite", item)
            if positive and item <= 0:
                raise self.fail(f"{key}[{i}]", "must be > 0", item)
            if nonneg and item < 0:
                raise self.fail(f"{key}[{i}]", "must be >= 0", item)
            out.append(item)
        return tuple(out)


def load_robot_model(path: str | Path | None = None) -> RobotModel:
    """Read and validate a robot file (default: the shipped ER50 file)."""
    file = Path(path) if path is not None else default_robot_file()
    shown = str(file)
    try:
        text = file.read_bytes().decode("utf-8")
    except FileNotFoundError:
        raise RobotFileError(f"{shown}: robot file not found") from None
    except UnicodeDecodeError as exc:
        raise RobotFileError(
            f"{shown}: not UTF-8 text ({exc.reason} at byte {exc.start})") from None
    except OSError as exc:
        raise RobotFileError(f"{shown}: cannot read robot file: {exc.strerror}") from None
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise RobotFileError(f"{shown}: not valid TOML: {exc}") from None
    r = _Reader(shown, data)

    dh_raw = r.raw("dh")
    if not isinstance(dh_raw, list) or len(dh_raw) != DOF:
        count = len(dh_raw) if isinstance(dh_raw, list) else dh_raw
        raise r.fail("dh", f"must hold {DOF} [[dh]] rows", count)
    dh = tuple(
        DHRow(
            d_mm=r.number(f"dh.{i}.d_mm"),
            a_mm=r.number(f"dh.{i}.a_mm"),
            alpha_deg=r.number(f"dh.{i}.alpha_deg"),
            theta_offset_deg=r.number(f"dh.{i}.theta_offset_deg"),
        )
        for i in range(DOF)
    )

    min_deg = r.vector("joints.min_deg")
    max_deg = r.vector("joints.max_deg")
    for i, (lo, hi) in enumerate(zip(min_deg, max_deg, strict=True)):
        if lo >= hi:
            raise r.fail(f"joints.min_deg[{i}]", f"must be below joints.max_deg[{i}] = {hi}", lo)
    home = r.vector("joints.home_deg")
    for i, h in enumerate(home):
        if not min_deg[i] <= h <= max_deg[i]:
            raise r.fail(f"joints.home_deg[{i}]",
                         f"outside the joint range [{min_deg[i]}, {max_deg[i]}]", h)

    counts_raw = r.raw("drives.encoder_counts_per_rev")
    if not isinstance(counts_raw, list) or len(counts_raw) != DOF:
        raise r.fail("drives.encoder_counts_per_rev", f"must be a list of {DOF} integers",
                     counts_raw)
    counts = []
    for i, c in enumerate(counts_raw):
        if isinstance(c, bool) or not isinstance(c, int) or c <= 0:
            raise r.fail(f"drives.encoder_counts_per_rev[{i}]", "must be a positive integer", c)
        counts.append(c)

    ff = r.vector("drives.velocity_feedforward", nonneg=True)
    for i, f in enumerate(ff):
        if f > 1.0:
            raise r.fail(f"drives.velocity_feedforward[{i}]", "must be within 0..1", f)

    convention = r.string("orientation.convention")
    if convention not in CONVENTIONS:
        raise r.fail("orientation.convention", f"must be one of {', '.join(CONVENTIONS)}",
                     convention)

    sing = SingularityThresholds(
        wrist_stop_deg=r.number("singularity.wrist_stop_deg", positive=True),
        wrist_warn_deg=r.number("singularity.wrist_warn_deg", positive=True),
        elbow_stop_deg=r.number("singularity.elbow_stop_deg", positive=True),
        elbow_warn_deg=r.number("singularity.elbow_warn_deg", positive=True),
        shoulder_stop_mm=r.number("singularity.shoulder_stop_mm", positive=True),
        shoulder_warn_mm=r.number("singularity.shoulder_warn_mm", positive=True),
    )
    for kind in ("wrist", "elbow", "shoulder"):
        unit = "mm" if kind == "shoulder" else "deg"
        stop = getattr(sing, f"{kind}_stop_{unit}")
        warn = getattr(sing, f"{kind}_warn_{unit}")
        if warn < stop:
            raise r.fail(f"singularity.{kind}_warn_{unit}",
                         f"must be >= singularity.{kind}_stop_{unit} = {stop}", warn)

    model = RobotModel(
        source=shown,
        name=r.string("robot.name"),
        dh=dh,
        min_deg=min_deg,
        max_deg=max_deg,
        max_speed_deg_s=r.vector("joints.max_speed_deg_s", positive=True),
        max_accel_deg_s2=r.vector("joints.max_accel_deg_s2", positive=True),
        max_jerk_deg_s3=r.vector("joints.max_jerk_deg_s3", positive=True),
        home_deg=home,
        ratio_4_to_5=r.number("coupling.ratio_4_to_5"),
        ratio_4_to_6=r.number("coupling.ratio_4_to_6"),
        ratio_5_to_6=r.number("coupling.ratio_5_to_6"),
        gear_ratio=r.vector("drives.gear_ratio", positive=True),
        encoder_counts_per_rev=tuple(counts),
        following_error_limit_deg=r.vector("drives.following_error_limit_deg", positive=True),
        position_gain_per_s=r.vector("drives.position_gain_per_s", positive=True),
        velocity_feedforward=ff,
        convention=convention,
        tool_name=r.string("tool.name"),
        tool_pose=r.vector("tool.pose"),
        singularity=sing,
        cartesian=CartesianLimits(
            max_tcp_speed_mm_s=r.number("cartesian.max_tcp_speed_mm_s", positive=True),
            max_tcp_accel_mm_s2=r.number("cartesian.max_tcp_accel_mm_s2", positive=True),
            max_tcp_jerk_mm_s3=r.number("cartesian.max_tcp_jerk_mm_s3", positive=True),
            max_orient_speed_deg_s=r.number("cartesian.max_orient_speed_deg_s", positive=True),
            max_orient_accel_deg_s2=r.number("cartesian.max_orient_accel_deg_s2", positive=True),
            max_orient_jerk_deg_s3=r.number("cartesian.max_orient_jerk_deg_s3", positive=True),
        ),
        manual_tcp_speed_max_mm_s=r.number("safety.manual_tcp_speed_max_mm_s", positive=True),
    )
    _check_structure(r, model)
    return model


def _check_structure(r: _Reader, model: RobotModel) -> None:
    """The closed-form IK needs an ER50-type arm: say which key breaks that."""
    need = {
        "dh.0.alpha_deg": (model.dh[0].alpha_deg, 90.0),
        "dh.1.alpha_deg": (model.dh[1].alpha_deg, 0.0),
        "dh.2.alpha_deg": (model.dh[2].alpha_deg, 90.0),
        "dh.3.alpha_deg": (model.dh[3].alpha_deg, 90.0),
        "dh.4.alpha_deg": (model.dh[4].alpha_deg, 90.0),
        "dh.5.alpha_deg": (model.dh[5].alpha_deg, 0.0),
        "dh.1.d_mm": (model.dh[1].d_mm, 0.0),
        "dh.2.d_mm": (model.dh[2].d_mm, 0.0),
        "dh.3.a_mm": (model.dh[3].a_mm, 0.0),
        "dh.4.a_mm": (model.dh[4].a_mm, 0.0),
        "dh.4.d_mm": (model.dh[4].d_mm, 0.0),
        "dh.5.a_mm": (model.dh[5].a_mm, 0.0),
    }
    for key, (have, want) in need.items():
        if abs(have - want) > 1e-12:
            raise r.fail(key, f"the closed-form solver needs {want} here "
                              "(ER50-type arm with a spherical wrist)", have)
    if model.dh[1].a_mm <= 0:
        raise r.fail("dh.1.a_mm", "upper arm length must be > 0", model.dh[1].a_mm)
