"""ProgramStore names and folders: every name that passes can be saved, hostile names
are refused naming the character, files follow the umask, no folder is created
unasked, and symlink loops in the folder are skipped."""

from __future__ import annotations

import os
import re
import stat
import tempfile
from collections.abc import Iterator
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from er50hmi.program import ProgramFileError, ProgramStore
from er50hmi.program.files import MAX_NAME_BYTES, NAME_MAX_BYTES


@pytest.fixture
def store(tmp_path: Path) -> ProgramStore:
    folder = tmp_path / "programs"
    folder.mkdir()
    return ProgramStore(folder, seed_examples=False)


def _refused(store: ProgramStore, name: str) -> str:
    with pytest.raises(ProgramFileError) as info:
        store.normalize(name)
    msg = str(info.value)
    _assert_visible(msg)
    return msg


def _assert_visible(msg: str) -> None:
    """A message shows no character that is invisible or reorders the text."""
    import unicodedata

    for c in msg:
        assert c.isprintable() and unicodedata.category(c) not in ("Cf", "Zl", "Zp"), \
            (hex(ord(c)), msg)


def _only_programs(folder: Path) -> list[str]:
    """The folder's entries; saves leave no lock or temp file behind."""
    return sorted(os.listdir(folder))


# ---- Windows device names ---------------------------------------------------------

@pytest.mark.parametrize("name", [
    "CON", "con", "Prn", "AUX", "nul", "COM0", "com1", "COM9", "LPT0", "lpt5", "LPT9",
    "CONIN$", "conout$", "CON.txt", "con.v2", "NUL.backup.txt", "com3 .txt", "COM¹", "lpt³",
])
def test_windows_device_names_are_refused_with_any_extension(store: ProgramStore,
                                                             name: str) -> None:
    assert "is reserved on Windows" in _refused(store, name)


@pytest.mark.parametrize("name", ["CONSOLE", "COM10", "LPT", "nullable", "auxiliary",
                                  "conin", "my CON", "PRN2"])
def test_names_that_only_look_like_devices_are_fine(store: ProgramStore, name: str) -> None:
    store.new(name, "Wait 1;\n")
    assert store.open(name).text == "Wait 1;\n"


# ---- invisible and bidi-control characters ----------------------------------------

@pytest.mark.parametrize("cp", [
    0x200B, 0x200C, 0x200D, 0x200E, 0x200F,    # zero-width space / joiners, LRM, RLM
    0x202A, 0x202B, 0x202C, 0x202D, 0x202E,    # bidi embeddings and overrides
    0x2066, 0x2067, 0x2068, 0x2069,            # bidi isolates
    0xFEFF, 0x00AD, 0x2060, 0x180E, 0xE0041,   # BOM, soft hyphen, word joiner, tags
    0x2028, 0x2029,                            # line / paragraph separator
    0x0000, 0x0007, 0x0009, 0x001B, 0x007F, 0x0085, 0x009B,   # C0 / C1 controls
    0x3164, 0x115F, 0xFE0F, 0x034F,            # fillers and selectors (default ignorable)
])
def test_invisible_and_bidi_characters_are_refused_by_code_point(store: ProgramStore,
                                                                 cp: int) -> None:
    name = f"pay{chr(cp)}roll"
    msg = _refused(store, name)
    assert f"U+{cp:04X}" in msg and "at character 4" in msg, msg
    assert "invisible and bidi-control characters are not allowed" in msg


def test_a_bidi_override_cannot_disguise_the_extension(store: ProgramStore) -> None:
    # "invoice\u202etxt.exe" shows as "invoiceexe.txt" in a bidi-aware view.
    msg = _refused(store, "invoice\u202etxt.exe")
    assert "U+202E (RIGHT-TO-LEFT OVERRIDE)" in msg
    assert "invoice\\u202etxt.exe" in msg
    assert os.listdir(store.folder) == []


@pytest.mark.parametrize("name", ["a b", "größe", "程序", "Ωmega", "emoji😀", "tab-less",
                                  "non\u00a0breaking", "ideo\u3000space", "d\u0301"])
def test_visible_unicode_names_are_fine(store: ProgramStore, name: str) -> None:
    store.new(name, "Wait 1;\n")
    assert store.list() == [store.normalize(name)]


# ---- length in bytes --------------------------------------------------------------

@pytest.mark.parametrize(("stem", "fits"), [
    ("a" * 237, True),            # 241 bytes with .txt
    ("a" * 238, False),
    ("é" * 118 + "a", True),      # 2-byte characters: 241 bytes
    ("é" * 119, False),           # 119 characters, 242 bytes
    ("程" * 79, True),            # 3-byte characters: 241 bytes
    ("程" * 80, False),
    ("😀" * 59, True),            # 4-byte characters: 240 bytes
    ("😀" * 60, False),
    ("a" * 245, False),           # 238..251 characters passed and failed on save before
    ("a" * 251, False),
])
def test_name_length_is_bounded_in_utf8_bytes(store: ProgramStore, stem: str,
                                              fits: bool) -> None:
    size = len((stem + ".txt").encode("utf-8"))
    assert (size <= MAX_NAME_BYTES) == fits
    if not fits:
        msg = _refused(store, stem)
        assert f"is too long: {size} bytes in UTF-8, at most {MAX_NAME_BYTES}" in msg
        assert len(msg) < 400   # the name is shown shortened
        return
    opened = store.new(stem, "Wait 1;\n")
    store.save(stem, "Wait 2;\n")                      # temp and lock names fit as well
    renamed = store.rename(stem, stem[:-1] + "b")
    assert store.open(renamed).text == "Wait 2;\n"
    store.delete(renamed)
    assert _only_programs(store.folder) == []
    assert len(opened.name.encode("utf-8")) + 14 <= NAME_MAX_BYTES


NAME_CHARS = st.one_of(
    st.characters(codec="utf-8"),                                   # anything, hostile too
    st.sampled_from(list("abcXYZ019 _-.()[]{}'!~,;=+&%$#@éß程😀")),   # plausible
)


@st.composite
def names(draw: st.DrawFn) -> str:
    if draw(st.booleans()):
        return draw(st.text(NAME_CHARS, max_size=40))
    # Near the byte limit, in 1- to 4-byte characters.
    char = draw(st.sampled_from(["a", "é", "程", "😀"]))
    count = draw(st.integers(MAX_NAME_BYTES // len(char.encode()) - 6,
                             NAME_MAX_BYTES // len(char.encode()) + 2))
    suffix = draw(st.sampled_from(["", ".txt", ".TXT", ".v2"]))
    return char * count + suffix


@settings(max_examples=200, deadline=None,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much])
@given(names())
def test_every_name_that_passes_the_check_can_be_saved(name: str) -> None:
    with tempfile.TemporaryDirectory() as tmp:
        store = ProgramStore(tmp, seed_examples=False)
        try:
            fname = store.normalize(name)
        except ProgramFileError as exc:
            _assert_visible(str(exc))
            assert len(str(exc)) < 600
            return
        assert len(fname.encode("utf-8")) <= MAX_NAME_BYTES
        assert store.normalize(fname) == fname     # a checked name passes again as it is
        store.new(name, "Wait 1;\n")
        store.save(name, "Wait 2;\n")
        assert store.list() == [fname]
        assert ProgramStore(tmp, seed_examples=False).open(name).text == "Wait 2;\n"
        store.delete(name)
        assert os.listdir(tmp) == []


# ---- umask ------------------------------------------------------------------------

@pytest.fixture
def umask() -> Iterator[None]:
    old = os.umask(0o022)
    try:
        yield
    finally:
        os.umask(old)


@pytest.mark.usefixtures("umask")
@pytest.mark.parametrize("mask", [0o022, 0o027, 0o002, 0o077])
def test_new_files_follow_the_umask(store: ProgramStore, mask: int) -> None:
    os.umask(mask)
    store.new("made", "Wait 1;\n")
    store.save("saved", "Wait 1;\n")
    store.save_as("copied", "Wait 1;\n")
    for name in ("made.txt", "saved.txt", "copied.txt"):
        assert stat.S_IMODE((store.folder / name).stat().st_mode) == 0o666 & ~mask, name


@pytest.mark.usefixtures("umask")
def test_a_replaced_file_keeps_its_mode(store: ProgramStore) -> None:
    store.new("kept", "Wait 1;\n")
    os.chmod(store.folder / "kept.txt", 0o640)
    os.umask(0o000)
    store.save("kept", "Wait 2;\n")
    assert stat.S_IMODE((store.folder / "kept.txt").stat().st_mode) == 0o640


# ---- folders are created only when asked ------------------------------------------

def test_a_missing_folder_is_not_created_by_reading_or_saving(tmp_path: Path) -> None:
    folder = tmp_path / "typo"
    store = ProgramStore(folder)
    with pytest.raises(ProgramFileError, match=re.escape(f"programs folder {folder} does "
                                                         f"not exist")):
        store.list()
    assert not store.exists("x")
    with pytest.raises(ProgramFileError, match=re.escape("x.txt: no such program")):
        store.open("x")
    with pytest.raises(ProgramFileError, match=re.escape(f"cannot save x.txt: the programs "
                                                         f"folder {folder} does not exist")):
        store.save("x", "Wait 1;\n")
    with pytest.raises(ProgramFileError, match="does not exist"):
        store.save_as("x", "Wait 1;\n")
    with pytest.raises(ProgramFileError, match=re.escape("x.txt: no such program")):
        store.delete("x")
    with pytest.raises(ProgramFileError, match=re.escape("x.txt: no such program")):
        store.rename("x", "y")
    assert os.listdir(tmp_path) == []


def test_new_creates_the_folder_but_not_missing_parents(tmp_path: Path) -> None:
    deep = tmp_path / "a" / "b"
    with pytest.raises(ProgramFileError,
                       match=re.escape(f"the folder {tmp_path / 'a'} does not exist")):
        ProgramStore(deep).new("x")
    assert os.listdir(tmp_path) == []
    store = ProgramStore(tmp_path / "cell")
    store.new("x", "Wait 1;\n")
    assert _only_programs(tmp_path / "cell") == ["x.txt"]   # no examples seeded either


def test_create_true_lets_saves_create_the_folder(tmp_path: Path) -> None:
    store = ProgramStore(tmp_path / "p" / "q", seed_examples=False, create=True)
    assert (tmp_path / "p" / "q").is_dir()
    (tmp_path / "p" / "q").rmdir()
    store.save("x", "Wait 1;\n")          # removed while running: a save recreates it
    assert _only_programs(tmp_path / "p" / "q") == ["x.txt"]


def test_a_file_where_the_folder_should_be(tmp_path: Path) -> None:
    (tmp_path / "f").write_text("")
    with pytest.raises(ProgramFileError, match="is not a folder"):
        ProgramStore(tmp_path / "f")


# ---- symlink loops, FIFOs, locks --------------------------------------------------

def test_symlink_loops_in_the_folder_are_skipped_and_refused(store: ProgramStore) -> None:
    f = store.folder
    store.new("real", "Wait 1;\n")
    os.symlink("loop", f / "loop")                 # ln -s loop loop
    os.symlink("self.txt", f / "self.txt")
    os.symlink("b.txt", f / "a.txt")               # a -> b -> a
    os.symlink("a.txt", f / "b.txt")
    (f / "d").mkdir()
    os.symlink("../cycle.txt", f / "d" / "c.txt")  # through a folder
    os.symlink("d/c.txt", f / "cycle.txt")
    assert store.list() == ["real.txt"]
    for name in ("self", "a", "cycle"):
        with pytest.raises(ProgramFileError, match="symlink loop"):
            store.open(name)
        with pytest.raises(ProgramFileError, match="symlink loop"):
            store.save(name, "Wait 2;\n", force=True)


def test_a_programs_folder_that_is_a_symlink_loop(tmp_path: Path) -> None:
    os.symlink("loop", tmp_path / "loop")
    with pytest.raises(ProgramFileError, match="Too many levels of symbolic links"):
        ProgramStore(tmp_path / "loop")


def test_a_fifo_is_not_a_program(store: ProgramStore) -> None:
    os.mkfifo(store.folder / "pipe.txt")
    with pytest.raises(ProgramFileError, match=re.escape("pipe.txt: not a regular file")):
        store.open("pipe")                         # and does not block
    with pytest.raises(ProgramFileError, match="not a regular file"):
        store.save("pipe", "Wait 1;\n")
    assert store.list() == []


def test_a_held_lock_is_waited_for_then_reported(store: ProgramStore) -> None:
    store.new("busy", "Wait 1;\n")
    other = ProgramStore(store.folder, seed_examples=False)
    with store.lock("busy"):
        with (pytest.raises(ProgramFileError,
                            match=re.escape("busy.txt is being saved by another program")),
              other.lock("busy", timeout_s=0.05)):
            pass
        assert ".busy.txt.lock" in os.listdir(store.folder)
    with other.lock("busy", "busy.txt", "other"):    # one lock per name
        pass
    assert _only_programs(store.folder) == ["busy.txt"]


def test_no_operation_leaves_a_lock_or_temp_file(store: ProgramStore) -> None:
    store.new("a", "Wait 1;\n")
    store.save("a", "Wait 2;\n")
    store.save_as("b", "Wait 3;\n")
    store.rename("b", "c")
    store.delete("c")
    with pytest.raises(ProgramFileError):
        store.new("a")
    assert _only_programs(store.folder) == ["a.txt"]


def test_a_folder_path_with_a_nul_byte(tmp_path: Path) -> None:
    with pytest.raises(ProgramFileError, match=re.escape("a\\x00b: embedded null byte")):
        ProgramStore(tmp_path / "a\0b")
