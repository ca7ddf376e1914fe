"""The programs folder: listing, creating, opening and safely saving ``.txt`` programs.

Owns the on-disk life of program files. The folder is configurable; by
default it is ``user_data_dir("er50hmi")/programs``, created and seeded with
the shipped examples (``programs/`` of the project) the first time it is
used. Guarantees:

- Names stay inside the folder: a name with a path separator or ``..``, or
  one that resolves elsewhere (a symlink), is refused; ``.txt`` is added
  when missing. A name that passes can always be saved: its UTF-8 bytes
  leave room for the temporary and lock names within the 255-byte limit of
  file names, and invisible or bidi-control characters, Windows device
  names and characters Windows forbids are refused.
- Saves are atomic: temp file in the same folder, flush, fsync, ``os.replace``,
  fsync of the folder. A crash leaves the old or the new file, never a mix;
  the temp files of a killed save are removed at the next start of a store.
- A save never silently overwrites a file that changed on disk since it was
  opened (or that is not UTF-8 and so could not be shown faithfully) unless
  the caller forces it. The check and the replace are one step across
  processes: every change of a program holds an advisory lock on
  ``.<name>.lock`` beside it (``fcntl.flock``; ``msvcrt.locking`` on
  Windows, where lock files stay and which the Linux test suite does not
  exercise), so of two saves of the same opened version the second is
  refused as a conflict. The lock is advisory: it guards against every
  er50hmi process, not against other editors.
- New files follow the umask (0666 & ~umask); a replaced file keeps its mode.
- Nothing creates a folder it was not asked to: only the default folder is
  created on first use; a folder the caller names is created by
  :meth:`ProgramStore.new` (the folder itself, never missing parents) or by a
  save when the store was made with ``create=True``.

Every failure is a :class:`ProgramFileError` whose message names the file.
"""

from __future__ import annotations

import contextlib
import hashlib
import os
import re
import secrets
import shutil
import stat
import sys
import unicodedata
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

from platformdirs import user_data_dir

from er50hmi.atomicfile import acquire_lock, fsync_dir, lock_path, release_lock
from er50hmi.paths import example_programs_dir

if sys.platform == "win32":
    pass
else:
    pass

BOM = b"\xef\xbb\xbf"
_FORBIDDEN_CHARS = set('<>:"|?*')
# Device names on Windows, with any extension and in any case ("con.v2.txt");
# the superscript digits are devices too.
_WINDOWS_RESERVED = {"CON", "PRN", "AUX", "NUL", "CONIN$", "CONOUT$",
                     *(f"{dev}{i}" for dev in ("COM", "LPT") for i in (*range(10), "¹", "²", "³"))}
# Characters that are invisible or reorder text, so that a name looks like
# another one: controls (Cc), format and bidi controls (Cf: U+200B, U+202E,
# U+2066..2069, U+FEFF, ...), line/paragraph separators, lone surrogates.
_CATEGORY_NAMES = {"Cc": "a control character", "Cf": "a format character",
                   "Cs": "a lone surrogate"}
_INVISIBLE_CATEGORIES = {"Cc", "Cf", "Cs", "Zl", "Zp"}
# Default-ignorable characters outside those categories (fillers and selectors).
_INVISIBLE_EXTRA = {0x034F, 0x115F, 0x1160, 0x17B4, 0x17B5, 0x180B, 0x180C, 0x180D, 0x180F,
                    0x3164, 0xFFA0, *range(0xFE00, 0xFE10), *range(0xE0100, 0xE01F0)}

# File names are at most 255 bytes (ext4, XFS, APFS, NTFS in UTF-16 units).
# A save writes ".<name>.<8 hex>.tmp" and locks ".<name>.lock" beside the
# program, so the program's name leaves room for the longer of the two.
NAME_MAX_BYTES = 255
_TEMP_EXTRA = len(".") + len(".0123abcd.tmp")
MAX_NAME_BYTES = NAME_MAX_BYTES - _TEMP_EXTRA     # 241, ".txt" included
# Our temp and lock files; [a-z0-9_]{8} also matches the mkstemp names of
# earlier versions, so their leftovers are removed too.
_TEMP_RE = re.compile(r"\.(?P<name>.+\.[tT][xX][tT])\.[a-z0-9_]{8}\.tmp", re.DOTALL)
_LOCK_RE = re.compile(r"\.(?P<name>.+\.[tT][xX][tT])\.lock", re.DOTALL)
# How long a change waits for another process's save of the same program.
LOCK_TIMEOUT_S = 10.0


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


class _NotRegular(OSError):
    """A FIFO, device or socket where a program file should be."""


def _read(path: Path) -> tuple[bytes, Fingerprint]:
    """Bytes and fingerprint from one open file (no race between read and stat).

    Only regular files: O_NONBLOCK keeps a FIFO from blocking the open.
    """
    fd = os.open(path, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_BINARY", 0))
    with open(fd, "rb") as f:
        st = os.fstat(f.fileno())
        if stat.S_ISDIR(st.st_mode):
            raise IsADirectoryError(path)
        if not stat.S_ISREG(st.st_mode):
            raise _NotRegular(path)
        data = f.read()
    return data, Fingerprint.of(data, st)


def _shown(name: str, limit: int = 60) -> str:
    """A name as messages show it: invisible characters escaped, long names shortened."""
    out = "".join(c if c.isprintable() and not _invisible(c)
                  else repr(c)[1:-1] if not c.isprintable() else f"\\u{ord(c):04x}"
                  for c in name)
    return out if len(out) <= limit else out[:limit - 20] + "..." + out[-17:]


def _invisible(c: str) -> bool:
    return unicodedata.category(c) in _INVISIBLE_CATEGORIES or ord(c) in _INVISIBLE_EXTRA


# ---- advisory locks ------------------------------------------------------------------

def _same_lock(folder: Path, fname: str, fd: int) -> bool:
    try:
        return os.path.samestat(os.stat(lock_path(folder, fname)), os.fstat(fd))
    except OSError:
        return False


class ProgramStore:
    """The programs folder and the files opened from it.

    ``create``: whether saves may create the folder when it is missing (default:
    only for the default folder, which is also created and seeded on first
    use). :meth:`new` always may create the folder itself, not its parents.
    Temp and lock files left by a killed save are removed here.
    """

    def __init__(self, folder: str | Path | None = None, *, seed_examples: bool = True,
                 create: bool | None = None) -> None:
        self.folder = Path(folder) if folder is not None else default_programs_dir()
        self._create = folder is None if create is None else create
        self._open: dict[str, _Tracked] = {}
        if self._folder_exists():
            self._clean_up()
        elif self._create:
            self._make_folder(parents=True)
            if seed_examples:
                self._seed()

    def _folder_exists(self) -> bool:
        try:
            st = os.stat(self.folder)
        except FileNotFoundError:
            return False
        except (OSError, ValueError) as exc:   # ValueError: a NUL in the path
            reason = exc.strerror if isinstance(exc, OSError) else None
            raise ProgramFileError(f"the programs folder {_shown(str(self.folder), 200)}: "
                                   f"{reason or exc}") from None
        if not stat.S_ISDIR(st.st_mode):
            raise ProgramFileError(f"the programs folder {self.folder} is not a folder")
        return True

    def _make_folder(self, *, parents: bool) -> None:
        try:
            self.folder.mkdir(parents=parents, exist_ok=True)
        except FileNotFoundError:
            raise ProgramFileError(f"cannot create the programs folder {self.folder}: the "
                                   f"folder {self.folder.parent} does not exist") from None
        except OSError as exc:
            raise ProgramFileError(f"cannot create the programs folder {self.folder}: "
                                   f"{exc.strerror or exc}") from None
        self._folder_exists()   # a file or a symlink loop in its place is an error

    def _need_folder(self, fname: str, *, may_create: bool) -> None:
        """Before a write: the folder exists, or is created when that was asked for."""
        if self._folder_exists():
            return
        if not may_create:
            raise ProgramFileError(f"cannot save {fname}: the programs folder {self.folder} "
                                   f"does not exist", fname)
        self._make_folder(parents=self._create)

    def _seed(self) -> None:
        src = example_programs_dir()
        if not src.is_dir():
            return
        for example in sorted(src.glob("*.txt")):
            target = self.folder / example.name
            if not target.exists():
                with contextlib.suppress(OSError):
                    shutil.copyfile(example, target)

    def _clean_up(self) -> None:
        """Remove the temp and lock files of saves that were killed.

        A save holds its program's lock for as long as its temp file exists,
        so a temp file whose lock can be taken at once belongs to no running
        save. A held lock means a save is in progress: its files are kept.
        """
        try:
            entries = os.listdir(self.folder)
        except OSError:
            return   # list() reports an unreadable folder
        stale: dict[str, list[str]] = {}
        for entry in entries:
            m = _TEMP_RE.fullmatch(entry) or _LOCK_RE.fullmatch(entry)
            if m is not None:
                stale.setdefault(m.group("name"), []).append(entry)
        for fname, files in stale.items():
            try:
                fd = acquire_lock(self.folder, fname, 0.0)
            except OSError:
                continue   # read-only folder, or a lock name that is not a file
            if fd is None:
                continue
            try:
                for entry in files:
                    if _TEMP_RE.fullmatch(entry):
                        with contextlib.suppress(OSError):
                            os.unlink(self.folder / entry)
            finally:
                release_lock(self.folder, fname, fd)

    # ---- names -----------------------------------------------------------------------
    def normalize(self, name: str) -> str:
        """The file name for ``name`` (``.txt`` added); refuses names leaving the folder."""
        if not isinstance(name, str) or not name.strip():
            raise ProgramFileError("a program needs a name", None)
        # First: every other message shows the name, and must not be reordered by it.
        for i, c in enumerate(name):
            if _invisible(c):
                cat = unicodedata.category(c)
                what = unicodedata.name(c, "") or _CATEGORY_NAMES.get(cat, f"category {cat}")
                raise ProgramFileError(
                    f"program name '{_shown(name)}' contains U+{ord(c):04X} ({what}) at "
                    f"character {i + 1}: invisible and bidi-control characters are not "
                    f"allowed in names", name)
        shown = _shown(name)
        seps = {"/", "\\", os.sep} | ({os.altsep} if os.altsep else set())
        if any(s in name for s in seps):
            raise ProgramFileError(f"program name '{shown}' must not contain a path separator",
                                   name)
        if ".." in name:
            raise ProgramFileError(f"program name '{shown}' must not contain '..'", name)
        if name.startswith("."):
            raise ProgramFileError(f"program name '{shown}' must not start with '.'", name)
        bad = sorted({c for c in name if c in _FORBIDDEN_CHARS})
        if bad:
            listed = " ".join(repr(c) for c in bad)
            raise ProgramFileError(f"program name '{shown}' contains characters that are not "
                                   f"allowed in file names: {listed}", name)
        if name != name.strip():
            raise ProgramFileError(f"program name '{shown}' must not start or end with spaces",
                                   name)
        if name.endswith("."):
            # Windows drops a trailing dot, and "x." + ".txt" would hold "..".
            raise ProgramFileError(f"program name '{shown}' must not end with '.'", name)
        if not name.lower().endswith(".txt"):
            name += ".txt"
        size = len(name.encode("utf-8"))
        if size > MAX_NAME_BYTES:
            raise ProgramFileError(
                f"program name '{_shown(name)}' is too long: {size} bytes in UTF-8, at most "
                f"{MAX_NAME_BYTES} (.txt included; file names have at most {NAME_MAX_BYTES} "
                f"bytes and saving needs {_TEMP_EXTRA} more for its temporary file)", name)
        if name.split(".")[0].rstrip(" ").upper() in _WINDOWS_RESERVED:
            raise ProgramFileError(f"program name '{_shown(name)}' is reserved on Windows "
                                   f"(a device name)", name)
        try:
            resolved = (self.folder / name).resolve()
            root = self.folder.resolve()
        except (OSError, RuntimeError):   # RuntimeError: a symlink loop (Python < 3.13)
            raise ProgramFileError(f"program name '{_shown(name)}' cannot be resolved in "
                                   f"{self.folder} (a symlink loop?)", name) from None
        if resolved.parent != root:
            raise ProgramFileError(f"program name '{_shown(name)}' resolves outside the "
                                   f"programs folder {self.folder}", name)
        return name

    def path_of(self, name: str) -> Path:
        return self.folder / self.normalize(name)

    # ---- queries ---------------------------------------------------------------------
    def list(self) -> list[str]:
        """The program files in the folder, sorted by name (case-insensitive).

        Entries that cannot be examined (a symlink loop, a link out of the
        folder, no permission) are not programs of this folder and are skipped.
        """
        if not self._folder_exists():
            raise ProgramFileError(f"the programs folder {self.folder} does not exist")
        try:
            entries = list(self.folder.iterdir())
            root = self.folder.resolve()
        except (OSError, RuntimeError) as exc:
            reason = exc.strerror if isinstance(exc, OSError) else "a symlink loop"
            raise ProgramFileError(f"cannot list the programs folder {self.folder}: "
                                   f"{reason or exc}") from None
        names = []
        for p in entries:
            if not p.name.lower().endswith(".txt") or p.name.startswith("."):
                continue
            try:
                if p.is_file() and p.resolve().parent == root:
                    names.append(p.name)
            except (OSError, RuntimeError):
                continue
        return sorted(names, key=lambda n: (n.lower(), n))

    def exists(self, name: str) -> bool:
        return self.path_of(name).is_file()

    def is_open(self, name: str) -> bool:
        return self.normalize(name) in self._open

    # ---- locking ---------------------------------------------------------------------
    @contextlib.contextmanager
    def lock(self, *names: str, timeout_s: float = LOCK_TIMEOUT_S) -> Iterator[None]:
        """Hold the save lock of programs (every change of a program takes it).

        Waits up to ``timeout_s`` for another process's save; then a
        :class:`ProgramFileError`. Several names are locked in one order, so
        two callers locking the same pair cannot deadlock.
        """
        fnames = sorted({self.normalize(n) for n in names}, key=lambda f: (f.lower(), f))
        held: list[tuple[str, int]] = []
        try:
            for fname in fnames:
                # Where the file system ignores case, .A.txt.lock is .a.txt.lock:
                # flock on a second descriptor of it would wait for ourselves.
                if any(_same_lock(self.folder, fname, fd) for _, fd in held):
                    continue
                try:
                    fd = acquire_lock(self.folder, fname, timeout_s)
                except OSError as exc:
                    raise ProgramFileError(f"cannot lock {fname} for saving: "
                                           f"{exc.strerror or exc}", fname) from None
                if fd is None:
                    raise ProgramFileError(
                        f"{fname} is being saved by another program (its lock "
                        f".{fname}.lock is held for more than {timeout_s:g} s); try again",
                        fname)
                held.append((fname, fd))
            yield
        finally:
            for fname, fd in reversed(held):
                release_lock(self.folder, fname, fd)

    # ---- operations ------------------------------------------------------------------
    def new(self, name: str, text: str = "") -> OpenedProgram:
        """Create a program file (and the programs folder, not its parents); refuses a
        name that exists."""
        fname = self.normalize(name)
        path = self.folder / fname
        data = self._encode(fname, text, False)
        self._need_folder(fname, may_create=True)
        with self.lock(fname):
            fp = self._write(fname, path, data, clobber=False)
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
        except _NotRegular:
            raise ProgramFileError(f"{fname}: not a regular file", fname) from None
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
        here, and when the file on disk is not UTF-8. The check and the
        replace hold the program's lock, so a save by another process cannot
        come between them.
        """
        fname = self.normalize(name)
        path = self.folder / fname
        tracked = self._open.get(fname)
        expected = fingerprint or (tracked.fingerprint if tracked else None)
        bom = tracked.bom if tracked else False
        data = self._encode(fname, text, bom)
        self._need_folder(fname, may_create=self._create)
        with self.lock(fname):
            if not force:
                self._check_unchanged(fname, path, expected)
            fp = self._write(fname, path, data, clobber=True)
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
        except _NotRegular:
            raise ProgramFileError(f"{fname}: not a regular file; refusing to replace it",
                                   fname) from None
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
        data = self._encode(fname, text, False)
        self._need_folder(fname, may_create=self._create)
        with self.lock(fname):
            fp = self._write(fname, path, data, clobber=overwrite)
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
        with self.lock(src_name, dst_name):
            if dst.exists() and not self._same_file(src, dst):
                raise ProgramFileError(f"cannot rename {src_name} to {dst_name}: {dst_name} "
                                       f"already exists", dst_name)
            try:
                os.rename(src, dst)
            except FileNotFoundError:
                raise ProgramFileError(f"{src_name}: no such program in {self.folder}",
                                       src_name) from None
            except OSError as exc:
                raise ProgramFileError(f"cannot rename {src_name} to {dst_name}: "
                                       f"{exc.strerror or exc}", src_name) from None
            fsync_dir(self.folder)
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
        if not self._folder_exists():
            raise ProgramFileError(f"{fname}: no such program in {self.folder}", fname)
        with self.lock(fname):
            try:
                (self.folder / fname).unlink()
            except FileNotFoundError:
                raise ProgramFileError(f"{fname}: no such program in {self.folder}",
                                       fname) from None
            except OSError as exc:
                raise ProgramFileError(f"cannot delete {fname}: {exc.strerror or exc}",
                                       fname) from None
            fsync_dir(self.folder)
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

    def _temp_file(self, fname: str) -> tuple[int, Path]:
        """A new temp file beside the program; 0666 & ~umask like any new file."""
        flags = (os.O_WRONLY | os.O_CREAT | os.O_EXCL | getattr(os, "O_CLOEXEC", 0)
                 | getattr(os, "O_BINARY", 0))
        for _ in range(100):
            tmp = self.folder / f".{fname}.{secrets.token_hex(4)}.tmp"
            try:
                return os.open(tmp, flags, 0o666), tmp
            except FileExistsError:
                continue
        raise FileExistsError(f"no free temporary name for {fname}")

    def _write(self, fname: str, path: Path, data: bytes, *, clobber: bool) -> Fingerprint:
        """Atomic write: temp file in the folder, fsync, rename over, fsync the folder.

        The caller holds the lock of ``fname``.
        """
        try:
            mode: int | None = stat.S_IMODE(path.stat().st_mode)
        except OSError:
            mode = None   # a new file: the umask decides
        tmp = None
        try:
            fd, tmp = self._temp_file(fname)
            with open(fd, "wb") as f:
                if mode is not None and hasattr(os, "fchmod"):
                    os.fchmod(f.fileno(), mode)
                f.write(data)
                f.flush()
                os.fsync(f.fileno())
                # The replace keeps this inode: the fingerprint of what we wrote,
                # not of whatever another writer might put there afterwards.
                fp = Fingerprint.of(data, os.fstat(f.fileno()))
            if mode is not None and not hasattr(os, "fchmod"):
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
                    # No hard links here (FAT, some network file systems): the
                    # lock keeps our other processes out between check and replace.
                    if os.path.lexists(path):
                        raise ProgramFileError(f"{fname} already exists", fname) from None
                    os.replace(tmp, path)
                    tmp = None
                if tmp is not None:
                    os.unlink(tmp)
            tmp = None
            fsync_dir(self.folder)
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
