"""cell.toml: the defaults, every validation message (file, key and value named), the save
that keeps the previous file, mastering's offsets and refusals, and the composition root
that turns a cell folder into an EtherCAT cell (or says why not)."""

from __future__ import annotations

import pickle
import subprocess
import sys
from dataclasses import replace
from pathlib import Path

import pytest

from er50hmi.app import CellChoice, cell_defaults, plan_cell
from er50hmi.cellconfig import (
    CELL_FILE,
    CellConfigError,
    default_config,
    load_cell_config,
    offsets_at_zero,
    parse_cell_config,
    render_cell_config,
    save_offsets,
)
from er50hmi.kinematics import load_robot
from er50hmi.mastering import MasteringError, master_cell, mastering_refusal
from er50hmi.motion.cell import Cell, ControllerLost
from er50hmi.motion.status import Status

ROBOT = load_robot()
GEAR = ROBOT.model.gear_ratio
CPR = ROBOT.model.encoder_counts_per_rev


def _default_text(ifname: str = "eth1") -> str:
    return render_cell_config(default_config(GEAR, CPR, ifname=ifname))


def _problems(text: str) -> str:
    with pytest.raises(CellConfigError) as info:
        parse_cell_config(text.encode(), "cell.toml", GEAR, CPR)
    return str(info.value)


# ---- reading ------------------------------------------------------------------------------
def test_the_written_defaults_read_back_equal() -> None:
    cfg = default_config(GEAR, CPR, ifname="eth1")
    back = parse_cell_config(_default_text().encode(), "cell.toml", GEAR, CPR)
    assert back == replace(cfg, source="cell.toml")
    assert pickle.loads(pickle.dumps(back)) == back       # handed to the motion process
    assert [a.counts_per_rev for a in back.axes] == list(CPR)
    assert [a.gear_ratio for a in back.axes] == list(GEAR)
    assert back.io.safety_inputs() == {"estop_chain": 1}
    assert back.io.inputs[0] == "E-stop chain" and back.io.outputs[15] == "DO16"


def test_every_safety_input_reads_back() -> None:
    text = _default_text().replace("estop_chain = 1", "estop_chain = 1\nenabling_device = 2\n"
                                   "enabling_panic = 3\nmode_key = 4")
    io = parse_cell_config(text.encode(), "cell.toml", GEAR, CPR).io
    assert io.safety_inputs() == {"estop_chain": 1, "enabling_device": (2,),
                                  "enabling_panic": 3, "mode_key": 4}
    two = text.replace("enabling_device = 2", "enabling_device = [2, 6]")
    io2 = parse_cell_config(two.encode(), "cell.toml", GEAR, CPR).io
    assert io2.enabling_device == (2, 6)
    again = parse_cell_config(render_cell_config(replace(default_config(GEAR, CPR), io=io2))
                              .encode(), "cell.toml", GEAR, CPR)
    assert again.io == io2


def test_a_short_file_takes_the_defaults() -> None:
    cfg = parse_cell_config(b'ifname = "eth2"\n', "cell.toml", GEAR, CPR)
    assert cfg.ifname == "eth2" and cfg.bus == "soem" and cfg.cycle_s == 0.002
    assert cfg.lost_frame_window_s == 0.020 and len(cfg.slaves) == 7 and cfg.io.slave == 7


@pytest.mark.parametrize(("old", "new", "message"), [
    ('product_code = 0x0000A802', 'product_code = "x"',
     "cell.toml: slaves[1].product_code = 'x': expected an integer"),
    ('vendor_id = 0x00E50E50', 'vendor_id = -1',
     "cell.toml: slaves[1].vendor_id = -1: expected 0..4294967295"),
    ('revision = 0x00010000', 'revision = 1.5',
     "cell.toml: slaves[1].revision = 1.5: expected an integer"),
    ('kind = "drive"', 'kind = "servo"',
     "cell.toml: slaves[1].kind = 'servo': expected one of drive, io"),
    ('name = "A2"', 'name = "A1"',
     "cell.toml: slaves[2].name = 'A1': expected a name no other slave has"),
    ('dc = true', 'dc = "yes"', "cell.toml: slaves[1].dc = 'yes': expected true or false"),
    ('bus = "soem"', 'bus = "profibus"',
     "cell.toml: bus = 'profibus': expected one of sim, soem"),
    ('ifname = "eth1"', 'ifname = "eth 1"', "cell.toml: ifname = 'eth 1': expected a network "
                                            "interface name"),
    ('cycle_ms = 2', 'cycle_ms = 50', "cell.toml: cycle_ms = 50: expected 0.5..20 ms"),
    ('lost_frame_window_ms = 20', 'lost_frame_window_ms = 1',
     "cell.toml: lost_frame_window_ms = 1.0: expected at least one cycle (2 ms)"),
    ('format = 1', 'format = 2', "cell.toml: format = 2: expected 1"),
    ('direction = 1', 'direction = 2', "cell.toml: axes[1].direction = 2: expected 1 or -1"),
    ('gear_ratio = 147.0', 'gear_ratio = 0.5',
     "cell.toml: axes[1].gear_ratio = 0.5: expected 1..10000"),
    ('counts_per_rev = 1048576', 'counts_per_rev = 0',
     "cell.toml: axes[1].counts_per_rev = 0: expected 1..4294967295"),
    ('offset_counts = 0', 'offset_counts = 3000000000',
     "cell.toml: axes[1].offset_counts = 0xb2d05e00: expected -2147483648..2147483647"),
    ('joint = 2', 'joint = 3', "cell.toml: axes[2].joint = 3: expected 2: list the axes in "
                               "joint order"),
    ('slave = 2\n', 'slave = 1\n', "cell.toml: axes[2].slave = 1: expected a drive of its "
                                   "own: axes[1] uses it"),
    ('slave = 3\n', 'slave = 7\n', "cell.toml: axes[3].slave = 7: expected a drive: "
                                   "slaves[7] is 'io'"),
    ('slave = 4\n', 'slave = 9\n', "cell.toml: axes[4].slave = 9: expected 1..7"),
    ('[io]\nslave = 7', '[io]\nslave = 1', "cell.toml: io.slave = 1: expected an I/O slave: "
                                           "slaves[1] is 'drive'"),
    ('estop_chain = 1', 'estop_chain = 1\nenabling_device = [3, 1]',
     "cell.toml: io.safety.enabling_device[2] = 1: expected an input of its own "
     "(io.safety.estop_chain uses it)"),
    ('estop_chain = 1', 'estop_chain = 1\nenabling_device = [2, 3, 4]',
     "cell.toml: io.safety.enabling_device = [2, 3, 4]: expected one input, or a list of "
     "the two"),
    ('estop_chain = 1', 'estop_chain = 1\nenabling_panic = 3',
     "cell.toml: io.safety.enabling_panic: needs io.safety.enabling_device"),
    ('estop_chain = 1', 'mode_key = 0', "cell.toml: io.safety.mode_key = 0: expected 1..16"),
    ('estop_chain = 1', 'estop_chain = 17',
     "cell.toml: io.safety.estop_chain = 17: expected 1..16"),
    ('"DI16"]', '"DI16", "DI17"]', "cell.toml: io.inputs = "),
    ('"DO2",', '"DO1",', "cell.toml: io.outputs[2] = 'DO1': expected a name of its own"),
    ('format = 1', 'format = 1\ncolour = "red"',
     "cell.toml: colour: unknown key (known: format, bus"),
    ('dc = false', 'dc = false\nspeed = 3', "cell.toml: slaves[7].speed: unknown key"),
])
def test_every_bad_value_is_named_with_file_key_and_value(old: str, new: str,
                                                          message: str) -> None:
    text = _default_text()
    assert old in text
    assert message in _problems(text.replace(old, new, 1))


def test_a_bad_entry_gives_one_message_not_a_cascade() -> None:
    text = _default_text().replace("product_code = 0x0000A802", 'product_code = "x"', 1)
    problems = _problems(text)
    assert problems.count("cell.toml:") == 1


def test_missing_identity_and_broken_toml_are_named() -> None:
    text = _default_text().replace("vendor_id = 0x00E50E50\n", "", 1)
    assert "cell.toml: slaves[1].vendor_id: missing" in _problems(text)
    assert "cell.toml: not valid TOML" in _problems("ifname = \n")
    assert "cell.toml: axes = '5 tables': expected 6 [[axes]] tables" in _problems(
        "\n".join(["[[axes]]"] * 5))
    with pytest.raises(CellConfigError, match="not UTF-8"):
        parse_cell_config(b"\xff\xfe", "cell.toml", GEAR, CPR)


def test_load_names_the_full_path(tmp_path: Path) -> None:
    assert load_cell_config(tmp_path, GEAR, CPR) is None
    (tmp_path / CELL_FILE).write_text("cycle_ms = true\n")
    with pytest.raises(CellConfigError, match=rf"{tmp_path}/cell\.toml: cycle_ms = True: "
                                              "expected a number"):
        load_cell_config(tmp_path, GEAR, CPR)


# ---- writing and mastering --------------------------------------------------------------
def test_saving_offsets_keeps_the_previous_file_as_backup(tmp_path: Path) -> None:
    (tmp_path / CELL_FILE).write_text(_default_text())
    before = (tmp_path / CELL_FILE).read_bytes()
    cfg = load_cell_config(tmp_path, GEAR, CPR)
    assert cfg is not None
    saved = save_offsets(tmp_path, cfg, [10, -20, 30, 40, 2**31 - 1, -(2**31)])
    assert saved.old == (0,) * 6 and saved.new == (10, -20, 30, 40, 2**31 - 1, -(2**31))
    assert (tmp_path / "cell.toml.bak").read_bytes() == before
    again = load_cell_config(tmp_path, GEAR, CPR)
    assert again is not None and again.offsets == saved.new
    assert again.ifname == "eth1" and again.slaves == cfg.slaves
    assert [p.name for p in tmp_path.iterdir() if p.name.endswith(".tmp")] == []


def test_offsets_make_the_present_axis_angles_zero() -> None:
    cfg = default_config(GEAR, CPR)
    axes = list(cfg.axes)
    axes[1] = replace(axes[1], direction=-1, offset_counts=500)
    cfg = replace(cfg, axes=tuple(axes))
    offs = offsets_at_zero(cfg, [1.0, 1.0, 0.0, 0.0, 0.0, -2.0])
    k = [a.counts_per_deg for a in cfg.axes]
    assert offs[0] == round(k[0]) and offs[1] == 500 - round(k[1])
    assert offs[2] == 0 and offs[5] == -round(2 * k[5])


def _status(**kw: object) -> Status:
    return Status(seq=5, **kw)   # type: ignore[arg-type]


def test_mastering_is_refused_while_the_robot_moves() -> None:
    assert mastering_refusal(_status(powered=False)) == ""
    assert mastering_refusal(_status(powered=True)) == ""
    why = mastering_refusal(_status(powered=True, act_joint_vel_deg_s=(0, 0, 3.0, 0, 0, 0)))
    assert "not at standstill (J3 moves at 3.00 deg/s)" in why
    assert "moving (MoveJ)" in mastering_refusal(_status(powered=True, active_command="MoveJ"))
    assert "lost" in mastering_refusal(_status(controller_lost=True))
    assert "no feedback" in mastering_refusal(Status())


def test_master_cell_records_where_the_joints_stand(tmp_path: Path) -> None:
    cfg = default_config(GEAR, CPR, ifname="eth1")
    q = (1.5, -2.0, 3.0, 10.0, -5.0, 7.0)
    saved = master_cell(_status(powered=False, joints_deg=q), ROBOT, cfg, tmp_path)
    assert saved.backup is None
    m = ROBOT.axes_from_joints(q)          # through the wrist coupling
    assert saved.new == tuple(round(m[i] * a.counts_per_deg) for i, a in enumerate(cfg.axes))
    with pytest.raises(MasteringError, match="refused: the robot is not at standstill"):
        master_cell(_status(powered=True, act_joint_vel_deg_s=(1, 0, 0, 0, 0, 0)), ROBOT,
                    cfg, tmp_path)


# ---- the composition root ------------------------------------------------------------------
def test_plan_for_soem_reads_cell_toml_and_the_command_line_interface_wins(
        tmp_path: Path) -> None:
    (tmp_path / CELL_FILE).write_text(_default_text("eth9").replace("cycle_ms = 2",
                                                                    "cycle_ms = 4"))
    assert cell_defaults(str(tmp_path)).period_s == 0.004
    assert cell_defaults(str(tmp_path)).bus == "soem"
    plan = plan_cell(CellChoice(cell_dir=str(tmp_path), bus="soem", period_s=0.004))
    assert plan.bus_config is not None and plan.bus_config.ifname == "eth9"
    plan = plan_cell(CellChoice(cell_dir=str(tmp_path), bus="soem", ifname="eth3"))
    assert plan.bus_config is not None and plan.bus_config.ifname == "eth3"
    assert plan.bus_config.cycle_s == 0.002          # the worker's period


def test_plan_for_soem_names_a_bad_file_and_a_missing_interface(tmp_path: Path) -> None:
    with pytest.raises(ValueError, match=r"no network interface.*--ifname"):
        plan_cell(CellChoice(cell_dir=str(tmp_path), bus="soem"))
    plan = plan_cell(CellChoice(cell_dir=str(tmp_path), bus="soem", ifname="eth1"))
    assert any("using the default cell configuration" in p and "assumptions" in p
               for p in plan.problems)
    (tmp_path / CELL_FILE).write_text("[[slaves]]\nname = 1\n")
    with pytest.raises(CellConfigError, match=r"cell\.toml: slaves\[1\]\.name = 1: expected a "
                                              "string"):
        plan_cell(CellChoice(cell_dir=str(tmp_path), bus="soem", ifname="eth1"))


def test_cell_refuses_soem_with_simulated_time_or_without_an_interface() -> None:
    with pytest.raises(ValueError, match="real time"):
        Cell(transport="thread", sim_time=True, bus="soem", ifname="eth1")
    with pytest.raises(ValueError, match="needs the network interface"):
        Cell(bus="soem")
    with pytest.raises(ValueError, match="unknown bus 'can'"):
        Cell(bus="can")


def test_a_bus_that_cannot_start_says_why_through_the_motion_process() -> None:
    cell = Cell(transport="process", bus="soem", ifname="er50snothere", realtime=False)
    with pytest.raises(ControllerLost, match=r"the motion process did not start: .*("
                                             r"'er50snothere' does not exist|CAP_NET_RAW)"):
        cell.start()


def _cli(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "er50hmi", *args], capture_output=True,
                          text=True, timeout=60)


def test_cli_run_over_soem_refuses_fast_and_names_bad_cell_toml(tmp_path: Path) -> None:
    r = _cli("run", "programs/paper_experiment.txt", "--bus", "soem", "--ifname", "eth1",
             "--fast")
    assert r.returncode == 2 and "--fast runs on simulated time" in r.stderr
    (tmp_path / CELL_FILE).write_text("lost_frame_window_ms = 0\n")
    r = _cli("run", "programs/paper_experiment.txt", "--bus", "soem", "--ifname", "eth1",
             "--cell-dir", str(tmp_path))
    assert r.returncode == 1
    assert "cell.toml: lost_frame_window_ms = 0: expected 1..1000 ms" in r.stderr
    assert "nothing was moved" in r.stderr


def test_cli_master_without_a_terminal_asks_for_yes(tmp_path: Path) -> None:
    r = _cli("master", "--ifname", "eth1", "--cell-dir", str(tmp_path))
    assert r.returncode == 1 and "--yes" in r.stderr
    r = _cli("master", "--ifname", "er50snothere", "--yes", "--cell-dir", str(tmp_path))
    assert r.returncode == 1 and "nothing was saved" in r.stderr
    assert "'er50snothere' does not exist" in r.stderr or "CAP_NET_RAW" in r.stderr
    assert not (tmp_path / CELL_FILE).exists()


def test_the_default_identities_and_wiring_are_the_virtual_cells() -> None:
    from er50hmi.vcell import identity as vid

    cfg = default_config(GEAR, CPR)
    for s in cfg.slaves[:6]:
        assert (s.vendor_id, s.product_code, s.revision) == vid.DRIVE_IDENTITY[:3]
    dio = cfg.slaves[6]
    assert (dio.vendor_id, dio.product_code, dio.revision) == vid.DIO_IDENTITY[:3]
    assert cfg.io.estop_chain == vid.DI_ESTOP_CHAIN + 1          # cell.toml counts from 1
    assert cfg.io.inputs[vid.DI_ENABLE_MIDDLE] == "enabling device"
    assert cfg.io.inputs[vid.DI_ENABLE_PANIC] == "enabling panic"


def test_the_cli_offers_the_composition_roots_buses(tmp_path: Path) -> None:
    from er50hmi import app, cli

    parser = cli._parser()
    bus = next(a for a in parser._actions if a.dest == "bus")
    assert tuple(bus.choices) == app.BUSES == ("sim", "soem")
    # The HMI on EtherCAT without an interface: said before any window opens.
    r = _cli("--bus", "soem", "--cell-dir", str(tmp_path))
    assert r.returncode == 1 and "no network interface for the EtherCAT bus" in r.stderr


def test_cli_cell_init_writes_the_defaults_once_and_show_checks(tmp_path: Path) -> None:
    r = _cli("cell", "init", "--ifname", "eth4", "--cell-dir", str(tmp_path))
    assert r.returncode == 0 and "wrote" in r.stdout
    cfg = load_cell_config(tmp_path, GEAR, CPR)
    assert cfg is not None and cfg.ifname == "eth4"
    r = _cli("cell", "init", "--cell-dir", str(tmp_path))
    assert r.returncode == 1 and "exists; nothing was written" in r.stderr
    r = _cli("cell", "show", "--cell-dir", str(tmp_path))
    assert r.returncode == 0 and 'ifname = "eth4"' in r.stdout
    (tmp_path / CELL_FILE).write_text("cycle_ms = 0\n")
    r = _cli("cell", "show", "--cell-dir", str(tmp_path))
    assert r.returncode == 1 and "cell.toml: cycle_ms = 0: expected 0.5..20 ms" in r.stderr
