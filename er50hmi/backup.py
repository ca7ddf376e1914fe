"""Backup and restore of a cell: the cell folder and the programs folder in one archive.

Owns the archive format and the two operations on it, for ``er50hmi backup|restore``
and the Settings page's Backup box (no Qt here).

The archive is a ``.tar.gz`` (stdlib :mod:`tarfile`) holding, as regular files only:

- ``manifest.json``: ``format`` (:data:`FORMAT`), ``robot`` (the robot file's
  ``robot.name``), ``created`` (UTC, ISO 8601) and ``files``: every other member
  with its ``size`` and ``sha256``;
- ``cell/<name>``: the cell folder's own files (``frames.toml``, ``cell.toml``,
  ``hmi.ini``, users, their ``.bak`` and ``.corrupt`` copies), not its hidden
  lock and temp files, the ``recovery/`` folder or archives;
- ``programs/<name>.txt``: the programs.

:func:`create_backup` writes the archive to a temp file beside ``out_path``, fsyncs
it and renames it over (``os.replace``): a crash or an error leaves the previous
file at ``out_path`` (or none), never half an archive.

:func:`restore_backup` reads and checks the whole archive before anything is
touched: a damaged archive (not gzip/tar, cut short, a member missing or
differing from its sha256, no manifest), one of another robot model, one with a
member that is not a plain file of the layout above (absolute, ``..``, links,
devices, folders: nothing is ever written outside the two folders) or one over
the size limits is refused with a :class:`BackupError` naming the archive and
the reason. Then the files go to a temp folder inside each target folder, the
current state is saved as a **pre-restore archive** next to the cell folder
(``<cell folder>.pre-restore-<UTC time>.tar.gz``: a restore is itself undone by
restoring that), and only then are the files moved over the current ones. The
cell folder then holds exactly the archive's files (those it did not have are
removed: they are in the pre-restore archive); programs are added or replaced,
never removed. What changed is returned; the HMI and the motion process read
the files at their start, so a restart applies them.
"""

from __future__ import annotations

import contextlib
import hashlib
import io
import json
import os
import re
import secrets
import shutil
import stat
import tarfile
import tempfile
import zlib
from dataclasses import dataclass, field
from datetime import UTC, datetime
from pathlib import Path
from typing import TYPE_CHECKING

from er50hmi.atomicfile import fsync_dir

if TYPE_CHECKING:
    from er50hmi.kinematics import Robot

FORMAT = 1
MANIFEST = "manifest.json"
CELL_PREFIX = "cell/"
PROGRAMS_PREFIX = "programs/"
# Far above any real cell (frames, cell.toml and hmi.ini are KiB, programs tens of KiB):
# an archive over these is not one of ours and is not unpacked into memory.
MAX_ARCHIVE_BYTES = 64 << 20
MAX_FILE_BYTES = 16 << 20
MAX_TOTAL_BYTES = 128 << 20
MAX_MEMBERS = 2000
PRE_RESTORE_INFIX = ".pre-restore-"
# A member name: one plain file name, no path separator, no control characters.
_PLAIN_NAME = re.compile(r"[^/\\\x00-\x1f\x7f]{1,240}")
# What of the cell folder is not the cell's state: its recovery folder (editor
# autosaves), lock and temp files (hidden) and archives (backups kept there).
_ARCHIVE_SUFFIXES = (".tar.gz", ".tgz")


class BackupError(Exception):
    """A backup that cannot be written or an archive that is refused; the message
    names the archive (or folder) and why."""


@dataclass(frozen=True)
class BackupResult:
    path: Path
    files: tuple[str, ...]          # the members besides the manifest
    robot: str


@dataclass(frozen=True)
class RestoreResult:
    archive: Path
    created: str                    # the archive's creation time (its manifest)
    changed: tuple[str, ...]        # "cell/frames.toml", ...: replaced by other bytes
    added: tuple[str, ...]          # there was no such file before
    removed: tuple[str, ...]        # cell-folder files the archive did not have
    pre_restore: Path | None        # the archive of the state before (None: nothing to keep)
    unchanged: tuple[str, ...] = field(default=())

    @property
    def touched(self) -> tuple[str, ...]:
        return (*self.changed, *self.added, *self.removed)


# ---- what is backed up -------------------------------------------------------------
def _is_cell_file(name: str) -> bool:
    # "*.lock": QSettings' lock file of hmi.ini, there only while it writes.
    return (not name.startswith(".") and not name.endswith((".tmp", ".lock"))
            and not name.endswith(_ARCHIVE_SUFFIXES) and PRE_RESTORE_INFIX not in name)


def _regular_files(folder: Path, keep: object) -> list[Path]:
    try:
        entries = sorted(os.listdir(folder))
    except FileNotFoundError:
        return []
    except OSError as exc:
        raise BackupError(f"cannot read the folder {folder}: {exc.strerror or exc}") from None
    out = []
    for entry in entries:
        if not keep(entry):  # type: ignore[operator]
            continue
        p = folder / entry
        try:
            st = os.lstat(p)
        except OSError:
            continue
        if stat.S_ISREG(st.st_mode):   # never follow a link out of the folder
            out.append(p)
    return out


def _is_program(name: str) -> bool:
    return name.lower().endswith(".txt") and not name.startswith(".")


def collect(cell_dir: Path, programs_dir: Path) -> dict[str, Path]:
    """Member name -> file, for everything a backup of these folders holds."""
    members = {CELL_PREFIX + p.name: p for p in _regular_files(cell_dir, _is_cell_file)}
    members.update({PROGRAMS_PREFIX + p.name: p
                    for p in _regular_files(programs_dir, _is_program)})
    return members


def _read_limited(path: Path) -> bytes:
    with open(path, "rb") as f:
        data = f.read(MAX_FILE_BYTES + 1)
    if len(data) > MAX_FILE_BYTES:
        raise BackupError(f"{path} is over {MAX_FILE_BYTES >> 20} MiB: not a cell file; "
                          "move it out of the folder")
    return data


def _sha(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()


# ---- backup ------------------------------------------------------------------------
def create_backup(cell_dir: str | os.PathLike[str], programs_dir: str | os.PathLike[str],
                  out_path: str | os.PathLike[str],
                  robot: Robot | str | None = None) -> BackupResult:
    """Write the archive of both folders to ``out_path`` atomically (see the module).

    ``robot``: the robot the cell is for (its ``model.name``, or the name itself;
    default: the shipped robot file's)."""
    cell, programs, out = Path(cell_dir), Path(programs_dir), Path(out_path)
    model = _model_name(robot)
    contents: dict[str, tuple[bytes, int]] = {}
    for member, path in collect(cell, programs).items():
        try:
            contents[member] = (_read_limited(path), stat.S_IMODE(os.stat(path).st_mode))
        except OSError as exc:
            raise BackupError(f"cannot read {path}: {exc.strerror or exc}; no backup "
                              "was written") from None
    manifest = {
        "format": FORMAT,
        "robot": model,
        "created": datetime.now(UTC).isoformat(timespec="seconds"),
        "files": [{"name": m, "size": len(d), "sha256": _sha(d)}
                  for m, (d, _mode) in contents.items()],
    }
    mdata = (json.dumps(manifest, indent=2, ensure_ascii=False) + "\n").encode("utf-8")
    folder = out.parent if str(out.parent) else Path(".")
    if not folder.is_dir():
        raise BackupError(f"cannot write {out}: the folder {folder} does not exist")
    tmp = folder / f".{out.name}.{secrets.token_hex(4)}.tmp"
    try:
        fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL | getattr(os, "O_CLOEXEC", 0),
                     0o600)   # a backup holds the users' PIN hashes: owner only
        with open(fd, "wb") as f:
            with tarfile.open(fileobj=f, mode="w:gz") as tar:
                _add(tar, MANIFEST, mdata, 0o644)
                for member, (data, mode) in contents.items():
                    _add(tar, member, data, mode)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, out)
        fsync_dir(folder)
    except OSError as exc:
        raise BackupError(f"cannot write {out}: {exc.strerror or exc}; no backup was "
                          "written") from None
    finally:
        with contextlib.suppress(OSError):
            os.unlink(tmp)   # gone after the replace; a failed write's leftover otherwise
    return BackupResult(out, tuple(contents), model)


def _model_name(robot: Robot | str | None) -> str:
    if isinstance(robot, str):
        return robot
    if robot is None:
        from er50hmi.kinematics import load_robot

        robot = load_robot()
    return robot.model.name


def _add(tar: tarfile.TarFile, name: str, data: bytes, mode: int) -> None:
    info = tarfile.TarInfo(name)
    info.size = len(data)
    info.mode = mode & 0o666
    info.mtime = int(datetime.now(UTC).timestamp())
    tar.addfile(info, io.BytesIO(data))


# ---- restore -----------------------------------------------------------------------
@dataclass(frozen=True)
class _Checked:
    created: str
    files: dict[str, tuple[bytes, int]]   # member -> (bytes, mode)


def _member_problem(info: tarfile.TarInfo) -> str:
    name = info.name
    shown = repr(name) if len(name) <= 120 else repr(name[:100]) + "..."
    if info.issym() or info.islnk():
        return f"member {shown} is a link (to {info.linkname!r})"
    if not info.isfile():
        return f"member {shown} is not a plain file (a folder, device or FIFO)"
    if name.startswith("/") or name.startswith("\\") or re.match(r"[A-Za-z]:", name):
        return f"member {shown} has an absolute path"
    if ".." in name.replace("\\", "/").split("/"):
        return f"member {shown} leads out of the folder ('..')"
    if name == MANIFEST:
        return ""
    for prefix in (CELL_PREFIX, PROGRAMS_PREFIX):
        if name.startswith(prefix):
            rest = name[len(prefix):]
            if not _PLAIN_NAME.fullmatch(rest) or rest.startswith("."):
                return f"member {shown} is not a plain file name under {prefix}"
            if prefix == PROGRAMS_PREFIX and not _is_program(rest):
                return f"member {shown} is not a program (.txt)"
            return ""
    return f"member {shown} is neither the manifest nor under {CELL_PREFIX} or " \
           f"{PROGRAMS_PREFIX}"


def check_archive(archive: str | os.PathLike[str], robot: Robot | str) -> _Checked:
    """Read and check the whole archive in memory; :class:`BackupError` if refused."""
    path = Path(archive)
    model = _model_name(robot)

    def refuse(why: str) -> BackupError:
        return BackupError(f"{path}: {why}; nothing was restored")

    try:
        size = os.stat(path).st_size
    except OSError as exc:
        raise refuse(f"cannot read it ({exc.strerror or exc})") from None
    if size > MAX_ARCHIVE_BYTES:
        raise refuse(f"{size} bytes is over the {MAX_ARCHIVE_BYTES >> 20} MiB a cell "
                     "backup can be")
    raw: dict[str, tuple[bytes, int]] = {}
    total = 0
    try:
        with tarfile.open(path, mode="r:gz") as tar:
            for count, info in enumerate(tar, start=1):
                if count > MAX_MEMBERS:
                    raise refuse(f"more than {MAX_MEMBERS} members")
                why = _member_problem(info)
                if why:
                    raise refuse(why)
                if info.size > MAX_FILE_BYTES:
                    raise refuse(f"member {info.name!r} is over {MAX_FILE_BYTES >> 20} MiB")
                total += info.size
                if total > MAX_TOTAL_BYTES:
                    raise refuse(f"its files are over {MAX_TOTAL_BYTES >> 20} MiB")
                if info.name in raw:
                    raise refuse(f"member {info.name!r} is there twice")
                f = tar.extractfile(info)
                if f is None:
                    raise refuse(f"member {info.name!r} cannot be read")
                raw[info.name] = (f.read(), info.mode)
    except BackupError:
        raise
    except (tarfile.TarError, EOFError, zlib.error, OSError) as exc:
        raise refuse(f"damaged: not a complete .tar.gz ({type(exc).__name__}: {exc})") from None
    if MANIFEST not in raw:
        raise refuse(f"damaged or not a cell backup: no {MANIFEST}")
    try:
        manifest = json.loads(raw.pop(MANIFEST)[0].decode("utf-8"))
    except (UnicodeDecodeError, ValueError) as exc:
        raise refuse(f"damaged: {MANIFEST} is not JSON ({exc})") from None
    if not isinstance(manifest, dict):
        raise refuse(f"damaged: {MANIFEST} is not a JSON object")
    if manifest.get("format") != FORMAT:
        raise refuse(f"{MANIFEST}: format {manifest.get('format')!r} is not {FORMAT} "
                     "(made by another version of er50hmi)")
    if manifest.get("robot") != model:
        raise refuse(f"it is a backup of a {manifest.get('robot')!r} cell, this robot is "
                     f"{model!r}")
    listed = manifest.get("files")
    if not isinstance(listed, list):
        raise refuse(f"damaged: {MANIFEST} has no file list")
    expected: dict[str, str] = {}
    for i, entry in enumerate(listed):
        if not (isinstance(entry, dict) and isinstance(entry.get("name"), str)
                and isinstance(entry.get("sha256"), str)):
            raise refuse(f"damaged: {MANIFEST} files[{i}] is not a name and a sha256")
        expected[entry["name"]] = entry["sha256"]
    for name, sha in expected.items():
        if name not in raw:
            raise refuse(f"damaged: {name} is in the manifest but not in the archive")
        if _sha(raw[name][0]) != sha:
            raise refuse(f"damaged: {name} does not match its sha256 in the manifest")
    extra = sorted(set(raw) - set(expected))
    if extra:
        raise refuse(f"damaged: {extra[0]} is in the archive but not in the manifest")
    return _Checked(str(manifest.get("created", "")), raw)


def _target(member: str, cell: Path, programs: Path) -> Path:
    if member.startswith(CELL_PREFIX):
        return cell / member[len(CELL_PREFIX):]
    return programs / member[len(PROGRAMS_PREFIX):]


def _current(path: Path) -> bytes | None:
    try:
        return path.read_bytes() if path.is_file() and not path.is_symlink() else None
    except OSError:
        return None


def restore_backup(archive: str | os.PathLike[str], cell_dir: str | os.PathLike[str],
                   programs_dir: str | os.PathLike[str], robot: Robot | str) -> RestoreResult:
    """Replace the folders' files by the archive's (see the module); :class:`BackupError`
    when refused, with nothing changed."""
    path, cell, programs = Path(archive), Path(cell_dir), Path(programs_dir)
    checked = check_archive(path, robot)
    for folder in (cell, programs):
        if folder.exists() and not folder.is_dir():
            raise BackupError(f"{path}: {folder} is not a folder; nothing was restored")
        if not folder.exists() and not folder.parent.is_dir():
            raise BackupError(f"{path}: cannot restore into {folder}: the folder "
                              f"{folder.parent} does not exist; nothing was restored")
    # What changes, compared before anything is written.
    changed, added, unchanged = [], [], []
    for member, (data, _mode) in checked.files.items():
        now = _current(_target(member, cell, programs))
        (added if now is None else unchanged if now == data else changed).append(member)
    removed = [m for m in collect(cell, programs) if m.startswith(CELL_PREFIX)
               and m not in checked.files]
    pre: Path | None = None
    if changed or removed:
        stamp = datetime.now(UTC).strftime("%Y%m%d-%H%M%S")
        base = cell.resolve()   # "--cell-dir ." still puts it beside the folder
        pre = base.parent / f"{base.name}{PRE_RESTORE_INFIX}{stamp}.tar.gz"
        n = 1
        while pre.exists():   # two restores in one second: never replace an older one
            n += 1
            pre = base.parent / f"{base.name}{PRE_RESTORE_INFIX}{stamp}-{n}.tar.gz"
        try:
            create_backup(cell, programs, pre, robot)
        except BackupError as exc:
            raise BackupError(f"{path}: the current state could not be kept first ({exc}); "
                              "nothing was restored") from None
    staging: list[Path] = []
    try:
        for folder in (cell, programs):
            folder.mkdir(exist_ok=True)
            staging.append(Path(tempfile.mkdtemp(prefix=".restore-", dir=folder)))
        staged: list[tuple[Path, Path]] = []
        for member in (*changed, *added):
            data, mode = checked.files[member]
            target = _target(member, cell, programs)
            tmp = (staging[0] if member.startswith(CELL_PREFIX) else staging[1]) / target.name
            with open(tmp, "wb") as f:
                f.write(data)
                f.flush()
                os.fsync(f.fileno())
            os.chmod(tmp, (mode & 0o666) or 0o600)
            staged.append((tmp, target))
        # Everything is checked and on disk: only now the current files are replaced.
        for tmp, target in staged:
            os.replace(tmp, target)
        for member in removed:
            with contextlib.suppress(FileNotFoundError):
                os.unlink(_target(member, cell, programs))
        for folder in (cell, programs):
            fsync_dir(folder)
    except OSError as exc:
        raise BackupError(f"{path}: restoring failed ({exc.strerror or exc}); the state "
                          f"before is in {pre}" if pre else
                          f"{path}: restoring failed ({exc.strerror or exc})") from None
    finally:
        for folder in staging:
            shutil.rmtree(folder, ignore_errors=True)
    return RestoreResult(path, checked.created, tuple(changed), tuple(added), tuple(removed),
                         pre, tuple(unchanged))
