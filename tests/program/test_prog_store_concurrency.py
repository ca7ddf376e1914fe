"""ProgramStore across processes: no edit is lost, and killed saves leave nothing behind.

Real processes on real files: two savers released by one barrier save the
same opened version at the same instant; a saver killed with SIGKILL while
it writes a large file; the next start of a store cleans up after it.
"""

from __future__ import annotations

import multiprocessing
import os
import queue
import re
import signal
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import pytest

from er50hmi.program import ProgramFileError, ProgramStore

TRIALS = 40
BASE = "// base\n" + "MoveJ joints (0, 0, 90, 0, 30, 0), 20;\n" * 3000   # ~120 kB
BARRIER_TIMEOUT_S = 60.0


def _saver(folder: str, who: str, trials: int, barrier: Any, results: Any) -> None:
    """One process of the race: per trial, open, wait for the other, save."""
    for trial in range(trials):
        barrier.wait(BARRIER_TIMEOUT_S)          # the file holds the base version
        store = ProgramStore(folder, seed_examples=False)
        opened = store.open("shared")
        barrier.wait(BARRIER_TIMEOUT_S)          # both opened the same version: go
        text = f"// trial {trial}: edit of {who}\n" + opened.text
        try:
            store.save("shared", text)
            results.put((trial, who, "saved", ""))
        except ProgramFileError as exc:
            results.put((trial, who, "refused", str(exc)))
        barrier.wait(BARRIER_TIMEOUT_S)          # the test looks at the file


def test_two_processes_saving_the_same_version_at_once_lose_no_edit(tmp_path: Path) -> None:
    folder = tmp_path / "programs"
    folder.mkdir()
    target = folder / "shared.txt"
    ctx = multiprocessing.get_context("spawn")
    barrier = ctx.Barrier(3)
    results = ctx.Queue()
    procs = [ctx.Process(target=_saver, args=(str(folder), who, TRIALS, barrier, results),
                         daemon=True) for who in ("A", "B")]
    target.write_text(BASE, encoding="utf-8")
    for p in procs:
        p.start()
    outcomes: list[tuple[str, str]] = []
    try:
        for trial in range(TRIALS):
            target.write_text(BASE, encoding="utf-8")
            barrier.wait(BARRIER_TIMEOUT_S)
            barrier.wait(BARRIER_TIMEOUT_S)
            got = sorted((results.get(timeout=BARRIER_TIMEOUT_S) for _ in range(2)),
                         key=lambda r: r[2])
            barrier.wait(BARRIER_TIMEOUT_S)
            assert [r[0] for r in got] == [trial, trial]
            (_, refused_who, refused, message), (_, saved_who, saved, _) = got
            # Exactly one save wins; the other is told, naming the file.
            assert (refused, saved) == ("refused", "saved"), got
            assert "shared.txt was changed on disk since it was opened" in message, message
            content = target.read_text(encoding="utf-8")
            assert content == f"// trial {trial}: edit of {saved_who}\n" + BASE
            outcomes.append((saved_who, refused_who))
    finally:
        for p in procs:
            p.join(timeout=30)
            if p.is_alive():
                p.kill()
                p.join(timeout=10)
    assert len(outcomes) == TRIALS
    # Nothing of the saves is left beside the program: no lock, no temp file.
    assert sorted(os.listdir(folder)) == ["shared.txt"]


def _lock_holder(folder: str, held: Any, release: Any) -> None:
    store = ProgramStore(folder, seed_examples=False)
    with store.lock("held.txt"):
        held.set()
        release.wait(BARRIER_TIMEOUT_S)


def test_a_save_waits_for_the_lock_and_then_checks(tmp_path: Path) -> None:
    """A save while another process holds the file's lock waits, then sees its change."""
    folder = tmp_path / "programs"
    folder.mkdir()
    store = ProgramStore(folder, seed_examples=False)
    store.new("held", "Wait 1;\n")
    ctx = multiprocessing.get_context("spawn")
    held, release = ctx.Event(), ctx.Event()
    proc = ctx.Process(target=_lock_holder, args=(str(folder), held, release), daemon=True)
    proc.start()
    try:
        assert held.wait(BARRIER_TIMEOUT_S)
        # While it is held, the other process replaces the file...
        (folder / "held.txt").write_text("Wait 2;\n", encoding="utf-8")
        release.set()
        # ...and this save, which waited for the lock, refuses to overwrite that.
        with pytest.raises(ProgramFileError, match=re.escape("held.txt was changed on disk")):
            store.save("held", "Wait 3;\n")
    finally:
        release.set()
        proc.join(timeout=30)
    assert (folder / "held.txt").read_text(encoding="utf-8") == "Wait 2;\n"


_BIG_SAVER = r"""
import sys
from er50hmi.program import ProgramStore
store = ProgramStore(sys.argv[1], seed_examples=False)
text = open(sys.argv[2], encoding="utf-8").read()
print("ready", flush=True)
while True:
    store.save("victim", text, force=True)
"""


def test_a_save_killed_mid_write_leaves_nothing_after_the_next_start(tmp_path: Path) -> None:
    folder = tmp_path / "programs"
    folder.mkdir()
    big = "// big\n" + "MoveJ joints (0, 0, 90, 0, 30, 0), 20;\n" * 200_000   # ~8 MB
    source = tmp_path / "big.txt"
    source.write_text(big, encoding="utf-8")
    (folder / "victim.txt").write_text("Wait 1;\n", encoding="utf-8")
    (folder / "other.txt").write_text("Wait 1;\n", encoding="utf-8")
    left_behind = 0
    for delay in (0.15, 0.3, 0.45, 0.6, 0.8):
        proc = subprocess.Popen([sys.executable, "-c", _BIG_SAVER, str(folder), str(source)],
                                stdout=subprocess.PIPE, text=True)
        try:
            assert proc.stdout is not None and proc.stdout.readline().strip() == "ready"
            time.sleep(delay)
        finally:
            proc.send_signal(signal.SIGKILL)
            proc.wait(timeout=10)
            if proc.stdout is not None:
                proc.stdout.close()
        assert proc.returncode == -signal.SIGKILL
        temps = [n for n in os.listdir(folder) if n.endswith(".tmp")]
        left_behind += bool(temps)
        store = ProgramStore(folder, seed_examples=False)
        assert sorted(os.listdir(folder)) == ["other.txt", "victim.txt"], temps
        assert store.open("victim").text in ("Wait 1;\n", big)   # old or new, never a mix
    # The kills really landed inside saves (a temp file was there to remove).
    assert left_behind >= 1


def test_only_our_own_stale_temp_files_are_removed(tmp_path: Path) -> None:
    folder = tmp_path / "programs"
    folder.mkdir()
    ours = [".prog.txt.0a1b2c3d.tmp", ".Ünïcode 程序.txt.ffffffff.tmp", ".prog.txt.lock"]
    theirs = [".prog.txt.tmp", "prog.txt.0a1b2c3d.tmp", ".prog.txt.0a1b2c3.tmp",
              ".notes.md.0a1b2c3d.tmp", ".prog.txt.0A1B2C3D.tmp", "x.tmp", ".hidden"]
    for name in ours + theirs:
        (folder / name).write_text("partial", encoding="utf-8")
    (folder / "prog.txt").write_text("Wait 1;\n", encoding="utf-8")
    ProgramStore(folder, seed_examples=False)
    assert sorted(os.listdir(folder)) == sorted([*theirs, "prog.txt"])


def _temp_holder(folder: str, held: Any, release: Any) -> None:
    """A save in progress: the name's lock is held and its temp file exists."""
    store = ProgramStore(folder, seed_examples=False)
    with store.lock("busy.txt"):
        Path(folder, ".busy.txt.12345678.tmp").write_text("in progress", encoding="utf-8")
        held.set()
        release.wait(BARRIER_TIMEOUT_S)


def test_the_temp_file_of_a_save_in_progress_is_kept(tmp_path: Path) -> None:
    folder = tmp_path / "programs"
    folder.mkdir()
    ctx = multiprocessing.get_context("spawn")
    held, release = ctx.Event(), ctx.Event()
    proc = ctx.Process(target=_temp_holder, args=(str(folder), held, release), daemon=True)
    proc.start()
    try:
        assert held.wait(BARRIER_TIMEOUT_S)
        ProgramStore(folder, seed_examples=False)
        assert ".busy.txt.12345678.tmp" in os.listdir(folder)
    finally:
        release.set()
        proc.join(timeout=30)
    ProgramStore(folder, seed_examples=False)      # now the save is over: removed
    assert ".busy.txt.12345678.tmp" not in os.listdir(folder)


def test_threads_of_one_process_are_serialised_too(tmp_path: Path) -> None:
    """flock locks are per open file: two stores in one process exclude each other."""
    import threading

    folder = tmp_path / "programs"
    folder.mkdir()
    (folder / "t.txt").write_text(BASE, encoding="utf-8")
    outcomes: queue.Queue[str] = queue.Queue()
    for _ in range(10):
        (folder / "t.txt").write_text(BASE, encoding="utf-8")
        stores = [ProgramStore(folder, seed_examples=False) for _ in range(2)]
        opened = [s.open("t") for s in stores]
        gate = threading.Barrier(2)

        def save(i: int, stores: list[ProgramStore] = stores,
                 opened: list[Any] = opened, gate: threading.Barrier = gate) -> None:
            gate.wait(10)
            try:
                stores[i].save("t", f"// {i}\n" + opened[i].text)
                outcomes.put("saved")
            except ProgramFileError:
                outcomes.put("refused")

        threads = [threading.Thread(target=save, args=(i,)) for i in range(2)]
        for t in threads:
            t.start()
        for t in threads:
            t.join(30)
        assert sorted(outcomes.get_nowait() for _ in range(2)) == ["refused", "saved"]
