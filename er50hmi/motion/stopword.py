"""The direct stop channel: a few words of memory that nothing can queue ahead of.

Owns the path of ``EmergencyStop``, ``Stop`` and ``JogStop`` (the release of a
jog button) from the client's event straight into the worker's next cycle.
The client writes the command's id into the slot of its kind and bumps the
slot's sequence number; the worker looks at every slot at the start of each
cycle, before it drains the command queue, and applies a new one at once. The
same command also travels on the command queue, for the log and for a client
whose stop word was overwritten by a second stop of the same kind before the
worker saw it; the worker answers each id once.

Layout (native 8-byte words): ``magic, slots``, then per slot ``seq, id,
sent_ns, 0``. A slot's ``seq`` is written last by the client and read first and
last by the worker; a slot whose ``seq`` changed under the read is read again
in the next cycle.
"""

from __future__ import annotations

import threading
import time
from collections import deque
from multiprocessing import shared_memory
from typing import Any

import numpy as np

from er50hmi.motion import commands as c
from er50hmi.motion.shm import attach_untracked

_MAGIC = 0x45523530_53544F50  # "ER50STOP"
_HEADER_WORDS = 2
_SLOT_WORDS = 4
STOP_COMMANDS: tuple[type[c.Command], ...] = (c.EmergencyStop, c.Stop, c.JogStop)
_SLOTS = len(STOP_COMMANDS)
WORDS = _HEADER_WORDS + _SLOTS * _SLOT_WORDS
NBYTES = 8 * WORDS
# The worker remembers this many ids it applied from the stop word, to answer
# each once when the queued copy arrives.
REMEMBER_IDS = 64


def is_stop(cmd: c.Command) -> bool:
    return type(cmd) in STOP_COMMANDS


class StopWord:
    """The client's side: writes stops. Thread-safe (several client threads may stop)."""

    def __init__(self, buf: Any = None) -> None:
        self.buf = bytearray(NBYTES) if buf is None else buf
        self._w = np.frombuffer(self.buf, dtype=np.int64, count=WORDS)
        self._lock = threading.Lock()
        self._w[1] = _SLOTS
        self._w[0] = _MAGIC

    def signal(self, cmd: c.Command) -> None:
        """Put ``cmd`` (a stop command) where the worker sees it next cycle."""
        slot = STOP_COMMANDS.index(type(cmd))
        base = _HEADER_WORDS + slot * _SLOT_WORDS
        with self._lock:
            w = self._w
            w[base + 1] = cmd.id
            w[base + 2] = time.monotonic_ns()
            w[base] = w[base] + 1

    def release(self) -> None:
        del self._w


class SharedStopWord(StopWord):
    """The client's side over a named shared-memory segment it creates."""

    def __init__(self, name: str) -> None:
        self._shm = shared_memory.SharedMemory(name=name, create=True, size=NBYTES)
        super().__init__(self._shm.buf)

    def close(self) -> None:
        self.release()
        self.buf = None
        self._shm.close()
        self._shm.unlink()


class StopWatch:
    """The worker's side: which stops arrived since the last cycle."""

    def __init__(self, buf: Any, owner: Any = None) -> None:
        self._view = buf
        w = np.frombuffer(buf, dtype=np.int64, count=WORDS)
        if int(w[0]) != _MAGIC or int(w[1]) != _SLOTS:
            raise ValueError("not an er50hmi stop word (bad magic or layout)")
        self._w = w
        self._owner = owner
        self._seen = [int(w[_HEADER_WORDS + k * _SLOT_WORDS]) for k in range(_SLOTS)]
        self._applied: deque[int] = deque(maxlen=REMEMBER_IDS)
        self.last_sent_ns = 0

    @classmethod
    def attach(cls, name: str) -> StopWatch:
        view, owner = attach_untracked(name)
        return cls(view, owner)

    def poll(self) -> list[c.Command]:
        """The stop commands written since the last poll, E-stop first."""
        out: list[c.Command] = []
        w = self._w
        for k in range(_SLOTS):
            base = _HEADER_WORDS + k * _SLOT_WORDS
            seq = int(w[base])
            if seq == self._seen[k]:
                continue
            cmd_id, sent_ns = int(w[base + 1]), int(w[base + 2])
            if int(w[base]) != seq:
                continue  # written under our read: take it next cycle
            self._seen[k] = seq
            if cmd_id in self._applied:
                continue  # its queued copy came first
            self._applied.append(cmd_id)
            self.last_sent_ns = sent_ns
            out.append(STOP_COMMANDS[k](id=cmd_id))
        return out

    def take(self, cmd: c.Command) -> bool:
        """A stop command from the queue: True if it is to be applied now, False if
        the stop word delivered it already (each id is answered once)."""
        if not is_stop(cmd):
            return True
        try:
            if cmd.id in self._applied:
                return False
            self._applied.append(cmd.id)
        except Exception:
            pass  # a malformed id: the dispatch reports it
        return True

    def close(self) -> None:
        del self._w
        if self._owner is not None:
            self._view.release()
            self._owner.close()
