"""commands.validate(): every field of every command checked by type and range,
answers naming the command and the field, never an exception.

Pure checks on command objects; the same commands sent to a running worker
are in test_commands_replies.py and test_commands_fuzz.py."""

from __future__ import annotations

import dataclasses
import math
import pathlib
from fractions import Fraction

import numpy as np
import pytest

from er50hmi.motion import commands as c

ZERO6 = (0.0,) * 6
POSE = (1000.0, 0.0, 1500.0, 180.0, 90.0, 180.0)


class Hostile:
    """Every method a checker might call raises."""

    def _boom(self, *_a: object, **_k: object) -> object:
        raise RuntimeError("hostile")

    __eq__ = __ne__ = __lt__ = __le__ = __gt__ = __ge__ = _boom  # type: ignore[assignment]
    __hash__ = _boom  # type: ignore[assignment]
    __bool__ = __len__ = __iter__ = __float__ = __int__ = __index__ = _boom
    __fspath__ = __repr__ = __str__ = __format__ = __getitem__ = __contains__ = _boom


class HostileFloat(float):
    def _boom(self, *_a: object, **_k: object) -> object:
        raise RuntimeError("hostile")

    __eq__ = __lt__ = __le__ = __gt__ = __ge__ = __float__ = __repr__ = _boom  # type: ignore[assignment]
    __hash__ = _boom  # type: ignore[assignment]


class HostileStr(str):
    def _boom(self, *_a: object, **_k: object) -> object:
        raise RuntimeError("hostile")

    __eq__ = __len__ = __iter__ = __repr__ = __str__ = strip = isprintable = _boom  # type: ignore[assignment]
    __hash__ = _boom  # type: ignore[assignment]


class HostileTuple(tuple):
    def _boom(self, *_a: object, **_k: object) -> object:
        raise RuntimeError("hostile")

    __len__ = __iter__ = __getitem__ = __repr__ = _boom  # type: ignore[assignment]


WELL_FORMED: list[c.Command] = [
    c.Power(on=True), c.Power(on=False), c.Reset(), c.SetMode(c.OperatingMode.AUTOMATIC),
    c.SetOverride(1), c.SetOverride(100.0), c.SetOverride(np.float64(42.5)),
    c.SetSpeedMode(c.SpeedMode.HIGH),
    c.DefineFrame(name="gripper", kind="tool", pose=(0.0, 0.0, 150.0, 0.0, 0.0, 0.0)),
    c.DefineFrame(name="table 2", kind="user", pose=[100, 0, 0, 0, 0, 90]),
    c.DefineFrame(name="t" * c.NAME_MAX_LEN, kind="user", pose=np.zeros(6)),
    c.DeleteFrame(name="gripper", kind="tool"), c.DeleteFrame(name="table 2", kind="user"),
    c.SelectFrame("base"), c.SelectFrame("tool"), c.SelectTool("flange"), c.Heartbeat(),
    c.HoldToRun(), c.HoldToRun(0.0), c.HoldToRun(c.HOLD_TO_RUN_MAX_S),
    c.JogJoint(axis=6, direction=-1), c.JogJoint(axis=np.int64(1), direction=1),
    c.JogCartesian(axis=c.CartesianAxis.C, direction=1), c.JogStop(),
    c.JogJointStep(axis=2, direction=-1, step_deg=0.01),
    c.JogCartesianStep(axis=c.CartesianAxis.Z, direction=1, step=10.0),
    c.MoveJ(joints_deg=ZERO6), c.MoveJ(joints_deg=[10, -20, 30, 0, 45, 0], speed_percent=100),
    c.MoveJ(joints_deg=np.array([1.0, 2.0, 3.0, 4.0, 5.0, 6.0]), tag=-12),
    c.MoveJ(pose=POSE, config=("front", "up", "noflip")),
    c.MoveJ(pose=POSE, config=["rear", "down", "flip"], speed_percent=0.5, tag=c.TAG_MAX),
    c.MoveL(pose=POSE, speed_mm_s=250.0), c.MoveL(pose=POSE, speed_mm_s=1, orient_speed_deg_s=30),
    c.MoveC(via=POSE, pose=POSE, speed_mm_s=c.SPEED_MAX_MM_S, tag=7),
    c.Dwell(0.0), c.Dwell(c.DWELL_MAX_S), c.Home(), c.Home(speed_percent=100),
    c.Stop(), c.ReleaseStop(), c.Pause(), c.Resume(), c.Abort(), c.EmergencyStop(),
    c.StartRecording("/tmp/x.csv"), c.StartRecording(pathlib.Path("rec") / "x.csv"),
    c.StopRecording(), c.InjectFault(kind="drive_fault", axis=3),
    c.InjectFault(kind="comm_restore"), c.SetCompensation(enabled=False),
    c.ResetCycleStats(), c.Shutdown(),
    c.SetOutput(channel=1, on=True), c.SetOutput(channel=16, on=False, program=True, tag=3),
    c.WaitInput(channel=2, on=True), c.WaitInput(channel=16, on=False, timeout_s=0.5, tag=9),
    c.SetInput(channel=5, on=True),
]


def build(cls: type[c.Command], **values: object) -> c.Command:
    """A command with these field values and the rest from its well-formed example,
    whatever the constructor would think of them."""
    example = next(cmd for cmd in WELL_FORMED if type(cmd) is cls)
    cmd = object.__new__(cls)
    for f in dataclasses.fields(cls):
        object.__setattr__(cmd, f.name, values.get(f.name, getattr(example, f.name)))
    return cmd


def test_every_field_of_every_command_has_a_spec() -> None:
    types = c.command_types()
    assert len(types) >= 30 and c.MoveJ in types and c.InjectFault in types
    missing = [f"{cls.__name__}.{f.name}" for cls in types for f in dataclasses.fields(cls)
               if c.field_spec(f) is None]
    assert not missing, f"fields without a spec: {missing}"


def test_a_field_without_a_spec_is_itself_reported() -> None:
    @dataclasses.dataclass(frozen=True)
    class Sneaky(c.Command):
        speed: float = 1.0

    assert c.validate(Sneaky()) == ("Sneaky.speed: the field has no spec "
                                    "(declare it with commands.spec)")
    assert Sneaky not in c.command_types()  # the commands of commands.py only


def test_every_command_type_has_a_well_formed_example_here() -> None:
    assert {type(cmd) for cmd in WELL_FORMED} == set(c.command_types())


@pytest.mark.parametrize("cmd", WELL_FORMED, ids=lambda cmd: cmd.type_name)
def test_well_formed_commands_pass(cmd: c.Command) -> None:
    assert c.validate(cmd) == ""


@pytest.mark.parametrize(("cmd", "reason"), [
    (c.MoveJ(config=5), "MoveJ.config: must be (front|rear, up|down, noflip|flip), got 5"),
    (c.MoveJ(joints_deg=ZERO6, tag="x"),
     "MoveJ.tag: must be an integer in -2147483647..2147483647, got 'x'"),
    (c.MoveJ(joints_deg=ZERO6, tag=True),
     "MoveJ.tag: must be an integer in -2147483647..2147483647, got True"),
    (c.SetMode(mode=None), "SetMode.mode: must be an OperatingMode (MANUAL or AUTOMATIC), "
                           "got None"),
    (c.SetMode(mode="MANUAL"), "SetMode.mode: must be an OperatingMode (MANUAL or AUTOMATIC), "
                               "got 'MANUAL'"),
    (c.DefineFrame(name=5, kind="user", pose=ZERO6),
     "DefineFrame.name: must be a name of 1 to 64 printable characters without spaces at "
     "either end, got 5"),
    (c.DefineFrame(name="a", kind="x", pose=ZERO6), "DefineFrame.kind: must be 'tool' or "
                                                    "'user', got 'x'"),
    (c.DefineFrame(name="base", kind="user", pose=ZERO6),
     "DefineFrame.name: 'base' is reserved (base, tool)"),
    (c.DefineFrame(name="a", kind="user", pose=(0.0, 0.0, 0.0, 0.0, 0.0, 1e5)),
     "DefineFrame.pose[6]: c must be a finite number in -10000..10000 deg, got 100000.0"),
    (c.SelectFrame(name=["x"]), "SelectFrame.name: must be a name of 1 to 64 printable "
                                "characters without spaces at either end, got ['x']"),
    (c.SelectTool(name="x" * 65), "SelectTool.name: must be a name of 1 to 64 printable "
                                  "characters without spaces at either end, got "
                                  "'xxxxxxxxxxxxxxxxxxxxx...xxxxxxxxxxxxxxxxxxxxxx'"),
    (c.SelectTool(name=" x"), "SelectTool.name: must be a name of 1 to 64 printable "
                              "characters without spaces at either end, got ' x'"),
    (c.StartRecording(path=None), "StartRecording.path: must be a file path (a str or "
                                  "pathlib path of 1 to 4096 characters, no NUL), got None"),
    (c.StartRecording(path="a\x00b"), "StartRecording.path: must be a file path (a str or "
                                      "pathlib path of 1 to 4096 characters, no NUL), got "
                                      "'a\\x00b'"),
    (c.StartRecording(path="\ud800.csv"),
     "StartRecording.path: cannot be encoded for the file system: '\\ud800.csv'"),
    (c.SetSpeedMode(mode="High"), "SetSpeedMode.mode: must be a SpeedMode (SLOW, MIDDLE or "
                                  "HIGH), got 'High'"),
    (c.Power(on="off"), "Power.on: must be True or False, got 'off'"),
    (c.Power(on=1), "Power.on: must be True or False, got 1"),
    (c.Power(on=np.bool_(True)), "Power.on: must be True or False, got np.True_"),
    (c.SetOverride(0.0), "SetOverride.percent: must be a finite number in 1..100 %, got 0.0"),
    (c.HoldToRun(1.5), "HoldToRun.duration_s: must be a finite number in 0..1 s, got 1.5"),
    (c.Dwell(c.DWELL_MAX_S + 1), "Dwell.seconds: must be a finite number in 0..3600 s, "
                                 "got 3601.0"),
    (c.Dwell(float("inf")), "Dwell.seconds: must be a finite number in 0..3600 s, got inf"),
    (c.Home(speed_percent=0), "Home.speed_percent: must be a finite number above 0 and at "
                              "most 100 %, got 0"),
    (c.MoveJ(joints_deg=ZERO6, speed_percent=100.01),
     "MoveJ.speed_percent: must be a finite number above 0 and at most 100 %, got 100.01"),
    (c.MoveJ(joints_deg=(1.0, 2.0, 3.0)),
     "MoveJ.joints_deg: needs 6 values (J1..J6 deg in ±10000, each finite), got (1.0, 2.0, 3.0)"),
    (c.MoveJ(joints_deg=(0.0, 0.0, 0.0, 0.0, math.nan, 0.0)),
     "MoveJ.joints_deg[5]: J5 must be a finite number in -10000..10000 deg, got nan"),
    (c.MoveJ(joints_deg=ZERO6, pose=POSE), "MoveJ.joints_deg/pose: needs either joints or a "
                                           "pose (joints_deg= or pose=), not both"),
    (c.MoveJ(), "MoveJ.joints_deg/pose: needs either joints or a pose (joints_deg= or pose=), "
                "got neither"),
    (c.MoveJ(joints_deg=ZERO6, config=("front", "up", "flip")),
     "MoveJ.config: applies to a pose target only (pose=), not to joints_deg="),
    (c.MoveJ(pose=POSE, config=("front", "up", "nowhere")),
     "MoveJ.config: must be (front|rear, up|down, noflip|flip), got ('front', 'up', "
     "'nowhere') (no wrist configuration 'nowhere')"),
    (c.MoveL(pose=(2e5, 0.0, 0.0, 0.0, 0.0, 0.0), speed_mm_s=10.0),
     "MoveL.pose[1]: x must be a finite number in -100000..100000 mm, got 200000.0"),
    (c.MoveL(pose=POSE, speed_mm_s=10.0, orient_speed_deg_s=0.0),
     "MoveL.orient_speed_deg_s: must be a finite number above 0 and at most 10000 deg/s, "
     "got 0.0"),
    (c.MoveC(via=(1.0,) * 5, pose=POSE, speed_mm_s=5.0),
     "MoveC.via: needs 6 values (x, y, z mm in ±100000, a, b, c deg in ±10000, each finite), "
     "got (1.0, 1.0, 1.0, 1.0, 1.0)"),
    (c.JogJoint(axis=7, direction=1), "JogJoint.axis: no axis 7: must be an integer in 1..6"),
    (c.JogJoint(axis=1.0, direction=1), "JogJoint.axis: must be an integer in 1..6, got 1.0"),
    (c.JogJoint(axis=1, direction=True), "JogJoint.direction: must be +1 or -1, got True"),
    (c.JogCartesian(axis="X", direction=1), "JogCartesian.axis: must be a CartesianAxis "
                                            "(X, Y, Z, A, B or C), got 'X'"),
    (c.InjectFault(kind="meteor"), "InjectFault.kind: must be 'drive_fault', "
                                   "'following_error', 'comm_loss' or 'comm_restore', "
                                   "got 'meteor'"),
    (c.SetCompensation(enabled=None), "SetCompensation.enabled: must be True or False, "
                                      "got None"),
    (c.Power(on=True, id="7"), "Power.id: must be an integer in 1..9223372036854775807, "
                               "got '7'"),
    (c.Power(on=True, id=0), "Power.id: must be an integer in 1..9223372036854775807, got 0"),
])
def test_malformed_fields_are_named_with_what_they_must_be(cmd: c.Command, reason: str) -> None:
    assert c.validate(cmd) == reason


HOSTILE_VALUES: list[object] = [
    Hostile(), HostileFloat(1.0), HostileStr("tool"), HostileTuple(ZERO6), object(),
    10**5000, -(10**5000), 2**64, float("nan"), float("-inf"), 1e308, complex(1, 1),
    b"tool", bytearray(b"x"), {}, {"on": True}, set(), [[[[[]]]]], [ZERO6] * 6,
    [0.0] * 100_000, "x" * 100_000, np.array([[1.0] * 6]), np.array(["a"] * 6),
    np.float64("nan"), Fraction(1, 2), Ellipsis, type, print, c.SpeedMode.HIGH,
    c.OperatingMode.MANUAL, None, True, "", "\ud800", pathlib.Path("\x00"),
]


@pytest.mark.parametrize("value", HOSTILE_VALUES, ids=lambda v: type(v).__name__)
def test_validate_never_raises_whatever_a_field_holds(value: object) -> None:
    """Each value in each field: an answer (naming the field unless the value is fine there)."""
    for cls in c.command_types():
        for f in dataclasses.fields(cls):
            cmd = build(cls, **{f.name: value})
            why = c.validate(cmd)
            assert isinstance(why, str)
            if why:
                assert why.startswith(f"{cls.__name__}.{f.name}") or (
                    cls is c.MoveJ and why.startswith("MoveJ.")), why
                assert len(why) < 400, why


def test_validate_answers_a_command_missing_a_field_and_a_non_command() -> None:
    cmd = object.__new__(c.MoveL)
    object.__setattr__(cmd, "id", 5)
    assert c.validate(cmd) == "MoveL.pose: missing"
    assert c.validate(5) == "not a command: 5"
    assert c.validate(Hostile()) == "not a command: <Hostile object>"


def test_check_id_names_the_field() -> None:
    assert c.check_id(c.Reset()) == ""
    assert c.check_id(build(c.Reset, id=Hostile())) == (
        "Reset.id: must be an integer in 1..9223372036854775807, got <Hostile object>")
    assert c.check_id(object.__new__(c.Reset)) == "Reset.id: missing"


def test_bounds_are_exported_for_the_program_compiler() -> None:
    assert c.DWELL_MAX_S == 3600.0 and c.NAME_MAX_LEN == 64 and c.PATH_MAX_LEN == 4096
    assert c.validate(c.Dwell(c.DWELL_MAX_S)) == ""
    assert c.validate(c.Dwell(math.nextafter(c.DWELL_MAX_S, math.inf))) != ""
    assert c.validate(c.SelectTool("n" * c.NAME_MAX_LEN)) == ""
    assert c.validate(c.SelectTool("n" * (c.NAME_MAX_LEN + 1))) != ""
