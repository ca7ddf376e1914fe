"""ProgramStore on real files: names, encodings, change detection, atomic saves."""

from __future__ import annotations

import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from er50hmi.paths import example_programs_dir
from er50hmi.program import ProgramFileError, ProgramStore


@pytest.fixture
def store(tmp_path: Path) -> ProgramStore:
    return ProgramStore(tmp_path / "programs", seed_examples=False, create=True)


def test_default_folder_is_seeded_with_the_examples(tmp_path: Path,
                                                    monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("XDG_DATA_HOME", str(tmp_path / "data"))
    s = ProgramStore()
    assert s.folder == tmp_path / "data" / "er50hmi" / "programs"
    examples = sorted(p.name for p in example_programs_dir().glob("*.txt"))
    assert {"paper_experiment.txt", "pick_and_place.txt", "movej_tour.txt"} <= set(examples)
    assert s.list() == examples
    assert s.open("paper_experiment").text == \
        (example_programs_dir() / "paper_experiment.txt").read_text(encoding="utf-8")


def test_existing_folder_is_not_reseeded(tmp_path: Path) -> None:
    (tmp_path / "p").mkdir()
    assert ProgramStore(tmp_path / "p").list() == []


def test_new_open_save_roundtrip(store: ProgramStore) -> None:
    opened = store.new("demo", "Wait 1;\n")
    assert opened.name == "demo.txt" and store.list() == ["demo.txt"]
    again = store.open("demo.txt")
    assert again.text == "Wait 1;\n"
    assert again.fingerprint.size == 8 and len(again.fingerprint.sha256) == 64
    fp = store.save("demo", "Wait 2;\n")
    assert store.open("demo").text == "Wait 2;\n" and fp.size == 8
    with pytest.raises(ProgramFileError, match=re.escape("demo.txt already exists")):
        store.new("demo")


@pytest.mark.parametrize("name", ["../evil", "a/b", "a\\b", "..", "x..y", ".hidden", "",
                                  "con", "bad:name", "tab\tname", "trailing.", "0."])
def test_names_that_leave_the_folder_are_refused(store: ProgramStore, name: str) -> None:
    with pytest.raises(ProgramFileError) as err:
        store.open(name)
    if name:
        assert repr(name)[1:-1] in str(err.value) or name in str(err.value)


def test_symlink_out_of_the_folder_is_refused(store: ProgramStore, tmp_path: Path) -> None:
    outside = tmp_path / "outside.txt"
    outside.write_text("Wait 1;\n")
    (store.folder / "link.txt").symlink_to(outside)
    with pytest.raises(ProgramFileError, match=re.escape("link.txt' resolves outside")):
        store.open("link")
    with pytest.raises(ProgramFileError, match=re.escape("resolves outside")):
        store.save("link", "x", force=True)
    assert outside.read_text() == "Wait 1;\n"
    assert store.list() == []


def test_txt_is_added(store: ProgramStore) -> None:
    assert store.normalize("prog") == "prog.txt"
    assert store.normalize("prog.TXT") == "prog.TXT"
    assert store.normalize("prog.v2") == "prog.v2.txt"
    assert store.normalize("程序") == "程序.txt"


def test_non_utf8_is_refused_and_never_overwritten(store: ProgramStore) -> None:
    path = store.folder / "latin.txt"
    raw = b"Wait 1;\n// caf\xe9\n"
    path.write_bytes(raw)
    with pytest.raises(ProgramFileError,
                       match=r"latin\.txt: not UTF-8 text .*byte offset 14, line 2"):
        store.open("latin")
    with pytest.raises(ProgramFileError, match=re.escape("latin.txt on disk is not UTF-8")):
        store.save("latin", "Wait 2;\n")
    assert path.read_bytes() == raw
    store.save("latin", "Wait 2;\n", force=True)
    assert path.read_bytes() == b"Wait 2;\n"


def test_external_change_is_detected(store: ProgramStore) -> None:
    opened = store.new("shared", "Wait 1;\n")
    (store.folder / "shared.txt").write_text("Wait 99;\n")
    with pytest.raises(ProgramFileError, match=re.escape("shared.txt was changed on disk")):
        store.save("shared", "Wait 2;\n")
    assert (store.folder / "shared.txt").read_text() == "Wait 99;\n"
    with pytest.raises(ProgramFileError, match=re.escape("changed on disk")):
        store.save("shared", "Wait 2;\n", fingerprint=opened.fingerprint)
    store.save("shared", "Wait 2;\n", force=True)
    assert store.open("shared").text == "Wait 2;\n"


def test_touch_without_change_is_not_a_change(store: ProgramStore) -> None:
    store.new("t", "Wait 1;\n")
    os.utime(store.folder / "t.txt", ns=(1, 1))
    store.save("t", "Wait 3;\n")


def test_deleted_on_disk_and_unopened_files(store: ProgramStore) -> None:
    store.new("gone", "Wait 1;\n")
    (store.folder / "gone.txt").unlink()
    with pytest.raises(ProgramFileError, match=re.escape("gone.txt was deleted on disk")):
        store.save("gone", "Wait 2;\n")
    (store.folder / "other.txt").write_text("Wait 1;\n")
    with pytest.raises(ProgramFileError,
                       match=re.escape("other.txt already exists and was not opened")):
        store.save("other", "Wait 2;\n")
    store.open("other")
    store.close("other")
    with pytest.raises(ProgramFileError, match=re.escape("was not opened")):
        store.save("other", "Wait 2;\n")
    store.save("fresh", "Wait 1;\n")  # a name that does not exist yet is simply created
    assert "fresh.txt" in store.list()


def test_bom_and_crlf_are_kept(store: ProgramStore) -> None:
    path = store.folder / "win.txt"
    path.write_bytes(b"\xef\xbb\xbfWait 1;\r\n")
    opened = store.open("win")
    assert opened.bom and opened.text == "Wait 1;\r\n"
    store.save("win", opened.text + "Wait 2;\r\n")
    assert path.read_bytes() == b"\xef\xbb\xbfWait 1;\r\nWait 2;\r\n"


def test_save_as_rename_delete(store: ProgramStore) -> None:
    store.new("a", "Wait 1;\n")
    store.save_as("b", "Wait 2;\n")
    with pytest.raises(ProgramFileError, match=re.escape("b.txt already exists")):
        store.save_as("b", "Wait 3;\n")
    store.save_as("b", "Wait 3;\n", overwrite=True)
    assert store.open("b").text == "Wait 3;\n"
    with pytest.raises(ProgramFileError,
                       match=re.escape("cannot rename a.txt to b.txt: b.txt already")):
        store.rename("a", "b")
    assert store.rename("a", "c") == "c.txt"
    assert store.list() == ["b.txt", "c.txt"]
    store.save("c", "Wait 4;\n")  # the opened state moved with the rename
    store.delete("b")
    assert store.list() == ["c.txt"]
    with pytest.raises(ProgramFileError, match=re.escape("b.txt: no such program")):
        store.delete("b")
    with pytest.raises(ProgramFileError, match=re.escape("x.txt: no such program")):
        store.open("x")
    with pytest.raises(ProgramFileError, match=re.escape("no such program")):
        store.rename("x", "y")


def test_list_ignores_temp_and_other_files(store: ProgramStore) -> None:
    store.new("B", "")
    store.new("a", "")
    (store.folder / ".a.txt.123.tmp").write_text("partial")
    (store.folder / "notes.md").write_text("")
    (store.folder / "dir.txt").mkdir()
    assert store.list() == ["a.txt", "B.txt"]


def test_unencodable_text_is_an_error(store: ProgramStore) -> None:
    with pytest.raises(ProgramFileError, match=re.escape("cannot be saved as UTF-8")):
        store.new("bad", "Wait 1; \udcff")
    assert store.list() == []


_SAVER = r"""
import sys
from er50hmi.program import ProgramStore
folder, a, b = sys.argv[1], sys.argv[2], sys.argv[3]
store = ProgramStore(folder, seed_examples=False)
texts = [open(a, encoding="utf-8").read(), open(b, encoding="utf-8").read()]
store.save("victim", texts[1], force=True)
print("ready", flush=True)
i = 0
while True:
    store.save("victim", texts[i % 2], force=True)
    i += 1
"""


def test_atomic_save_survives_sigkill(tmp_path: Path) -> None:
    folder = tmp_path / "programs"
    folder.mkdir()
    texts = [("// A\n" + "MoveJ joints (0, 0, 0, 0, 30, 0), 10;\n" * 12000),
             ("// B\n" + "Wait 0.25;\n" * 40000)]
    for i, t in enumerate(texts):
        (tmp_path / f"t{i}.txt").write_text(t, encoding="utf-8")
    (folder / "victim.txt").write_text(texts[0], encoding="utf-8")
    for delay in (0.05, 0.13, 0.21, 0.34):
        proc = subprocess.Popen([sys.executable, "-c", _SAVER, str(folder),
                                 str(tmp_path / "t0.txt"), str(tmp_path / "t1.txt")],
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
        content = (folder / "victim.txt").read_text(encoding="utf-8")
        assert content in texts, f"partial file after SIGKILL at {delay} s ({len(content)} chars)"
        assert ProgramStore(folder).list() == ["victim.txt"]
