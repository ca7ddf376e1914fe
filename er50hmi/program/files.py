"""The programs folder: listing, creating, opening and safely saving ``.txt`` programs.

Owns the on-disk life of program files. The folder is configurable; by
default it is ``user_data_dir("er50hmi")/programs``, created and seeded with
the shipped examples (``programs/`` of the project) the first time it is
used. Guarantees:

- Names stay inside the folder: a name with a path separator or ``..``, or
  one that resolves elsewhere (a symlink), is refused; ``.txt`` is added
  when missing.
- Saves are atomic: temp file in the same folder, flush, fsync, ``os.replace``,
  fsync of the folder. A crash leaves the old or the new file, never a mix.
- A save never silently overwrites a file that changed on disk since it was
  opened (or that is not UTF-8 and so could not be shown faithfully) unless
  the caller forces it.

Every failure is a :class:`ProgramFileError` whose message names the file.
"""

from __future__ import annotations

import contextlib
import hashlib
import os
import shutil
import tempfile
from dataclasses import dataclass
from pathlib import Path

from platformdirs import user_data_dir

from er50hmi.paths import example_programs_dir

BOM = b"\xef\xbb\xbf"
_FORBIDDEN_CHARS = set('<>:"|?*')
_WINDOWS_RESERVED = {"CON", "PRN", "AUX", "NUL", *(f"COM{i}" for i in range(1, 10)),
                     *(f"LPT{i}" for i in range(1, 10))}


class ProgramFileError(Exception):
    """A program-file operation that cannot be done; the message names the file."""

    def __init__(self, message: str, name: str | None = None) -> None:
        super().__init__(message)
        self.name = name


@dataclass(frozen=True)
class Fingerprint:
    """What a file looked like when it was read or written."""

    mtime_ns: int
    size: int
    sha256: str

    @staticmethod
    def of(data: bytes, st: os.stat_result) -> Fingerprint:
        return Fingerprint(st.st_mtime_ns, st.st_size, hashlib.sha256(data).hexdigest())

    def same_content(self, other: Fingerprint) -> bool:
        return self.size == other.size and self.sha256 == other.sha256


@dataclass(frozen=True)
class OpenedProgram:
    name: str
    path: Path
    text: str          # without a BOM; line ends as in the file
    fingerprint: Fingerprint
    bom: bool          # the file starts with a UTF-8 BOM (kept on save)


@dataclass(frozen=True)
class _Tracked:
    fingerprint: Fingerprint
    bom: bool


@dataclass(frozen=True)
class Utf8Problem:
    offset: int   # byte offset of the first bad byte
    line: int
    col: int
    reason: str


def utf8_problem(data: bytes) -> Utf8Problem | None:
    """Where ``data`` stops being UTF-8, with line and column of the bad byte."""
    try:
        data.decode("utf-8")
    except UnicodeDecodeError as exc:
        head = data[:exc.start]
        line = head.count(b"\n") + 1
        line_start = head.rfind(b"\n") + 1
        col = len(head[line_start:].decode("utf-8", errors="replace")) + 1
        if line == 1 and head.startswith(BOM):
            col -= 1
        return Utf8Problem(exc.start, line, col, exc.reason)
    return None


def decode_program(data: bytes, name: str) -> tuple[str, bool]:
    """The text (BOM removed) and whether there was a BOM; non-UTF-8 is an error."""
    problem = utf8_problem(data)
    if problem is not None:
        raise ProgramFileError(f"{name}: not UTF-8 text ({problem.reason} at byte offset "
                               f"{problem.offset}, line {problem.line})", name)
    bom = data.startswith(BOM)
    return data[len(BOM):].decode("utf-8") if bom else data.decode("utf-8"), bom


def default_programs_dir() -> Path:
    return Path(user_data_dir("er50hmi")) / "programs"


def _read(path: Path) -> tuple[bytes, Fingerprint]:
    """Bytes and fingerprint from one open file (no race between read and stat)."""
    with open(path, "rb") as f:
        st = os.fstat(f.fileno())
        data = f.read()
    return data, Fingerprint.of(data, st)


def _fsync_dir(folder: Path) -> None:
    flags = os.O_RDONLY | getattr(os, "O_DIRECTORY", 0)
    try:
        fd = os.open(folder, flags)
    except OSError:
        return  # not supported on this platform (Windows): replace is still atomic
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


class ProgramStore:
    """The programs folder and the files opened from it."""

    def __init__(self, folder: str | Path | None = None, *, seed_examples: bool = True) -> None:
        self.folder = Path(folder) if folder is not None else default_programs_dir()
        created = not self.folder.exists()
        try:
            self.folder.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise ProgramFileError(f"cannot create the programs folder {self.folder}: "
                                   f"{exc.strerror or exc}") from None
        if not self.folder.is_dir():
            raise ProgramFileError(f"the programs folder {self.folder} is not a folder")
        self._root = self.folder.resolve()
        self._open: dict[str, _Tracked] = {}
        if created and seed_examples:
            self._seed()

    def _seed(self) -> None:
        src = example_programs_dir()
        if not src.is_dir():
            return
        for example in sorted(src.glob("*.txt")):
            target = self.folder / example.name
            if not target.exists():
                with contextlib.suppress(OSError):
                    shutil.copyfile(example, target)

    # ---- names -----------------------------------------------------------------------
    def normalize(self, name: str) -> str:
        """The file name for ``name`` (``.txt`` added); refuses names leaving the folder."""
        if not isinstance(name, str) or not name.strip():
            raise ProgramFileError("a program needs a name", None)
        seps = {"/", "\\", os.sep} | ({os.altsep} if os.altsep else set())
        if any(s in name for s in seps):
            raise ProgramFileError(f"program name '{name}' must not contain a path separator",
                                   name)
        if ".." in name:
            raise ProgramFileError(f"program name '{name}' must not contain '..'", name)
        if name.startswith("."):
            raise ProgramFileError(f"program name '{name}' must not start with '.'", name)
        bad = sorted({c for c in name if c in _FORBIDDEN_CHARS or ord(c) < 32})
        if bad:
            shown = " ".join(repr(c) for c in bad)
            raise ProgramFileError(f"program name '{name}' contains characters that are not "
                                   f"allowed in file names: {shown}", name)
        if name != name.strip():
            raise ProgramFileError(f"program name '{name}' must not start or end with spaces",
                                   name)
        if not name.lower().endswith(".txt"):
            name += ".txt"
        if name[:-4].split(".")[0].upper() in _WINDOWS_RESERVED:
            raise ProgramFileError(f"program name '{name}' is reserved on Windows", name)
        resolved = (self.folder / name).resolve()
        if resolved.parent != self._root:
            raise ProgramFileError(f"program name '{name}' resolves outside the programs "
                                   f"folder {self.folder}", name)
        return name

    def path_of(self, name: str) -> Path:
        return self.folder / self.normalize(name)

    # ---- queries ---------------------------------------------------------------------
    def list(self) -> list[str]:
        """The program files in the folder, sorted by name (case-insensitive)."""
        try:
            entries = list(self.folder.iterdir())
        except OSError as exc:
            raise ProgramFileError(f"cannot list the programs folder {self.folder}: "
                                   f"{exc.strerror or exc}") from None
        # Symlinks that lead out of the folder are not programs of this folder.
        names = [p.name for p in entries
                 if p.name.lower().endswith(".txt") and not p.name.startswith(".")
                 and p.is_file() and p.resolve().parent == self._root]
        return sorted(names, key=lambda n: (n.lower(), n))

    def exists(self, name: str) -> bool:
        return self.path_of(name).is_file()

    def is_open(self, name: str) -> bool:
        return self.normalize(name) in self._open

    # ---- operations ------------------------------------------------------------------
    def new(self, name: str, text: str = "") -> OpenedProgram:
        """Create a program file; refuses a name that exists."""
        fname = self.normalize(name)
        path = self.folder / fname
        fp = self._write(fname, path, self._encode(fname, text, False), clobber=False)
        self._open[fname] = _Tracked(fp, False)
        return OpenedProgram(fname, path, text, fp, False)

    def open(self, name: str) -> OpenedProgram:
        """Read a program: its text and the fingerprint a later save checks against."""
        fname = self.normalize(name)
        path = self.folder / fname
        try:
            data, fp = _read(path)
        except FileNotFoundError:
            raise ProgramFileError(f"{fname}: no such program in {self.folder}", fname) from None
        except IsADirectoryError:
            raise ProgramFileError(f"{fname}: is a folder, not a program file", fname) from None
        except OSError as exc:
            raise ProgramFileError(f"{fname}: cannot read: {exc.strerror or exc}",
                                   fname) from None
        text, bom = decode_program(data, fname)
        self._open[fname] = _Tracked(fp, bom)
        return OpenedProgram(fname, path, text, fp, bom)

    def save(self, name: str, text: str, *, fingerprint: Fingerprint | None = None,
             force: bool = False) -> Fingerprint:
        """Save over an opened program (or create it).

        Refused, unless ``force``: when the file changed on disk since it was
        opened or last saved (checked against ``fingerprint`` if given, else
        the one this store recorded), when it exists but was never opened
        here, and when the file on disk is not UTF-8.
        """
        fname = self.normalize(name)
        path = self.folder / fname
        tracked = self._open.get(fname)
        expected = fingerprint or (tracked.fingerprint if tracked else None)
        if not force:
            self._check_unchanged(fname, path, expected)
        bom = tracked.bom if tracked else False
        fp = self._write(fname, path, self._encode(fname, text, bom), clobber=True)
        self._open[fname] = _Tracked(fp, bom)
        return fp

    def _check_unchanged(self, fname: str, path: Path, expected: Fingerprint | None) -> None:
        try:
            data, current = _read(path)
        except FileNotFoundError:
            if expected is not None:
                raise ProgramFileError(f"{fname} was deleted on disk since it was opened; "
                                       f"save again with force to recreate it", fname) from None
            return
        except OSError as exc:
            raise ProgramFileError(f"{fname}: cannot read before saving: "
                                   f"{exc.strerror or exc}", fname) from None
        problem = utf8_problem(data)
        if problem is not None:
            raise ProgramFileError(f"{fname} on disk is not UTF-8 text ({problem.reason} at "
                                   f"byte offset {problem.offset}); refusing to overwrite it "
                                   f"(save under another name, or force)", fname)
        if expected is None:
            raise ProgramFileError(f"{fname} already exists and was not opened; open it first "
                                   f"or save with force", fname)
        if not current.same_content(expected):
            raise ProgramFileError(f"{fname} was changed on disk since it was opened "
                                   f"({expected.size} -> {current.size} bytes); reload it, or "
                                   f"save with force to overwrite the other change", fname)

    def save_as(self, name: str, text: str, *, overwrite: bool = False) -> OpenedProgram:
        """Save under a (new) name; an existing file is replaced only with ``overwrite``."""
        fname = self.normalize(name)
        path = self.folder / fname
        fp = self._write(fname, path, self._encode(fname, text, False), clobber=overwrite)
        self._open[fname] = _Tracked(fp, False)
        return OpenedProgram(fname, path, text, fp, False)

    def rename(self, old: str, new: str) -> str:
        """Rename a program file; refuses when the new name exists. Returns the new name."""
        src_name, dst_name = self.normalize(old), self.normalize(new)
        src, dst = self.folder / src_name, self.folder / dst_name
        if not src.is_file():
            raise ProgramFileError(f"{src_name}: no such program in {self.folder}", src_name)
        if src_name == dst_name:
            return dst_name
        if dst.exists() and not self._same_file(src, dst):
            raise ProgramFileError(f"cannot rename {src_name} to {dst_name}: {dst_name} "
                                   f"already exists", dst_name)
        try:
            os.rename(src, dst)
        except OSError as exc:
            raise ProgramFileError(f"cannot rename {src_name} to {dst_name}: "
                                   f"{exc.strerror or exc}", src_name) from None
        _fsync_dir(self.folder)
        if src_name in self._open:
            self._open[dst_name] = self._open.pop(src_name)
        return dst_name

    @staticmethod
    def _same_file(a: Path, b: Path) -> bool:
        # A case-only rename on a case-insensitive file system.
        try:
            return os.path.samefile(a, b)
        except OSError:
            return False

    def close(self, name: str) -> None:
        """Forget an opened program (nothing is written)."""
        self._open.pop(self.normalize(name), None)

    def delete(self, name: str) -> None:
        fname = self.normalize(name)
        try:
            (self.folder / fname).unlink()
        except FileNotFoundError:
            raise ProgramFileError(f"{fname}: no such program in {self.folder}", fname) from None
        except OSError as exc:
            raise ProgramFileError(f"cannot delete {fname}: {exc.strerror or exc}",
                                   fname) from None
        _fsync_dir(self.folder)
        self._open.pop(fname, None)

    # ---- writing ---------------------------------------------------------------------
    @staticmethod
    def _encode(fname: str, text: str, bom: bool) -> bytes:
        try:
            data = text.encode("utf-8")
        except UnicodeEncodeError as exc:
            raise ProgramFileError(f"{fname}: the text cannot be saved as UTF-8 "
                                   f"({exc.reason} at character {exc.start})", fname) from None
        if bom and not data.startswith(BOM):
            data = BOM + data
        return data

    def _write(self, fname: str, path: Path, data: bytes, *, clobber: bool) -> Fingerprint:
        """Atomic write: temp file in the folder, fsync, rename over, fsync the folder."""
        try:
            mode = path.stat().st_mode & 0o7777
        except OSError:
            mode = 0o644
        tmp = None
        try:
            fd, tmp = tempfile.mkstemp(dir=self.folder, prefix=f".{fname}.", suffix=".tmp")
            with os.fdopen(fd, "wb") as f:
                f.write(data)
                f.flush()
                os.fsync(f.fileno())
            os.chmod(tmp, mode)
            if clobber:
                os.replace(tmp, path)
            else:
                # link() fails when the name exists: no check-then-write race.
                try:
                    os.link(tmp, path)
                except FileExistsError:
                    raise ProgramFileError(f"{fname} already exists", fname) from None
                except OSError:
                    if path.exists():
                        raise ProgramFileError(f"{fname} already exists", fname) from None
                    os.replace(tmp, path)
                    tmp = None
                if tmp is not None:
                    os.unlink(tmp)
            tmp = None
            _fsync_dir(self.folder)
            _, fp = _read(path)
            return fp
        except ProgramFileError:
            raise
        except OSError as exc:
            raise ProgramFileError(f"cannot save {fname}: {exc.strerror or exc}",
                                   fname) from None
        finally:
            if tmp is not None:
                with contextlib.suppress(OSError):
                    os.unlink(tmp)
