"""Editor autosave and crash recovery for the Program page's open documents.

Owns the cell folder's ``recovery/`` folder: while a program has unsaved changes
its text is written there every :data:`AUTOSAVE_INTERVAL_MS` (only when it
changed since the last write; atomic writes, :func:`er50hmi.atomicfile.atomic_write`),
one file per open document, ``<program name>.recovery.json`` holding the
program's name, the programs folder it belongs to, the time and the text. A
clean save removes the file at the next tick, closing the tab or the window
(the page's ``shutdown``) at once. Files left at a start therefore mean the
last session ended abnormally (a crash, a kill, a power loss): the page offers
them (:meth:`RecoveryKeeper.ask_restore`, a dialog a test replaces) naming each
program and the time, and a restored text goes into the editor as unsaved
changes; the program file itself is never written by this module. Files of
another programs folder are left alone (offered when that folder is in use);
a text that equals the program file (saved just before the end) is dropped
without asking.
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import os
import re
from dataclasses import dataclass
from datetime import datetime
from pathlib import Path
from typing import TYPE_CHECKING, Any

from PySide6.QtCore import QObject, QTimer
from PySide6.QtWidgets import QMessageBox

from er50hmi.atomicfile import atomic_write
from er50hmi.program.files import ProgramFileError

if TYPE_CHECKING:
    from er50hmi.hmi.document import ProgramDocument

AUTOSAVE_INTERVAL_MS = 5000
RECOVERY_DIR = "recovery"
SUFFIX = ".recovery.json"
FORMAT = 1
# A recovery file is a program's text: programs are KiB, so this is not one.
MAX_FILE_BYTES = 16 << 20
_PLAIN = re.compile(r"[^/\\\x00-\x1f\x7f]{1,200}")


@dataclass(frozen=True)
class RecoveryEntry:
    path: Path          # the recovery file
    program: str        # the program's name in its folder ("pick.txt")
    programs_dir: str   # the folder it belongs to
    saved_at: datetime  # local time of the autosave
    text: str


def file_name(program: str) -> str:
    """The recovery file of ``program``: its name when that is a plain file name,
    else a hash of it (still one file per program)."""
    if _PLAIN.fullmatch(program) and not program.startswith("."):
        return program + SUFFIX
    return hashlib.sha256(program.encode("utf-8", "surrogatepass")).hexdigest()[:32] + SUFFIX


def write_entry(folder: Path, program: str, programs_dir: str, text: str) -> Path:
    """Write (atomically) the recovery file of ``program``; OSError when it cannot."""
    folder.mkdir(exist_ok=True)
    path = folder / file_name(program)
    data = {"format": FORMAT, "program": program, "programs_dir": programs_dir,
            "saved_at": datetime.now().astimezone().isoformat(timespec="seconds"),
            "text": text}
    atomic_write(path, json.dumps(data, ensure_ascii=False).encode("utf-8"))
    return path


def read_entries(folder: Path) -> tuple[list[RecoveryEntry], list[str]]:
    """The recovery files in ``folder`` (oldest first) and the problems of unreadable
    ones (each naming the file)."""
    entries: list[RecoveryEntry] = []
    problems: list[str] = []
    try:
        names = sorted(n for n in os.listdir(folder) if n.endswith(SUFFIX))
    except FileNotFoundError:
        return [], []
    except OSError as exc:
        return [], [f"{folder}: {exc.strerror or exc}"]
    for name in names:
        path = folder / name
        try:
            if path.stat().st_size > MAX_FILE_BYTES:
                raise ValueError(f"over {MAX_FILE_BYTES >> 20} MiB")
            data = json.loads(path.read_text(encoding="utf-8"))
            if not isinstance(data, dict) or data.get("format") != FORMAT:
                raise ValueError(f"not a recovery file of format {FORMAT}")
            program, pdir, text = data["program"], data["programs_dir"], data["text"]
            if not all(isinstance(v, str) for v in (program, pdir, text)):
                raise ValueError("program, programs_dir and text must be text")
            saved_at = datetime.fromisoformat(str(data["saved_at"]))
        except (OSError, ValueError, KeyError, TypeError) as exc:
            problems.append(f"{path}: cannot be read as a recovery file ({exc})")
            continue
        entries.append(RecoveryEntry(path, program, pdir, saved_at, text))
    entries.sort(key=lambda e: e.saved_at.timestamp())
    return entries, problems


def _remove(path: Path) -> None:
    with contextlib.suppress(OSError):
        path.unlink()


class RecoveryKeeper(QObject):
    """Autosaves the Program page's unsaved documents and offers the leftovers of an
    abnormal exit at the start. ``page`` is the ProgramPage (its ``tab_list``,
    ``open_program``, ``show_message`` and ``ctx``)."""

    def __init__(self, page: Any) -> None:
        super().__init__(page)
        self.page = page
        self.folder = Path(page.ctx.cell_folder.path) / RECOVERY_DIR
        self._written: dict[ProgramDocument, tuple[Path, str]] = {}
        self.offered: list[RecoveryEntry] = []
        self.restored: list[str] = []
        self.problems: list[str] = []
        self._reported = ""
        self.timer = QTimer(self)
        self.timer.setInterval(AUTOSAVE_INTERVAL_MS)
        self.timer.timeout.connect(self.autosave_now)
        # After the window is up (and before any autosave of this session).
        QTimer.singleShot(0, self._start)

    @property
    def programs_dir(self) -> str:
        return os.fspath(self.page.ctx.store.folder)

    def _start(self) -> None:
        try:
            self.offer()
        finally:
            self.timer.start()

    # ---- the dialog (tests replace it) -----------------------------------------------------
    def ask_restore(self, entries: list[RecoveryEntry]) -> bool:
        """Whether to restore the unsaved texts of the last session."""
        lines = "\n".join(self.tr("{0}, autosaved {1}").format(
            e.program, e.saved_at.strftime("%Y-%m-%d %H:%M:%S")) for e in entries)
        answer = QMessageBox.question(
            self.page, self.tr("Recover unsaved programs"),
            self.tr("er50hmi did not close normally last time. The editor had unsaved "
                    "changes of:\n{0}\n\nRestore them into the editor? They come back as "
                    "unsaved changes; the program files stay as they are until you save. "
                    "No: the autosaved texts are deleted.").format(lines),
            QMessageBox.StandardButton.Yes | QMessageBox.StandardButton.No,
            QMessageBox.StandardButton.Yes)
        return answer == QMessageBox.StandardButton.Yes

    # ---- the start ---------------------------------------------------------------------------
    def offer(self) -> None:
        """Offer the recovery files of this programs folder left by the last session."""
        entries, self.problems = read_entries(self.folder)
        mine = [e for e in entries if self._same_folder(e.programs_dir)]
        store = self.page.ctx.store
        todo: list[RecoveryEntry] = []
        for e in mine:
            try:
                same = store.exists(e.program) and store.open(e.program).text == e.text
            except ProgramFileError:
                same = False
            if same:
                _remove(e.path)    # saved before the end: nothing was lost
            else:
                todo.append(e)
        self.offered = todo
        if not todo:
            return
        if not self.ask_restore(todo):
            for e in todo:
                _remove(e.path)
            self.page.show_message(self.tr("The autosaved texts were deleted."), error=False)
            return
        for e in todo:
            self._restore(e)
        if self.restored:
            self.page.show_message(self.tr("Restored the unsaved changes of {0}: save to "
                                           "keep them.").format(", ".join(self.restored)),
                                   error=False)

    def _same_folder(self, folder: str) -> bool:
        try:
            return os.path.samefile(folder, self.programs_dir)
        except OSError:
            return os.path.normpath(folder) == os.path.normpath(self.programs_dir)

    def _restore(self, e: RecoveryEntry) -> None:
        store = self.page.ctx.store
        try:
            if not store.exists(e.program):
                store.new(e.program, "")    # deleted since: an empty file, never a clobber
        except ProgramFileError as exc:
            self.page.show_message(str(exc), error=False)
            return
        doc = self.page.open_program(e.program)
        if doc is None:
            return
        why = doc.set_text(e.text)
        if why:
            self.page.show_message(why, error=False)
            return
        self.restored.append(doc.name)
        self._written[doc] = (e.path, e.text)

    # ---- while running --------------------------------------------------------------------
    def autosave_now(self) -> None:
        """Write the texts that changed since the last autosave; remove the files of
        documents saved or closed since."""
        docs = [t.doc for t in self.page.tab_list()]
        for doc in list(self._written):
            if doc not in docs:
                _remove(self._written.pop(doc)[0])
        for doc in docs:
            before = self._written.get(doc)
            if not doc.modified:
                if before is not None:
                    _remove(self._written.pop(doc)[0])
                continue
            text, path = doc.text(), self.folder / file_name(doc.name)
            if before == (path, text):
                continue
            try:
                self._make_folder()
                written = write_entry(self.folder, doc.name, self.programs_dir, text)
            except OSError as exc:
                self._report(self.tr("cannot autosave {0} to {1}: {2}").format(
                    doc.name, self.folder, exc.strerror or exc))
                continue
            if before is not None and before[0] != written:
                _remove(before[0])     # renamed since
            self._written[doc] = (written, text)

    def _make_folder(self) -> None:
        cell = self.folder.parent
        if not cell.exists():
            cell.mkdir(parents=bool(getattr(self.page.ctx.cell_folder, "is_default", False)))

    def _report(self, text: str) -> None:
        if text != self._reported:   # once, not every few seconds
            self._reported = text
            self.page.show_message(text, error=False)

    def clean_exit(self) -> None:
        """The window closes normally (every unsaved change saved or discarded): no
        recovery file of this session stays."""
        self.timer.stop()
        for path, _text in self._written.values():
            _remove(path)
        self._written.clear()
