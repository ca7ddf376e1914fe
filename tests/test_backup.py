"""Backup and restore of a cell (er50hmi/backup.py): round trip and every refusal, on
real folders and real archives."""

from __future__ import annotations

import hashlib
import io
import json
import tarfile
from pathlib import Path

import pytest

from er50hmi import backup
from er50hmi.backup import BackupError, create_backup, restore_backup

ROBOT = "EFORT ER50"


def _cell(tmp_path: Path) -> tuple[Path, Path]:
    cell = tmp_path / "cell"
    programs = tmp_path / "programs"
    cell.mkdir()
    programs.mkdir()
    (cell / "frames.toml").write_text("format = 1\n# end of frames.toml\n")
    (cell / "frames.toml.bak").write_text("format = 1\n# old\n# end of frames.toml\n")
    (cell / "cell.toml").write_text("bus = \"sim\"\n")
    (cell / "hmi.ini").write_text("[General]\nlanguage=en\n")
    (cell / ".frames.toml.lock").write_text("")       # not state: left out
    (cell / "hmi.ini.lock").write_text("")            # QSettings' lock: left out
    (cell / "recovery").mkdir()                       # editor autosaves: left out
    (programs / "pick.txt").write_text("MoveJ home;\n")
    (programs / "notes.md").write_text("not a program\n")
    return cell, programs


def _snapshot(*folders: Path) -> dict[str, bytes]:
    return {str(p.relative_to(f.parent)): p.read_bytes()
            for f in folders for p in sorted(f.rglob("*")) if p.is_file()}


def _tar(path: Path, members: list[tuple[tarfile.TarInfo, bytes]]) -> Path:
    with tarfile.open(path, "w:gz") as tar:
        for info, data in members:
            info.size = len(data) if info.isfile() else 0
            tar.addfile(info, io.BytesIO(data) if info.isfile() else None)
    return path


def _manifest(files: dict[str, bytes], robot: str = ROBOT) -> bytes:
    return json.dumps({"format": 1, "robot": robot, "created": "2026-01-01T00:00:00+00:00",
                       "files": [{"name": n, "size": len(d),
                                  "sha256": hashlib.sha256(d).hexdigest()}
                                 for n, d in files.items()]}).encode()


def _archive(tmp_path: Path, files: dict[str, bytes], *, manifest: bytes | None = None,
             extra: list[tarfile.TarInfo] = ()) -> Path:  # type: ignore[assignment]
    members = [(tarfile.TarInfo("manifest.json"), manifest or _manifest(files))]
    members += [(tarfile.TarInfo(n), d) for n, d in files.items()]
    members += [(info, b"") for info in extra]
    return _tar(tmp_path / "crafted.tar.gz", members)


def test_round_trip_restores_every_file_and_keeps_the_state_before(tmp_path: Path) -> None:
    cell, programs = _cell(tmp_path)
    out = tmp_path / "backup.tar.gz"
    res = create_backup(cell, programs, out, ROBOT)
    assert set(res.files) == {"cell/frames.toml", "cell/frames.toml.bak", "cell/cell.toml",
                              "cell/hmi.ini", "programs/pick.txt"}
    with tarfile.open(out) as tar:
        manifest = json.loads(tar.extractfile("manifest.json").read())  # type: ignore[union-attr]
    assert manifest["robot"] == ROBOT and manifest["format"] == 1
    before = _snapshot(cell, programs)

    (cell / "frames.toml").write_text("changed\n")
    (cell / "users.toml").write_text("new since the backup\n")
    (programs / "pick.txt").write_text("MoveJ other;\n")
    (cell / "cell.toml").unlink()
    res2 = restore_backup(out, cell, programs, ROBOT)

    assert set(res2.changed) == {"cell/frames.toml", "programs/pick.txt"}
    assert res2.added == ("cell/cell.toml",)
    assert res2.removed == ("cell/users.toml",)
    after = _snapshot(cell, programs)
    for key in ("cell/frames.toml", "cell/cell.toml", "programs/pick.txt", "cell/hmi.ini"):
        assert after[key] == before[key]
    assert "cell/users.toml" not in after
    # The state before the restore is an archive next to the cell folder, restorable.
    assert res2.pre_restore is not None and res2.pre_restore.parent == tmp_path
    with tarfile.open(res2.pre_restore) as tar:
        assert tar.extractfile("cell/users.toml").read() == b"new since the backup\n"  # type: ignore[union-attr]
    assert not list(cell.glob(".restore-*")) and not list(programs.glob(".restore-*"))


def _refused(archive: Path, cell: Path, programs: Path, *words: str) -> None:
    before = _snapshot(cell, programs)
    with pytest.raises(BackupError) as exc:
        restore_backup(archive, cell, programs, ROBOT)
    msg = str(exc.value)
    assert str(archive) in msg and "nothing was restored" in msg
    for w in words:
        assert w in msg
    assert _snapshot(cell, programs) == before
    assert not list(archive.parent.glob("*.pre-restore-*"))


def test_a_damaged_archive_is_refused_and_nothing_changes(tmp_path: Path) -> None:
    cell, programs = _cell(tmp_path)
    out = tmp_path / "backup.tar.gz"
    create_backup(cell, programs, out, ROBOT)
    (cell / "frames.toml").write_text("current\n")
    cut = tmp_path / "cut.tar.gz"
    cut.write_bytes(out.read_bytes()[: out.stat().st_size // 2])
    _refused(cut, cell, programs, "damaged")
    junk = tmp_path / "junk.tar.gz"
    junk.write_bytes(b"this is not a gzip file at all")
    _refused(junk, cell, programs, "damaged")


def test_missing_manifest_and_sha_mismatch_are_refused(tmp_path: Path) -> None:
    cell, programs = _cell(tmp_path)
    no_manifest = _tar(tmp_path / "nomanifest.tar.gz",
                       [(tarfile.TarInfo("cell/frames.toml"), b"x")])
    _refused(no_manifest, cell, programs, "manifest.json")
    good = {"cell/frames.toml": b"format = 1\n"}
    bad_sha = _archive(tmp_path, {"cell/frames.toml": b"tampered\n"},
                       manifest=_manifest(good))
    _refused(bad_sha, cell, programs, "cell/frames.toml", "sha256")


def test_an_archive_of_another_robot_model_is_refused(tmp_path: Path) -> None:
    cell, programs = _cell(tmp_path)
    out = tmp_path / "other.tar.gz"
    create_backup(cell, programs, out, "ACME R2000")
    (cell / "frames.toml").write_text("current\n")
    _refused(out, cell, programs, "'ACME R2000'", ROBOT)


@pytest.mark.parametrize("member", ["cell/../../evil.txt", "programs/../x.txt",
                                    "/etc/evil", "../evil"])
def test_a_member_leaving_the_folders_is_refused(tmp_path: Path, member: str) -> None:
    cell, programs = _cell(tmp_path)
    files = {"cell/frames.toml": b"a\n", member: b"evil\n"}
    _refused(_archive(tmp_path, files), cell, programs, repr(member))
    assert not (tmp_path / "evil.txt").exists() and not (tmp_path / "x.txt").exists()


def test_link_and_device_members_are_refused(tmp_path: Path) -> None:
    cell, programs = _cell(tmp_path)
    link = tarfile.TarInfo("cell/frames.toml")
    link.type = tarfile.SYMTYPE
    link.linkname = "/etc/passwd"
    _refused(_archive(tmp_path, {}, extra=[link]), cell, programs, "link", "/etc/passwd")
    hard = tarfile.TarInfo("programs/a.txt")
    hard.type = tarfile.LNKTYPE
    hard.linkname = "cell/frames.toml"
    _refused(_archive(tmp_path, {}, extra=[hard]), cell, programs, "link")
    dev = tarfile.TarInfo("cell/null")
    dev.type = tarfile.CHRTYPE
    _refused(_archive(tmp_path, {}, extra=[dev]), cell, programs, "not a plain file")


def test_too_large_is_refused(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    cell, programs = _cell(tmp_path)
    out = tmp_path / "backup.tar.gz"
    create_backup(cell, programs, out, ROBOT)
    monkeypatch.setattr(backup, "MAX_FILE_BYTES", 4)
    _refused(out, cell, programs, "over")
    monkeypatch.setattr(backup, "MAX_ARCHIVE_BYTES", 10)
    _refused(out, cell, programs, "bytes is over")


def test_a_backup_killed_while_writing_leaves_no_half_archive(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    cell, programs = _cell(tmp_path)
    out = tmp_path / "backup.tar.gz"
    create_backup(cell, programs, out, ROBOT)
    good = out.read_bytes()
    real_add = tarfile.TarFile.addfile
    calls = {"n": 0}

    def dying_add(self: tarfile.TarFile, *args: object, **kwargs: object) -> None:
        calls["n"] += 1
        if calls["n"] == 3:
            raise KeyboardInterrupt   # the process is stopped in the middle of the write
        real_add(self, *args, **kwargs)  # type: ignore[arg-type]

    monkeypatch.setattr(tarfile.TarFile, "addfile", dying_add)
    (programs / "new.txt").write_text("MoveJ new;\n")
    with pytest.raises(KeyboardInterrupt):
        create_backup(cell, programs, out, ROBOT)
    assert out.read_bytes() == good          # the previous archive, whole
    assert [p.name for p in tmp_path.iterdir() if p.name.endswith(".tmp")] == []
    fresh = tmp_path / "fresh.tar.gz"
    calls["n"] = 0
    with pytest.raises(KeyboardInterrupt):
        create_backup(cell, programs, fresh, ROBOT)
    assert not fresh.exists()


def test_backup_into_a_missing_folder_says_so(tmp_path: Path) -> None:
    cell, programs = _cell(tmp_path)
    with pytest.raises(BackupError, match="does not exist"):
        create_backup(cell, programs, tmp_path / "nope" / "b.tar.gz", ROBOT)


def test_restore_onto_a_fresh_pc_creates_the_folders(tmp_path: Path) -> None:
    cell, programs = _cell(tmp_path)
    out = tmp_path / "backup.tar.gz"
    create_backup(cell, programs, out, ROBOT)
    new_cell, new_programs = tmp_path / "pc2-cell", tmp_path / "pc2-programs"
    res = restore_backup(out, new_cell, new_programs, ROBOT)
    assert res.pre_restore is None and not res.changed   # nothing was there to keep
    assert (new_cell / "frames.toml").read_bytes() == (cell / "frames.toml").read_bytes()
    assert (new_programs / "pick.txt").read_text() == "MoveJ home;\n"
    with pytest.raises(BackupError, match="does not exist"):
        restore_backup(out, tmp_path / "no" / "cell", new_programs, ROBOT)


def test_two_restores_keep_two_pre_restore_archives(tmp_path: Path) -> None:
    cell, programs = _cell(tmp_path)
    out = tmp_path / "backup.tar.gz"
    create_backup(cell, programs, out, ROBOT)
    (cell / "frames.toml").write_text("first\n")
    first = restore_backup(out, cell, programs, ROBOT).pre_restore
    (cell / "frames.toml").write_text("second\n")
    second = restore_backup(out, cell, programs, ROBOT).pre_restore
    assert first is not None and second is not None and first != second
    for archive, text in ((first, b"first\n"), (second, b"second\n")):
        with tarfile.open(archive) as tar:
            assert tar.extractfile("cell/frames.toml").read() == text  # type: ignore[union-attr]
    # A restore of what is already there changes nothing and keeps no archive.
    again = restore_backup(out, cell, programs, ROBOT)
    assert not again.touched and again.pre_restore is None
