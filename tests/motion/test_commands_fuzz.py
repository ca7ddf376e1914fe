"""Malformed values in every field of every command, sent to a worker running a
full-speed MoveJ (issue 7 §1): each one is rejected naming the field, the
worker lives, nothing stops, and the MoveJ reaches its target.

The fields come from the dataclasses (``commands.command_types()`` and each
field's ``Spec``), so a new command or field is fuzzed without touching this
file; a new kind of ``Spec`` makes :func:`bad_values` fail until it knows how to
break it. The malformed values per spec kind are written here, independently
of ``commands.validate``: wrong types, None, bools, non-finite, out of range,
huge, empty, nested, and objects whose every method raises.

Well-formed stopping commands are not part of this (they must stop the move);
the ``id`` field is not either: a reply to a malformed id cannot be addressed
(see test_commands_replies.py::test_a_command_with_a_malformed_id_is_reported_as_an_event).

The hypothesis examples are seeded (``derandomize``): CI sees the same ones.
``ER50_COMMANDS_FUZZ_EXAMPLES=5000`` runs that many fresh random ones.
"""

from __future__ import annotations

import dataclasses
import math
import os
import pathlib
import time
from collections.abc import Callable
from decimal import Decimal
from fractions import Fraction
from typing import Any

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from er50hmi.motion import commands as c
from er50hmi.motion.cell import Cell
from er50hmi.motion.status import Event, GroupState, Reply, ReplyKind, Status

from .helpers import Q_GENERAL, expect, power_on, sim_cell, wait_status

FAR_A = (-160.0, -100.0, -50.0, -300.0, -100.0, -300.0)
FAR_B = (160.0, 50.0, 200.0, 300.0, 100.0, 300.0)
SETTINGS = ("mode", "speed_mode", "override_percent", "frame", "tool", "frames", "tools",
            "recording", "compensation", "powered", "stop_held", "paused", "estop_latched")

_EXAMPLES = int(os.environ.get("ER50_COMMANDS_FUZZ_EXAMPLES", "0"))
settings.register_profile(
    "er50-commands-fuzz", max_examples=_EXAMPLES or 150, derandomize=not _EXAMPLES,
    deadline=None, database=None, print_blob=True,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])


# ---- values that break things -----------------------------------------------------------
def _boom(*_a: object, **_k: object) -> Any:
    raise RuntimeError("hostile")


class Hostile:
    """Every method a checker might call raises."""

    __eq__ = __ne__ = __lt__ = __le__ = __gt__ = __ge__ = _boom
    __hash__ = _boom  # type: ignore[assignment]
    __bool__ = __len__ = __iter__ = __float__ = __int__ = __index__ = __complex__ = _boom
    __fspath__ = __repr__ = __str__ = __format__ = __getitem__ = __contains__ = _boom
    __reduce__ = __reduce_ex__ = __copy__ = __deepcopy__ = _boom  # type: ignore[assignment]


class HostileFloat(float):
    __eq__ = __ne__ = __lt__ = __le__ = __gt__ = __ge__ = __float__ = __repr__ = _boom  # type: ignore[assignment]
    __hash__ = __bool__ = __abs__ = __neg__ = __sub__ = __add__ = _boom  # type: ignore[assignment]


class HostileInt(int):
    __eq__ = __ne__ = __lt__ = __le__ = __gt__ = __ge__ = __index__ = __repr__ = _boom  # type: ignore[assignment]
    __hash__ = __bool__ = __abs__ = __sub__ = __add__ = __int__ = _boom  # type: ignore[assignment]


class HostileStr(str):
    __eq__ = __ne__ = __len__ = __iter__ = __repr__ = __str__ = __getitem__ = _boom  # type: ignore[assignment]
    __hash__ = strip = isprintable = encode = __contains__ = _boom  # type: ignore[assignment]


class HostileTuple(tuple):
    __len__ = __iter__ = __getitem__ = __repr__ = __eq__ = __hash__ = _boom  # type: ignore[assignment]


class HostileList(list):
    __len__ = __iter__ = __getitem__ = __repr__ = __eq__ = _boom  # type: ignore[assignment]


class HostilePath(os.PathLike):
    __fspath__ = __repr__ = __str__ = __eq__ = __hash__ = _boom  # type: ignore[assignment]


class ForeignPath(os.PathLike):
    """Well-behaved, but its ``__fspath__`` would run inside the cycle."""

    def __fspath__(self) -> str:
        return "recording.csv"


class HostilePurePath(pathlib.PurePosixPath):
    __fspath__ = __str__ = _boom  # type: ignore[assignment]


@dataclasses.dataclass(frozen=True)
class Bad:
    """A malformed value, made fresh for each command; its repr is the label
    (hypothesis prints it, and some of these values cannot be printed)."""

    label: str
    make: Callable[[], object]

    def __repr__(self) -> str:
        return self.label


def bad(label: str, make: Callable[[], object]) -> Bad:
    return Bad(label, make)


def const(value: object, label: str | None = None) -> Bad:
    return Bad(label or c.show(value), lambda: value)


# Malformed for a field of any kind.
UNIVERSAL: list[Bad] = [
    bad("Hostile()", Hostile), bad("HostileFloat(50)", lambda: HostileFloat(50.0)),
    bad("HostileInt(1)", lambda: HostileInt(1)),
    bad("HostileStr('tool')", lambda: HostileStr("tool")),
    bad("HostileTuple(6 zeros)", lambda: HostileTuple((0.0,) * 6)),
    bad("HostileList(6 zeros)", lambda: HostileList([0.0] * 6)),
    bad("HostilePath()", HostilePath), bad("object()", object),
    const(float("nan")), const(float("inf")), const(float("-inf")), const(1e308),
    const(-1e308), bad("10**5000", lambda: 10**5000), bad("-10**400", lambda: -(10**400)),
    const(2**64), const(complex(1.0, 1.0)), const(b"tool"),
    bad("bytearray", lambda: bytearray(b"x")),
    bad("{}", dict), bad("{'on': True}", lambda: {"on": True}), bad("set()", set),
    const(frozenset({1})), bad("[[[[[]]]]]", lambda: [[[[[]]]]]),
    bad("[(0,)*6]*6", lambda: [(0.0,) * 6] * 6), bad("[0.0]*100000", lambda: [0.0] * 100_000),
    bad("'x'*100000", lambda: "x" * 100_000), bad("np 2-D", lambda: np.zeros((1, 6))),
    bad("np str array", lambda: np.array(["a"] * 6)), const(np.float64("nan")),
    const(np.float64("inf")), const(Decimal("1")), const(Fraction(1, 2)), const(Ellipsis),
    const(type), const(print), bad("lambda", lambda: (lambda: 1)), const(range(6)),
    bad("iter", lambda: iter((0.0,) * 6)),
]


def _other_enum_members(enum: type) -> list[Bad]:
    out = []
    for other in (c.OperatingMode, c.SpeedMode, c.CartesianAxis):
        if other is not enum:
            out.append(const(next(iter(other))))
    return out


def bad_values(s: c.Spec) -> list[Bad]:
    """Values ``s`` must refuse, from the spec's kind and bounds."""
    optional = isinstance(s, c.Optional)
    inner = s.inner if isinstance(s, c.Optional) else s
    out = list(UNIVERSAL)
    if not optional:
        out.append(const(None))
    if not isinstance(inner, c.Flag):
        out += [const(True), const(False), const(np.bool_(True))]
    if not isinstance(inner, c.Choice | c.Name | c.FilePath):
        out += [const(""), const("x"), const("High"), const("off"), const("1"), const("tool")]
    if not isinstance(inner, c.Integer | c.OneOf | c.Real):
        out += [const(0), const(1), const(-1), const(5), const(0.5), const(np.int64(1))]
    if isinstance(inner, c.Flag):
        out += [const(0), const(1), const(1.0), const("True"), const("off"), const(np.bool_(False))]
    elif isinstance(inner, c.Integer):
        lo, hi = inner.lo, inner.hi
        out += [const(lo - 1), const(hi + 1), const(float(lo)), const(float(hi)),
                const(np.float64(lo)), const(Fraction(lo)), const(str(lo)), const(-(2**70)),
                const(2**70)]
    elif isinstance(inner, c.OneOf):
        out += [const(0), const(2), const(-2), const(1.0), const(-1.0), const(np.float64(1.0)),
                const("+1")]
    elif isinstance(inner, c.Real):
        lo, hi = inner.lo, inner.hi
        below = lo if inner.lo_open else math.nextafter(lo, -math.inf)
        out += [const(below), const(math.nextafter(hi, math.inf)), const(hi * 2 + 1),
                const(-abs(hi) * 2 - 1), const(np.float32(hi * 2 + 1)), const(str(hi)),
                const(Decimal(str(hi))), const(-1e300), const(2**1100 if hi > 0 else -(2**1100))]
        if inner.lo_open:
            out += [const(-0.0), const(0)]
    elif isinstance(inner, c.Member):
        for m in inner.enum:
            out += [const(m.value), const(m.name)]
        out += _other_enum_members(inner.enum)
        out.append(const(inner.enum))
    elif isinstance(inner, c.Choice):
        for o in inner.options:
            out += [const(o.upper()), const(o + " "), const(" " + o), const(o.encode())]
        out += [const(""), const("x"), bad("HostileStr(option)",
                                            lambda: HostileStr(inner.options[0]))]
    elif isinstance(inner, c.Name):
        out += [const(""), const(" a"), const("a "), const("n" * (inner.max_len + 1)),
                const("a\x00b"), const("a\nb"), const("\ud800"), const("\x1b[2J"),
                const(b"name")]
        out += [const(r) for r in inner.reserved]
    elif isinstance(inner, c.FilePath):
        out += [const(""), const("a\x00b.csv"), const("p" * (inner.max_len + 1)),
                const("\ud800.csv"), const(b"/tmp/x.csv"), bad("ForeignPath()", ForeignPath),
                bad("HostilePurePath('x')", lambda: HostilePurePath("x")),
                bad("Path('a'*5000)", lambda: pathlib.Path("a" * 5000))]
    elif isinstance(inner, c.Vector):
        n = len(inner.items)
        good = [valid_value(item) for item in inner.items]
        out += [const(tuple(good[:-1])), const((*good, good[0])), const(()),
                const([]), const(good[:-1]), const("abcdef"[:n]),
                bad("np zeros(n+1)", lambda: np.zeros(n + 1))]
        for i, item in enumerate(inner.items):
            for e in bad_values(item):
                if e.label == "None" and isinstance(item, c.Optional):
                    continue
                out.append(_with_element(good, i, e, tuple))
        out.append(_with_element(good, n - 1, const(float("nan")), list))
    else:
        raise AssertionError(f"no malformed values for the spec {s!r}: teach bad_values()")
    return out


def _with_element(good: list[object], i: int, e: Bad, seq: type) -> Bad:
    def make() -> object:
        v = list(good)
        v[i] = e.make()
        return seq(v)

    return Bad(f"{seq.__name__} with [{i}] = {e.label}", make)


def valid_value(s: c.Spec) -> object:
    """A well-formed value for ``s`` (the fields a case does not break)."""
    if isinstance(s, c.Optional):
        return None
    if isinstance(s, c.Flag):
        return False
    if isinstance(s, c.Integer):
        return max(s.lo, min(s.hi, 1))
    if isinstance(s, c.OneOf):
        return s.values[0]
    if isinstance(s, c.Real):
        return s.hi
    if isinstance(s, c.Member):
        return next(iter(s.enum))
    if isinstance(s, c.Choice):
        return s.options[0]
    if isinstance(s, c.Name):
        return "fuzz"
    if isinstance(s, c.FilePath):
        return "fuzz.csv"
    if isinstance(s, c.Vector):
        return tuple(valid_value(item) for item in s.items)
    raise AssertionError(f"no valid value for the spec {s!r}: teach valid_value()")


@dataclasses.dataclass(frozen=True)
class FieldCase:
    cls: type[c.Command]
    name: str
    spec: c.Spec

    def __repr__(self) -> str:
        return f"{self.cls.__name__}.{self.name}"

    def build(self, value: object) -> c.Command:
        """The command with ``value`` in this field and well-formed values elsewhere,
        past the constructor (which could refuse or convert)."""
        cmd = object.__new__(self.cls)
        for f in dataclasses.fields(self.cls):
            if f.name == "id":
                v: object = c.next_id()
            elif f.name == self.name:
                v = value
            else:
                spec = c.field_spec(f)
                assert spec is not None, f"{self.cls.__name__}.{f.name} has no spec"
                v = valid_value(spec)
            object.__setattr__(cmd, f.name, v)
        return cmd


FIELDS: list[FieldCase] = [
    FieldCase(cls, f.name, spec)
    for cls in c.command_types() for f in dataclasses.fields(cls)
    if f.name != "id" and (spec := c.field_spec(f)) is not None
]


def test_every_field_of_every_command_is_fuzzed() -> None:
    every = {(cls.__name__, f.name) for cls in c.command_types()
             for f in dataclasses.fields(cls) if f.name != "id"}
    assert {(case.cls.__name__, case.name) for case in FIELDS} == every
    assert len(FIELDS) >= 35
    for case in FIELDS:  # well-formed elsewhere: the broken field is the only complaint
        assert len(bad_values(case.spec)) > 40, case


# ---- a worker running a full-speed MoveJ ------------------------------------------------------
class MovingCell:
    """Keeps a full-speed MoveJ running between FAR_A and FAR_B and checks each
    one: DONE, at its target (actual joints within 0.01 deg), no error stop."""

    def __init__(self, cell: Cell) -> None:
        self.cell = cell
        self.targets = [FAR_A, FAR_B]
        self.legs = 0
        self.move_id = 0
        self.target: tuple[float, ...] = Q_GENERAL
        self.sent = self.during = 0
        self._pending: dict[int, tuple[FieldCase, Bad]] = {}
        self._seen: dict[int, bool] = {}
        self.before: tuple[object, ...] = ()
        cell.add_listener(self._on_item)

    def _on_item(self, item: Event | Reply) -> None:
        # In the event thread, right after the worker published the status of the
        # cycle that answered: still on this move means it landed during the move.
        if isinstance(item, Reply) and item.id in self._pending:
            self._seen[item.id] = self.cell.status().active_id == self.move_id

    def start(self) -> None:
        power_on(self.cell)
        self.before = settings_of(self.cell.status())

    def ensure_moving(self) -> None:
        """Until a MoveJ is seen under way (not yet near its end)."""
        while True:
            if self.move_id:
                st = self.cell.status()
                if st.active_id == self.move_id and st.progress < 0.8:
                    return
                self.finish()
            self.target = self.targets[self.legs % 2]
            self.legs += 1
            self.move_id = self.cell.send(c.MoveJ(joints_deg=self.target, speed_percent=100.0))
            expect(self.cell.wait_accepted(self.move_id, 30.0), ReplyKind.ACCEPTED)
            wait_status(self.cell, lambda s: s.active_id == self.move_id
                        or any(r.final for r in self.cell.replies(self.move_id)),
                        30.0, "the MoveJ under way")

    def finish(self) -> None:
        expect(self.cell.wait(self.move_id, 60.0), ReplyKind.DONE)
        wait_status(self.cell, lambda s: max(abs(a - b) for a, b in
                                             zip(s.joints_deg, self.target, strict=True)) < 0.01,
                    10.0, f"the actual joints at the MoveJ target {self.target}")
        self.healthy()
        self.move_id = 0

    def healthy(self) -> Status:
        st = self.cell.status()
        assert self.cell.worker.is_alive(), self.cell.worker.crashed
        assert st.error == "" and st.group_state is not GroupState.ERROR_STOP, st.error
        assert settings_of(st) == self.before, "a malformed command changed a setting"
        return st

    def send_malformed(self, cases: list[tuple[FieldCase, Bad]]) -> None:
        self.ensure_moving()
        ids = []
        for case, b in cases:
            cmd = case.build(b.make())
            self._pending[cmd.id] = (case, b)
            ids.append(self.cell.send(cmd))
        for cid in ids:
            case, b = self._pending[cid]
            r = self.cell.wait(cid, 30.0)
            name = f"{case.cls.__name__}.{case.name}"
            assert r.kind is ReplyKind.REJECTED, (name, b, r)
            assert name in r.reason and r.command == case.cls.__name__, (name, b, r)
            assert len(r.reason) < 500, (name, b, r)
        self.sent += len(ids)
        time.sleep(0)  # let the event thread note the last reply
        for cid in ids:
            self.during += bool(self._seen.pop(cid, False))
            del self._pending[cid]
        self.healthy()

    def close(self) -> None:
        if self.move_id:
            self.finish()


def settings_of(st: Status) -> tuple[object, ...]:
    return tuple(getattr(st, name) for name in SETTINGS)


# ---- the tests ---------------------------------------------------------------------------------
def test_each_malformed_value_in_each_field_is_rejected_during_a_fast_movej() -> None:
    """The whole table, deterministically: every field x every malformed value."""
    all_cases = [(case, b) for case in FIELDS for b in bad_values(case.spec)]
    with sim_cell() as cell:
        mover = MovingCell(cell)
        mover.start()
        for i in range(0, len(all_cases), 40):
            mover.send_malformed(all_cases[i:i + 40])
        mover.close()
    print(f"{mover.sent} malformed commands, {mover.during} during a MoveJ, {mover.legs} legs")
    assert mover.sent == len(all_cases) > 1500
    assert mover.legs >= 3
    # Most landed while the MoveJ was under way (the rest just after a leg ended).
    assert mover.during >= 0.5 * mover.sent, (mover.during, mover.sent)


def _case_and_value(case: FieldCase) -> st.SearchStrategy[tuple[FieldCase, Bad]]:
    values = bad_values(case.spec)
    inner = case.spec.inner if isinstance(case.spec, c.Optional) else case.spec
    strategies: list[st.SearchStrategy[Bad]] = [st.sampled_from(values)]
    if isinstance(inner, c.Real):
        lo, hi = inner.lo, inner.hi
        below = st.floats(max_value=lo, exclude_max=not inner.lo_open, allow_nan=False)
        above = st.floats(min_value=hi, exclude_min=True, allow_nan=False)
        strategies.append(st.one_of(below, above).map(lambda x: const(x)))
    elif isinstance(inner, c.Integer):
        out = st.one_of(st.integers(max_value=inner.lo - 1), st.integers(min_value=inner.hi + 1))
        strategies.append(out.map(lambda n: const(n)))
    elif isinstance(inner, c.Name | c.FilePath):
        longer = st.text(min_size=inner.max_len + 1, max_size=inner.max_len + 50)
        strategies.append(longer.map(lambda t: Bad(f"text of {len(t)}", lambda: t)))
    return st.tuples(st.just(case), st.one_of(strategies))


MALFORMED = st.sampled_from(FIELDS).flatmap(_case_and_value)


def test_random_malformed_commands_interleaved_with_a_fast_movej() -> None:
    """Hypothesis: random batches of malformed commands while MoveJs run."""
    with sim_cell() as cell:
        mover = MovingCell(cell)
        mover.start()

        @settings(settings.get_profile("er50-commands-fuzz"))
        @given(st.lists(MALFORMED, min_size=1, max_size=12))
        def batch(cases: list[tuple[FieldCase, Bad]]) -> None:
            mover.send_malformed(cases)

        batch()
        mover.close()
    print(f"{mover.sent} malformed commands, {mover.during} during a MoveJ, {mover.legs} legs")
    assert mover.sent >= 60 and mover.legs >= 2
    assert mover.during >= 0.5 * mover.sent, (mover.during, mover.sent)
