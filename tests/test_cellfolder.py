"""The cell folder on disk: frames saved and read back, a cut-short or garbage file reported
with its path and the last good copy used, names, poses and counts checked, and a Cell built
from the folder starting with its frames."""

from __future__ import annotations

import threading
import time
from pathlib import Path

import pytest

from er50hmi.cellfolder import (
    END_MARKER,
    CellFolder,
    CellFolderError,
    FrameTable,
    cell_frames,
)
from er50hmi.kinematics import Robot, load_robot
from er50hmi.motion import commands as mc
from er50hmi.motion.cell import Cell
from er50hmi.motion.frameset import MAX_TOOLS, MAX_USER_FRAMES
from er50hmi.motion.status import ReplyKind, Status
from er50hmi.paths import CELL_DIR_ENV, default_cell_dir

GRIP = (0.0, 0.0, 180.0, 0.0, 0.0, 0.0)
TABLE = (800.0, -100.0, 500.0, 0.0, 0.0, 90.0)


@pytest.fixture(scope="module")
def robot() -> Robot:
    return load_robot()


def _filled(folder: CellFolder, robot: Robot) -> FrameTable:
    folder.define_frame(robot, "tool", "grip", GRIP)
    folder.define_frame(robot, "user", "table", TABLE)
    return folder.select(robot, tool="grip", frame="table").table


def _status_with_frames(cell: Cell) -> Status:
    deadline = time.monotonic() + 5.0
    st = cell.status()
    while not st.frame_poses and time.monotonic() < deadline:
        time.sleep(0.01)
        st = cell.status()
    return st


def test_saved_frames_read_back_the_same(tmp_path: Path, robot: Robot) -> None:
    folder = CellFolder(tmp_path / "cell")
    table = _filled(folder, robot)
    # Names with quotes, backslashes and non-ASCII survive the file.
    odd = 'Greifer "B" \\ ä'
    table = folder.define_frame(robot, "tool", odd, (1.5, -2.25, 1e-5, 10.0, -20.0, 359.0)).table
    loaded = CellFolder(tmp_path / "cell").load_frames(robot)
    assert loaded.problems == ()
    assert loaded.source == folder.frames_path
    assert loaded.table == table
    assert loaded.table.get("tool", odd).pose == (1.5, -2.25, 1e-5, 10.0, -20.0, 359.0)
    assert loaded.tools == {"grip": GRIP, odd: (1.5, -2.25, 1e-5, 10.0, -20.0, 359.0)}
    kwargs = loaded.cell_kwargs()
    assert kwargs["tool"] == "grip" and kwargs["frame"] == "table"
    assert ("user", "table", TABLE) in kwargs["frames"]
    text = folder.frames_path.read_text(encoding="utf-8")
    assert text.rstrip().endswith(END_MARKER)
    # The previous good version is kept beside it; no temp or lock file is left.
    assert sorted(p.name for p in folder.path.iterdir()) == ["frames.toml", "frames.toml.bak"]


def test_reading_never_creates_the_folder(tmp_path: Path, robot: Robot,
                                          monkeypatch: pytest.MonkeyPatch) -> None:
    missing = tmp_path / "nowhere" / "cell"
    loaded = CellFolder(missing).load_frames(robot)
    assert loaded.table.empty and loaded.problems == () and loaded.source is None
    assert not (tmp_path / "nowhere").exists()
    monkeypatch.setenv(CELL_DIR_ENV, str(tmp_path / "env-cell"))
    assert CellFolder().path == tmp_path / "env-cell" == default_cell_dir()
    assert cell_frames(None, robot).table.empty
    assert not (tmp_path / "env-cell").exists()
    monkeypatch.delenv(CELL_DIR_ENV)
    assert default_cell_dir().parts[-3:] == ("er50hmi", "cells", "default")


def test_a_named_folder_needs_its_parent(tmp_path: Path, robot: Robot) -> None:
    with pytest.raises(CellFolderError, match="does not exist"):
        CellFolder(tmp_path / "typo" / "cell").define_frame(robot, "tool", "grip", GRIP)
    assert not (tmp_path / "typo").exists()


def test_a_half_written_file_is_reported_and_the_last_good_copy_used(
        tmp_path: Path, robot: Robot) -> None:
    folder = CellFolder(tmp_path / "cell")
    folder.define_frame(robot, "tool", "grip", GRIP)
    good = folder.define_frame(robot, "user", "table", TABLE).table
    folder.define_frame(robot, "tool", "drill", (0.0, 10.0, 250.0, 0.0, 0.0, 0.0))
    data = folder.frames_path.read_bytes()
    for cut in (len(data) - 3, len(data) // 2, data.index(b"[[user]]")):
        folder.frames_path.write_bytes(data[:cut])
        loaded = folder.load_frames(robot)
        assert loaded.source == folder.backup_path
        assert loaded.table == good   # the version before the last save
        assert str(folder.frames_path) in loaded.problems[0]
        assert loaded.problems[-1] == f"using the last good copy {folder.backup_path}"


def test_garbage_without_a_backup_starts_with_the_robot_tool_only(
        tmp_path: Path, robot: Robot) -> None:
    folder = CellFolder(tmp_path / "cell")
    folder.path.mkdir()
    folder.frames_path.write_bytes(b"\x00\xff garbage [[[\n")
    loaded = folder.load_frames(robot)
    assert loaded.table.empty and loaded.source is None
    assert loaded.problems[0].startswith(f"{folder.frames_path}: not UTF-8 text")
    assert "no last good copy" in loaded.problems[-1]
    assert "robot file's tool 'flange' only" in loaded.problems[-1]
    with Cell(transport="thread", sim_time=True, **loaded.cell_kwargs()) as cell:
        st = _status_with_frames(cell)
    assert st.tool == "flange" and st.frame == "base"
    assert [(k, n) for k, n, _ in st.frame_poses] == [("tool", "flange")]


def test_a_bad_value_is_named_with_its_key(tmp_path: Path, robot: Robot) -> None:
    folder = CellFolder(tmp_path / "cell")
    _filled(folder, robot)
    text = folder.frames_path.read_text(encoding="utf-8")
    cases = {
        "pose = [0.0, 0.0, 180.0,": ("pose = [0.0, 0.0, 2e5,",
                                     "tool[1].pose ('grip'): z = 200000 mm is outside ±100000"),
        'name = "grip"': ('name = "base"', "tool[1].name: name 'base' is reserved"),
        'active_frame = "table"': ('active_frame = "bench"',
                                   "active_frame = 'bench' is not base, tool or a defined"),
        "format = 1": ("format = 7", "format = 7: written by a newer er50hmi"),
    }
    for old, (new, expected) in cases.items():
        folder.frames_path.write_text(text.replace(old, new, 1), encoding="utf-8")
        loaded = folder.load_frames(robot)
        assert f"{folder.frames_path}: {expected}" in loaded.problems[0], loaded.problems
        # The .bak is the version before the last save (the select): same frames.
        assert loaded.source == folder.backup_path
        assert loaded.table.tool_table() == {"grip": GRIP} and loaded.table.active_tool == ""
    # An unknown key is said, and the file still used.
    folder.frames_path.write_text(text.replace("format = 1", "format = 1\ncolour = 3"),
                                  encoding="utf-8")
    loaded = folder.load_frames(robot)
    assert loaded.source == folder.frames_path
    assert loaded.problems == (f"{folder.frames_path}: unknown key 'colour' ignored",)


def test_saving_over_a_corrupt_file_keeps_it_and_the_backup(tmp_path: Path,
                                                             robot: Robot) -> None:
    folder = CellFolder(tmp_path / "cell")
    folder.define_frame(robot, "tool", "grip", GRIP)
    folder.define_frame(robot, "tool", "drill", GRIP)
    backup = folder.backup_path.read_bytes()
    folder.frames_path.write_text("hand edit [[ oops", encoding="utf-8")
    res = folder.define_frame(robot, "user", "table", TABLE)
    assert f"the invalid {folder.frames_path} was kept as {folder.corrupt_path}" in res.notes
    assert folder.corrupt_path.read_text(encoding="utf-8") == "hand edit [[ oops"
    assert folder.backup_path.read_bytes() == backup   # the last good copy is not replaced
    # The change was made on the last good copy: grip, without drill, plus table.
    table = folder.load_frames(robot).table
    assert [e.name for e in table.tools] == ["grip"] and table.get("user", "table")


@pytest.mark.parametrize("name", ["", "base", "tool", " lead", "trail ", "tab\tname",
                                  "x" * 65, "flange"])
def test_names_outside_the_rules_are_refused(tmp_path: Path, robot: Robot, name: str) -> None:
    folder = CellFolder(tmp_path / "cell")
    with pytest.raises(CellFolderError) as exc:
        folder.define_frame(robot, "tool", name, GRIP)
    assert repr(name) in str(exc.value) or "robot file's tool" in str(exc.value)
    assert not folder.path.exists()   # nothing was saved


@pytest.mark.parametrize(("pose", "why"), [
    ((0, 0, 100_001, 0, 0, 0), "z = 100001 mm is outside ±100000 mm"),
    ((0, 0, 0, 0, -10_001, 0), "b = -10001 deg is outside ±10000 deg"),
    ((0, float("nan"), 0, 0, 0, 0), "y = nan is not a finite number"),
    ((0, 0, 0, 0, 0), "6 numbers"),
])
def test_poses_outside_the_bounds_are_refused(tmp_path: Path, robot: Robot,
                                              pose: tuple[float, ...], why: str) -> None:
    with pytest.raises(CellFolderError, match=why):
        CellFolder(tmp_path).define_frame(robot, "user", "table", pose)
    assert not (tmp_path / "frames.toml").exists()


def test_counts_are_bounded_like_the_worker(tmp_path: Path, robot: Robot) -> None:
    folder = CellFolder(tmp_path / "cell")

    def many(table: FrameTable) -> FrameTable:
        for i in range(MAX_TOOLS - 1):
            table = table.with_frame("tool", f"T{i}", GRIP)
        for i in range(MAX_USER_FRAMES):
            table = table.with_frame("user", f"U{i}", TABLE)
        return table

    folder.update_frames(robot, many)
    with pytest.raises(CellFolderError, match="at most 32 tools including the robot file's"):
        folder.define_frame(robot, "tool", "one more", GRIP)
    with pytest.raises(CellFolderError, match="at most 32 user frames"):
        folder.define_frame(robot, "user", "one more", TABLE)
    folder.define_frame(robot, "tool", "T0", TABLE)   # replacing needs no room
    # The largest table starts a cell.
    loaded = folder.load_frames(robot)
    assert loaded.problems == ()
    with Cell(transport="thread", sim_time=True, **loaded.cell_kwargs()) as cell:
        st = _status_with_frames(cell)
    assert len(st.tools) == MAX_TOOLS and len(st.frame_poses) == MAX_TOOLS + MAX_USER_FRAMES
    # A hand-written 33rd tool makes the file invalid (the .bak is used).
    text = folder.frames_path.read_text(encoding="utf-8")
    folder.frames_path.write_text(text.replace(
        "[[user]]", '[[tool]]\nname = "T99"\npose = [0, 0, 1, 0, 0, 0]\n\n[[user]]', 1),
        encoding="utf-8")
    loaded = folder.load_frames(robot)
    assert loaded.source == folder.backup_path
    assert "32 tool entries: at most 32 tools including the robot file's" in loaded.problems[0]


def test_a_frame_survives_a_restart(tmp_path: Path, robot: Robot) -> None:
    folder = CellFolder(tmp_path / "cell")
    _filled(folder, robot)
    loaded = cell_frames(tmp_path / "cell", robot)   # a new process would do just this
    with Cell(transport="thread", sim_time=True, **loaded.cell_kwargs()) as cell:
        st = _status_with_frames(cell)
        assert ("tool", "grip", GRIP) in st.frame_poses
        assert ("user", "table", TABLE) in st.frame_poses
        assert st.tool == "grip" and st.frame == "table"
        # What the worker defines is what the folder says: a selection reads back too.
        assert cell.call(mc.SelectTool(name="flange"), 5.0).kind is ReplyKind.DONE


def test_deleting_the_active_frames_falls_back(tmp_path: Path, robot: Robot) -> None:
    folder = CellFolder(tmp_path / "cell")
    _filled(folder, robot)
    table = folder.delete_frame(robot, "tool", "grip").table
    assert table.active_tool == "" and table.active_frame == "table"
    table = folder.delete_frame(robot, "user", "table").table
    assert table.active_frame == "" and table.empty
    with pytest.raises(CellFolderError, match="robot file's tool and cannot be deleted"):
        folder.delete_frame(robot, "tool", "flange")
    with pytest.raises(CellFolderError, match="no user frame 'table'"):
        folder.delete_frame(robot, "user", "table")


def test_concurrent_saves_lose_nothing(tmp_path: Path, robot: Robot) -> None:
    folder = CellFolder(tmp_path / "cell")
    folder.path.mkdir()
    errors: list[BaseException] = []

    def define(i: int) -> None:
        try:
            CellFolder(folder.path).define_frame(robot, "tool", f"T{i}", GRIP)
        except BaseException as exc:  # reported below
            errors.append(exc)

    threads = [threading.Thread(target=define, args=(i,)) for i in range(8)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert not errors
    names = {e.name for e in folder.load_frames(robot).table.tools}
    assert names == {f"T{i}" for i in range(8)}
    assert sorted(p.name for p in folder.path.iterdir()) == ["frames.toml", "frames.toml.bak"]
