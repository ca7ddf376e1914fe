"""Shared-memory snapshot channel: one writer, many readers, no torn reads.

This module owns the transport of channel 2 in the architecture (status,
worker -> GUI): the worker publishes one immutable snapshot per cycle into a
``multiprocessing.shared_memory`` block, and any number of readers in other
processes fetch the latest one whenever they like. It knows nothing about what
the bytes mean; :meth:`SnapshotWriter.publish_obj` / :meth:`SnapshotReader.read_obj`
add pickle (protocol 5) for callers that want it.

Segment layout (native byte order, 8-byte words, payload at offset 64)::

    word 0  magic            identifies a snapshot segment and its layout version
    word 1  capacity         payload bytes available
    word 2  sequence         seqlock counter: odd while a write is in progress
    word 3  length           payload bytes of the current snapshot
    word 4  crc32            zlib.crc32 of the current payload
    64..    payload

Seqlock protocol. The writer makes the counter odd, writes payload, length and
CRC, then makes it even again (``2 * publishes``). A reader reads the counter,
retries while it is odd, copies length and payload, reads the counter again
and accepts the copy only if both reads agree. The header words are written
and read through a ``memoryview`` cast to ``'Q'``, which CPython moves with a
single 8-byte ``memcpy`` -- one aligned store/load on 64-bit CPUs, so a reader
never sees half an updated counter (``struct`` with ``'<Q'`` goes byte by byte
and would not give that).

Memory ordering. Pure Python cannot issue fences. On x86-64 (TSO) stores become
visible in program order and loads are not reordered with other loads, and
CPython's opaque C calls between the steps keep the compiler from reordering
them, so the seqlock alone is correct there. On ARM/aarch64 the CPU may make the
payload stores visible after the closing counter store, or satisfy the reader's
payload loads before its first counter load. The CRC closes that gap: a copy is
accepted only if its CRC matches the CRC read under the same sequence number,
so a torn copy on a weakly ordered CPU is retried instead of returned. It costs
about 1 us per 4 KiB on each side.

Lifetime. The writer creates the segment and owns unlinking it. Readers attach
*without* registering with ``multiprocessing.resource_tracker``: on Python <
3.13 every ``SharedMemory(name)`` registers the segment, and the tracker of the
reader's process tree unlinks it when that tree exits (gh-82300) -- a GUI that
quits would delete the worker's live segment. Unregistering after attaching is
not a fix either: a process started with the spawn context shares its parent's
tracker, so the reader's unregister would cancel the *writer's* registration.
Readers therefore use ``track=False`` on 3.13+ and, before that, open the POSIX
segment directly (read-only mapping) exactly as ``SharedMemory`` does, minus
the registration.

Security: the segment is created with mode 0600, so only the same user can
write it; ``read_obj`` unpickles what it finds, which is no wider a trust
boundary than the processes of that user.
"""

from __future__ import annotations

import mmap
import os
import pickle
import sys
import zlib
from multiprocessing import shared_memory
from typing import Any

__all__ = ["SnapshotReader", "SnapshotTornError", "SnapshotWriter"]

# "ER50SNP" + layout version 1; a reader refuses anything else.
_MAGIC = int.from_bytes(b"ER50SNP\x01", "little")
_HEADER_BYTES = 64
_W_MAGIC, _W_CAPACITY, _W_SEQ, _W_LENGTH, _W_CRC = range(5)
_PICKLE_PROTOCOL = 5


class SnapshotTornError(RuntimeError):
    """No consistent snapshot could be read within the retry budget."""


class SnapshotWriter:
    """Creates the segment and publishes snapshots into it. One writer per segment.

    ``name=None`` lets the OS module pick a unique name (read it back from
    :attr:`name`). A name that already exists raises ``FileExistsError``; a
    stale segment from a crashed run has to be unlinked deliberately.
    """

    def __init__(self, name: str | None, capacity_bytes: int) -> None:
        if capacity_bytes < 1:
            raise ValueError(f"capacity must be >= 1 byte, got {capacity_bytes}")
        self.capacity = capacity_bytes
        self._shm = shared_memory.SharedMemory(
            name=name, create=True, size=_HEADER_BYTES + capacity_bytes
        )
        self.name: str = self._shm.name
        self._hdr = self._shm.buf[:_HEADER_BYTES].cast("Q")
        self._payload = self._shm.buf[_HEADER_BYTES : _HEADER_BYTES + capacity_bytes]
        self._seq = 0
        self._closed = False
        self._unlinked = False
        # The segment arrives zero-filled; writing magic last tells a reader
        # that attached mid-construction it is not ready yet.
        self._hdr[_W_CAPACITY] = capacity_bytes
        self._hdr[_W_SEQ] = 0
        self._hdr[_W_MAGIC] = _MAGIC

    @property
    def publishes(self) -> int:
        """Number of snapshots published so far."""
        return self._seq // 2

    def publish(self, payload: bytes | bytearray | memoryview) -> None:
        """Replace the current snapshot with ``payload`` (copied into the segment)."""
        n = len(payload)
        if n > self.capacity:
            raise ValueError(
                f"snapshot of {n} bytes exceeds the channel capacity of {self.capacity} bytes"
            )
        if self._closed:
            raise ValueError("publish on a closed SnapshotWriter")
        hdr = self._hdr
        seq = self._seq
        hdr[_W_SEQ] = seq + 1
        self._payload[:n] = payload
        hdr[_W_LENGTH] = n
        hdr[_W_CRC] = zlib.crc32(payload)
        hdr[_W_SEQ] = seq + 2
        self._seq = seq + 2

    def publish_obj(self, obj: object) -> None:
        """Pickle ``obj`` (protocol 5) and publish it."""
        self.publish(pickle.dumps(obj, protocol=_PICKLE_PROTOCOL))

    def close(self) -> None:
        """Detach from the segment (idempotent); readers keep their own mappings."""
        if self._closed:
            return
        self._closed = True
        # SharedMemory.close() refuses while views into its buffer exist.
        self._hdr.release()
        self._payload.release()
        self._shm.close()

    def unlink(self) -> None:
        """Remove the segment's name (idempotent). Attached readers keep working."""
        if self._unlinked:
            return
        self._unlinked = True
        self._shm.unlink()

    def __enter__(self) -> SnapshotWriter:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
        self.unlink()


def attach_untracked(name: str) -> tuple[memoryview, Any]:
    """Map segment ``name`` without telling the resource tracker; return (buffer, owner).

    ``owner`` is an object with ``close()`` that must outlive the buffer.
    """
    if sys.version_info >= (3, 13):
        shm = shared_memory.SharedMemory(name=name, create=False, track=False)
        return shm.buf, shm
    try:
        import _posixshmem  # the stdlib's own binding, used by SharedMemory on POSIX
    except ImportError:
        # Windows: named file mappings are reference counted by the kernel and
        # never registered with the resource tracker, so the plain API is safe.
        shm = shared_memory.SharedMemory(name=name, create=False)
        return shm.buf, shm
    fd = _posixshmem.shm_open("/" + name, os.O_RDONLY, mode=0o600)
    try:
        size = os.fstat(fd).st_size
        mapping = mmap.mmap(fd, size, flags=mmap.MAP_SHARED, prot=mmap.PROT_READ)
    finally:
        os.close(fd)
    return memoryview(mapping), mapping


class SnapshotReader:
    """Attaches to a writer's segment and returns the latest consistent snapshot.

    :meth:`read` copies the payload only when the sequence number has moved
    since the last successful read, so polling at GUI rate is cheap while the
    worker is idle. Not thread-safe: give each reading thread its own reader.
    """

    def __init__(self, name: str, *, max_tries: int = 1000) -> None:
        if max_tries < 1:
            raise ValueError(f"max_tries must be >= 1, got {max_tries}")
        self.name = name
        self.max_tries = max_tries
        self._buf, self._owner = attach_untracked(name)
        self._closed = False
        try:
            if len(self._buf) < _HEADER_BYTES:
                raise ValueError(
                    f"shared memory {name!r} is {len(self._buf)} bytes, too small for a "
                    f"snapshot header of {_HEADER_BYTES} bytes"
                )
            self._hdr = self._buf[:_HEADER_BYTES].cast("Q")
            if self._hdr[_W_MAGIC] != _MAGIC:
                raise ValueError(
                    f"shared memory {name!r} is not an er50hmi snapshot channel "
                    "(bad magic; wrong name, or the writer is still initialising)"
                )
            self.capacity = int(self._hdr[_W_CAPACITY])
            if _HEADER_BYTES + self.capacity > len(self._buf):
                raise ValueError(
                    f"shared memory {name!r} claims {self.capacity} payload bytes but "
                    f"maps only {len(self._buf) - _HEADER_BYTES}"
                )
            self._payload = self._buf[_HEADER_BYTES : _HEADER_BYTES + self.capacity]
        except BaseException:
            self.close()
            raise
        self._last_seq = 0
        self._last: bytes | None = None
        self._last_obj: Any = None
        self._last_obj_seq = 0
        #: Attempts that saw a write in progress or a mismatched copy (diagnostic).
        self.retries = 0
        #: Copies that passed the sequence check but failed the CRC (weak ordering).
        self.crc_mismatches = 0
        #: Reads that ran out of tries and returned the previous snapshot.
        self.stale_reads = 0

    @property
    def sequence(self) -> int:
        """Writer's publish count as seen now (a stalled value means a stalled writer)."""
        return int(self._hdr[_W_SEQ]) // 2

    def read(self) -> bytes | None:
        """Latest snapshot, ``None`` before the first publish.

        If the writer keeps the segment mid-write for all ``max_tries`` attempts
        (e.g. it was descheduled inside ``publish``), the previous snapshot is
        returned (counted in :attr:`stale_reads`); with no previous snapshot,
        :class:`SnapshotTornError` is raised.
        """
        hdr = self._hdr
        capacity = self.capacity
        yield_cpu = getattr(os, "sched_yield", None)
        for attempt in range(self.max_tries):
            seq = hdr[_W_SEQ]
            if seq == self._last_seq:
                # Unchanged since the last good copy (or still 0: never published).
                return self._last
            if seq & 1:
                self.retries += 1
                # On a busy or single CPU the writer may need our CPU to finish.
                if yield_cpu is not None and attempt & 63 == 63:
                    yield_cpu()
                continue
            n = hdr[_W_LENGTH]
            crc = hdr[_W_CRC]
            data = bytes(self._payload[:n]) if n <= capacity else b""
            if hdr[_W_SEQ] != seq or n > capacity:
                self.retries += 1
                continue
            if zlib.crc32(data) != crc:
                self.crc_mismatches += 1
                self.retries += 1
                continue
            self._last_seq = seq
            self._last = data
            return data
        if self._last is not None:
            self.stale_reads += 1
            return self._last
        raise SnapshotTornError(
            f"no consistent snapshot in {self.max_tries} tries on {self.name!r}; "
            "the writer is stuck mid-publish or gone"
        )

    def read_obj(self) -> Any:
        """Unpickled latest snapshot, ``None`` before the first publish.

        Unpickles only when the snapshot changed; otherwise returns the same
        object as last time, which is safe because snapshots are immutable.
        """
        data = self.read()
        if data is None:
            return None
        if self._last_seq != self._last_obj_seq:
            self._last_obj = pickle.loads(data)
            self._last_obj_seq = self._last_seq
        return self._last_obj

    def close(self) -> None:
        """Detach (idempotent). Never unlinks: the segment belongs to the writer."""
        if self._closed:
            return
        self._closed = True
        for attr in ("_payload", "_hdr"):
            view = getattr(self, attr, None)
            if view is not None:
                view.release()
        if isinstance(self._owner, mmap.mmap):
            self._buf.release()
        self._owner.close()

    def __enter__(self) -> SnapshotReader:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
