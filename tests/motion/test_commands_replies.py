"""Malformed and senseless commands sent to a running worker (issue 7 §1): the
exact reply, and nothing else happens (no crash, no error stop, the motion in
progress undisturbed).

Every cell is a real worker on the simulated cell, on simulated time."""

from __future__ import annotations

import dataclasses
import time
from pathlib import Path

from er50hmi.motion import commands as c
from er50hmi.motion.cell import Cell
from er50hmi.motion.status import GroupState, Reply, ReplyKind, Severity, Status

from .helpers import done, expect, power_on, sim_cell, wait_status

ZERO6 = (0.0,) * 6
# Far apart in every joint: a full-speed MoveJ between them lasts about 2.4 s of robot time.
FAR_A = (-160.0, -100.0, -50.0, -300.0, -100.0, -300.0)
FAR_B = (160.0, 50.0, 200.0, 300.0, 100.0, 300.0)
# What a malformed command must never change.
SETTINGS = ("mode", "speed_mode", "override_percent", "frame", "tool", "frames", "tools",
            "recording", "compensation", "powered")


def settings_of(st: Status) -> tuple[object, ...]:
    return tuple(getattr(st, name) for name in SETTINGS)


def send_together(cell: Cell, *cmds: c.Command) -> None:
    """Queue commands so that the worker takes them in one cycle, as two clients
    (or a fast script) can make happen (thread transport)."""
    q = cell.worker.port.commands
    with q.mutex:
        q.queue.extend(cmds)
        q.unfinished_tasks += len(cmds)
        q.not_empty.notify()


def at(st: Status, target: tuple[float, ...], tol_deg: float = 0.01) -> bool:
    return max(abs(a - b) for a, b in zip(st.joints_deg, target, strict=True)) < tol_deg


def assert_healthy(cell: Cell) -> Status:
    st = cell.status()
    assert cell.worker.is_alive(), cell.worker.crashed
    assert st.error == "" and st.group_state is not GroupState.ERROR_STOP, st.error
    return st


ISSUE_EXAMPLES = [
    (c.MoveJ(config=5), "MoveJ.config: must be (front|rear, up|down, noflip|flip), got 5"),
    (c.MoveJ(tag="x"), "MoveJ.tag: must be an integer in -2147483647..2147483647, got 'x'"),
    (c.SetMode(mode=None), "SetMode.mode: must be an OperatingMode (MANUAL or AUTOMATIC), "
                           "got None"),
    (c.DefineFrame(name=5, kind="user", pose=ZERO6),
     "DefineFrame.name: must be a name of 1 to 64 printable characters without spaces at "
     "either end, got 5"),
    (c.DefineFrame(name="fixture", kind="x", pose=ZERO6),
     "DefineFrame.kind: must be 'tool' or 'user', got 'x'"),
    (c.SelectFrame(name=["x"]), "SelectFrame.name: must be a name of 1 to 64 printable "
                                "characters without spaces at either end, got ['x']"),
    (c.SelectTool(name=["x"]), "SelectTool.name: must be a name of 1 to 64 printable "
                               "characters without spaces at either end, got ['x']"),
    (c.StartRecording(path=None), "StartRecording.path: must be a file path (a str or "
                                  "pathlib path of 1 to 4096 characters, no NUL), got None"),
    (c.SetSpeedMode(mode="High"), "SetSpeedMode.mode: must be a SpeedMode (SLOW, MIDDLE or "
                                  "HIGH), got 'High'"),
    (c.Power(on="off"), "Power.on: must be True or False, got 'off'"),
]


def test_the_malformed_commands_of_the_issue_get_their_exact_reply() -> None:
    with sim_cell() as cell:
        power_on(cell)
        before = cell.status()
        for cmd, reason in ISSUE_EXAMPLES:
            assert cell.call(cmd, 10.0) == Reply(cmd.id, ReplyKind.REJECTED, reason,
                                                 cmd.type_name)
            st = assert_healthy(cell)
            assert settings_of(st) == settings_of(before), cmd
            assert st.cmd_joints_deg == before.cmd_joints_deg
        # "Power(on='off') switches the drives on": not any more, and nothing else does.
        assert cell.status().powered
        # SetSpeedMode("High") used to crash the next jog: the jog runs at the old mode.
        done(cell, c.SetMode(c.OperatingMode.MANUAL))
        cell.send(c.HoldToRun(duration_s=0.1))
        jog = cell.send(c.JogJoint(axis=1, direction=1))
        expect(cell.wait_accepted(jog), ReplyKind.ACCEPTED)
        done(cell, c.JogStop())
        expect(cell.wait(jog), ReplyKind.DONE)
        assert assert_healthy(cell).speed_mode is c.SpeedMode.SLOW


def test_power_on_during_a_fast_movej_is_refused_and_the_move_reaches_its_target() -> None:
    """It used to re-seat the setpoint on the lagging actual position: the
    joint-speed monitor stopped the robot."""
    with sim_cell() as cell:
        power_on(cell)
        target = FAR_A
        for _ in range(5):  # until the Power command lands while the move runs
            move = cell.send(c.MoveJ(joints_deg=target, speed_percent=100.0))
            wait_status(cell, lambda s, m=move: (s.active_id == m and 0.05 < s.progress < 0.5)
                        or any(r.final for r in cell.replies(m)), what="the MoveJ moving")
            power = c.Power(on=True)
            reply = cell.call(power, 10.0)
            during = cell.status().active_id == move
            assert reply == Reply(power.id, ReplyKind.REJECTED, "the drives are already on",
                                  "Power")
            expect(cell.wait(move, 30.0), ReplyKind.DONE)
            wait_status(cell, lambda s, t=target: at(s, t), what="the MoveJ target")
            assert_healthy(cell)
            if during:
                break
            target = FAR_B if target == FAR_A else FAR_A
        assert during, "the Power command never landed during the move"


def test_power_off_while_already_off_is_refused() -> None:
    with sim_cell() as cell:
        before = cell.status()
        off = c.Power(on=False)
        assert cell.call(off) == Reply(off.id, ReplyKind.REJECTED, "the drives are already off",
                                       "Power")
        assert settings_of(assert_healthy(cell)) == settings_of(before)


def test_power_off_while_the_robot_brakes_is_refused() -> None:
    """Switching off during the stop ramp would stop without a ramp."""
    with sim_cell() as cell:
        power_on(cell)
        move = cell.send(c.MoveJ(joints_deg=FAR_A, speed_percent=100.0))
        wait_status(cell, lambda s: s.active_id == move and s.progress > 0.2, what="moving")
        stop, off = c.Stop(), c.Power(on=False)
        send_together(cell, stop, off)
        assert cell.wait(off.id) == Reply(off.id, ReplyKind.REJECTED, "the robot is braking: "
                                       "switch the power off when it stands still", "Power")
        expect(cell.wait(stop.id), ReplyKind.DONE)
        expect(cell.wait(move), ReplyKind.FAILED, "aborted by MC_Stop")
        assert assert_healthy(cell).powered
        done(cell, c.ReleaseStop())
        done(cell, c.Power(on=False))


# ---- refusals only the worker can make (it needs more than the Status) --------------------
class Hostile:
    def _boom(self, *_a: object, **_k: object) -> object:
        raise RuntimeError("hostile")

    __eq__ = __hash__ = __repr__ = __int__ = __index__ = _boom  # type: ignore[assignment]


def test_a_command_with_a_malformed_id_is_reported_as_an_event() -> None:
    """A reply is addressed by id: to a malformed id it cannot be (an unhashable one
    ends the client's event thread today). The worker reports it as an event naming
    the field, and answers everything else as before."""
    bad_ids: list[object] = ["7", 1.5, None, True, 0, -3, 2**63, [1], Hostile()]
    cell = sim_cell()
    cell.start()
    try:
        for bad in bad_ids:
            cmd = c.Power(on=True)
            object.__setattr__(cmd, "id", bad)
            cell.send(cmd)
        deadline = time.monotonic() + 2.0
        events: list[str] = []
        while len(events) < len(bad_ids) and time.monotonic() < deadline:
            events += [e.message for e in cell.events()
                       if e.code == "bad_command" and e.severity is Severity.ERROR]
            time.sleep(0.01)
        assert len(events) == len(bad_ids), events
        assert all(m.startswith("Power.id: must be an integer") for m in events), events
        assert not cell.status().powered
        power_on(cell)  # the client still gets its replies
    finally:
        cell.close(timeout_s=2.0)


def test_power_off_in_the_same_cycle_as_power_on_wins() -> None:
    with sim_cell() as cell:
        on, off = c.Power(on=True), c.Power(on=False)
        send_together(cell, on, off)
        expect(cell.wait(on.id, 5.0), ReplyKind.FAILED, "cancelled", "Power(on=False)")
        expect(cell.wait(off.id, 5.0), ReplyKind.DONE)
        st = wait_status(cell, lambda s: all(d == "switch on disabled" for d in s.drive_states),
                         2.0, "the drives off")
        assert not st.powered and st.group_state is GroupState.DISABLED


def test_power_on_in_the_same_cycle_as_power_off_is_refused_as_switching_off() -> None:
    with sim_cell() as cell:
        power_on(cell)
        off, on = c.Power(on=False), c.Power(on=True)
        send_together(cell, off, on)
        assert cell.wait(on.id, 5.0) == Reply(on.id, ReplyKind.REJECTED, "the drives are "
                                           "switching off: wait for Power(on=False) to finish",
                                           "Power")
        expect(cell.wait(off.id, 5.0), ReplyKind.DONE)
        assert not cell.status().powered


def test_a_command_built_past_its_constructor_is_still_checked() -> None:
    """The fuzz test builds commands with object.__setattr__; so can a client."""
    with sim_cell() as cell:
        cmd = c.Dwell(seconds=1.0)
        object.__setattr__(cmd, "seconds", float("nan"))
        assert dataclasses.is_dataclass(cmd)
        assert cell.call(cmd) == Reply(cmd.id, ReplyKind.REJECTED, "Dwell.seconds: must be a "
                                       "finite number in 0..3600 s, got nan", "Dwell")
        assert_healthy(cell)


def test_set_compensation_to_what_it_already_is_is_refused() -> None:
    with sim_cell() as cell:
        same = c.SetCompensation(enabled=True)
        assert cell.call(same) == Reply(same.id, ReplyKind.REJECTED,
                                        "the coupling compensation is already on",
                                        "SetCompensation")
        assert cell.status().compensation


def test_a_pathlib_recording_path_is_reported_as_text(tmp_path: Path) -> None:
    with sim_cell() as cell:
        done(cell, c.StartRecording(tmp_path / "cycles.csv"))
        assert cell.status().recording == str(tmp_path / "cycles.csv")
        stop = c.StopRecording()
        assert cell.call(stop) == Reply(stop.id, ReplyKind.DONE, str(tmp_path / "cycles.csv"),
                                        "StopRecording")
