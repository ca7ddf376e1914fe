"""Tests for er50hmi.motion.shm: the seqlock snapshot channel across processes."""

from __future__ import annotations

import mmap
import multiprocessing
import os
import platform
import subprocess
import sys
import textwrap
import time
import uuid
from collections.abc import Iterator
from dataclasses import dataclass
from multiprocessing import shared_memory
from pathlib import Path

import pytest

from er50hmi.motion.shm import SnapshotReader, SnapshotTornError, SnapshotWriter

DEV_SHM = Path("/dev/shm")
HEADER = 64  # payload offset in the segment layout
X86 = platform.machine().lower() in ("x86_64", "amd64")


@dataclass(frozen=True)
class _Status:
    cycle: int
    joints: tuple[float, ...]
    mode: str


def _name() -> str:
    return f"er50t_{os.getpid()}_{uuid.uuid4().hex[:10]}"


def _segment_exists(name: str) -> bool:
    return (DEV_SHM / name).exists()


@pytest.fixture
def no_leaks() -> Iterator[list[str]]:
    """Collects segment names; fails if any is left in /dev/shm or a child still runs."""
    names: list[str] = []
    yield names
    children = multiprocessing.active_children()
    for child in children:
        child.kill()
        child.join(5)
    assert not children, f"child processes left running: {children}"
    if DEV_SHM.is_dir():
        leaked = [n for n in names if _segment_exists(n)]
        assert not leaked, f"shared memory segments leaked: {leaked}"


def test_round_trip_in_process(no_leaks: list[str]) -> None:
    with SnapshotWriter(None, 4096) as writer:
        no_leaks.append(writer.name)
        with SnapshotReader(writer.name) as reader:
            assert reader.read() is None
            assert reader.read_obj() is None
            assert reader.capacity == 4096

            writer.publish(b"first")
            assert reader.read() == b"first"
            writer.publish(bytearray(b"second, longer"))
            assert reader.read() == b"second, longer"
            writer.publish(memoryview(b"x" * 4096))
            assert reader.read() == b"x" * 4096
            writer.publish(b"")
            assert reader.read() == b""
            assert writer.publishes == reader.sequence == 4

            status = _Status(7, (0.0, -90.0, 180.0, 0.0, 90.0, 0.0), "AUTO")
            writer.publish_obj(status)
            got = reader.read_obj()
            assert got == status
            # Unchanged snapshot: no new unpickling, the same immutable object.
            assert reader.read_obj() is got
            writer.publish_obj(_Status(8, status.joints, "AUTO"))
            assert reader.read_obj().cycle == 8
            assert reader.retries == 0
    assert not _segment_exists(writer.name)


def test_reader_before_first_publish_gets_none(no_leaks: list[str]) -> None:
    name = _name()
    no_leaks.append(name)
    with SnapshotWriter(name, 128) as writer, SnapshotReader(name) as reader:
        assert writer.name == name
        assert reader.read() is None
        assert reader.sequence == 0


def test_oversize_payload_names_both_sizes(no_leaks: list[str]) -> None:
    with SnapshotWriter(None, 4096) as writer, SnapshotReader(writer.name) as reader:
        no_leaks.append(writer.name)
        writer.publish(b"kept")
        with pytest.raises(ValueError, match=r"4097 bytes.*capacity of 4096 bytes"):
            writer.publish(b"\0" * 4097)
        assert reader.read() == b"kept"  # a refused publish leaves the old snapshot


def test_attach_errors_are_clear(no_leaks: list[str]) -> None:
    with pytest.raises(FileNotFoundError):
        SnapshotReader(_name())
    raw = shared_memory.SharedMemory(name=_name(), create=True, size=4096)
    no_leaks.append(raw.name)
    try:
        with pytest.raises(ValueError, match="not an er50hmi snapshot channel"):
            SnapshotReader(raw.name)
    finally:
        raw.close()
        raw.unlink()
    with pytest.raises(ValueError, match="capacity"):
        SnapshotWriter(None, 0)


def test_writer_stuck_mid_publish_gives_stale_copy_or_clear_error(no_leaks: list[str]) -> None:
    with SnapshotWriter(None, 64) as writer:
        no_leaks.append(writer.name)
        fresh = SnapshotReader(writer.name, max_tries=10)
        seasoned = SnapshotReader(writer.name, max_tries=10)
        try:
            writer.publish(b"good")
            assert seasoned.read() == b"good"
            # Freeze the writer half-way: counter odd, as if descheduled inside publish().
            writer._hdr[2] += 1
            assert seasoned.read() == b"good"
            assert seasoned.stale_reads == 1
            with pytest.raises(SnapshotTornError, match="10 tries"):
                fresh.read()
        finally:
            fresh.close()
            seasoned.close()


def test_close_and_unlink_are_idempotent_and_readers_outlive_unlink(
    no_leaks: list[str],
) -> None:
    writer = SnapshotWriter(None, 256)
    no_leaks.append(writer.name)
    reader = SnapshotReader(writer.name)
    writer.publish(b"last words")
    writer.close()
    writer.close()
    writer.unlink()
    writer.unlink()
    assert not _segment_exists(writer.name)
    # POSIX keeps the memory while a mapping exists; the reader sees the last snapshot.
    assert reader.read() == b"last words"
    reader.close()
    reader.close()
    with pytest.raises(ValueError, match="closed"):
        writer.publish(b"late")


# -- across processes -------------------------------------------------------

_LENGTHS = [1024 + 12 * k for k in range(256)]  # 1 KiB .. ~4 KiB, so length races too


def _writer_main(name: str, ready: object, stop: object, counts: object) -> None:
    """Spawned writer: snapshot k is len _LENGTHS[k % 256], every byte == k % 256."""
    payloads = [bytes([k]) * _LENGTHS[k] for k in range(256)]
    with SnapshotWriter(name, max(_LENGTHS)) as writer:
        ready.set()  # type: ignore[attr-defined]
        k = 0
        while True:
            writer.publish(payloads[k & 0xFF])
            k += 1
            # mp.Event.is_set() takes a lock; checking it every publish would
            # slow the writer and make races rarer.
            if k & 0x3F == 0 and stop.is_set():  # type: ignore[attr-defined]
                break
        counts.put(writer.publishes)  # type: ignore[attr-defined]


def test_spawned_writer_at_full_rate_never_yields_a_torn_read(no_leaks: list[str]) -> None:
    ctx = multiprocessing.get_context("spawn")
    name = _name()
    no_leaks.append(name)
    ready, stop, counts = ctx.Event(), ctx.Event(), ctx.Queue()
    proc = ctx.Process(target=_writer_main, args=(name, ready, stop, counts), daemon=True)
    proc.start()
    try:
        assert ready.wait(30), "writer process did not start"
        reader = SnapshotReader(name)
        # A second, naive view of the same bytes: what a reader without the
        # seqlock would see. It shows the test really races the writer.
        fd = os.open(DEV_SHM / name, os.O_RDONLY)
        naive = mmap.mmap(fd, 0, prot=mmap.PROT_READ)
        os.close(fd)
        try:
            reads = distinct = naive_torn = refused = 0
            last_first = -1
            deadline = time.monotonic() + 30.0
            while (reads < 20_000 or distinct < 200) and time.monotonic() < deadline:
                try:
                    data = reader.read()
                except SnapshotTornError:
                    # Before the first good copy, a writer that is mid-publish on
                    # every try is refused loudly; never a torn read.
                    refused += 1
                    continue
                if data is None:
                    continue
                reads += 1
                k = data[0]
                assert len(data) == _LENGTHS[k], f"torn read: length {len(data)} for byte {k}"
                assert data.count(data[:1]) == len(data), f"torn read: mixed bytes at read {reads}"
                if k != last_first:
                    distinct += 1
                    last_first = k
                if reads % 8 == 0:
                    raw = naive[HEADER : HEADER + 1024]
                    naive_torn += raw.count(raw[:1]) != len(raw)
        finally:
            naive.close()
        retries, crc_bad, stale = reader.retries, reader.crc_mismatches, reader.stale_reads
        reader.close()
    finally:
        stop.set()
        proc.join(30)
        if proc.is_alive():
            proc.kill()
            proc.join(5)
    assert proc.exitcode == 0
    publishes = counts.get(timeout=10)
    counts.close()
    counts.join_thread()

    print(
        f"\nseqlock race: {reads} reads, {distinct} changes seen, {publishes} publishes, "
        f"{retries} retries, {crc_bad} CRC rejects, {stale} stale, {refused} refused, "
        f"naive unguarded copies torn: {naive_torn}"
    )
    assert reads >= 20_000
    # Proof that the reads really raced a live writer, or the test proves nothing.
    assert distinct >= 200 and retries > 0
    if X86:
        # TSO: the sequence check alone must catch every tear; the CRC is for ARM.
        assert crc_bad == 0
    assert not _segment_exists(name), "writer process did not unlink its segment"


_OTHER_PROCESS_READER = textwrap.dedent(
    """
    import sys
    from er50hmi.motion.shm import SnapshotReader
    with SnapshotReader(sys.argv[1]) as reader:
        print(reader.read().decode())
    """
)


def _spawned_reader(name: str, out: object) -> None:
    with SnapshotReader(name) as reader:
        out.put(reader.read())  # type: ignore[attr-defined]


def test_reader_processes_never_unlink_the_writers_segment(no_leaks: list[str]) -> None:
    with SnapshotWriter(None, 256) as writer:
        no_leaks.append(writer.name)
        writer.publish(b"still here")

        # An unrelated interpreter has its own resource tracker: with a naive
        # SharedMemory(name) attach it would unlink the segment on exit.
        proc = subprocess.run(
            [sys.executable, "-c", _OTHER_PROCESS_READER, writer.name],
            capture_output=True,
            text=True,
            timeout=60,
            check=False,
        )
        assert proc.returncode == 0, proc.stderr
        assert proc.stdout.strip() == "still here"
        assert "leaked" not in proc.stderr and "resource_tracker" not in proc.stderr
        assert _segment_exists(writer.name)

        # A spawned child shares our tracker: it must not cancel our registration.
        ctx = multiprocessing.get_context("spawn")
        out = ctx.Queue()
        child = ctx.Process(target=_spawned_reader, args=(writer.name, out), daemon=True)
        child.start()
        assert out.get(timeout=30) == b"still here"
        child.join(30)
        assert child.exitcode == 0
        out.close()
        out.join_thread()
        assert _segment_exists(writer.name)

        writer.publish(b"and publishing")
        with SnapshotReader(writer.name) as reader:
            assert reader.read() == b"and publishing"
    assert not _segment_exists(writer.name)


def test_many_publishes_read_back_the_latest(no_leaks: list[str]) -> None:
    """Interleaved publish / read of 4 KiB snapshots always returns the latest one.
    (The cost per snapshot is measured by bench/fieldbus.py, not here.)"""
    with SnapshotWriter(None, 8192) as writer, SnapshotReader(writer.name) as reader:
        no_leaks.append(writer.name)
        for k in range(2000):
            payload = k.to_bytes(4, "little") * 1024
            writer.publish(payload)
            assert reader.read() == payload
