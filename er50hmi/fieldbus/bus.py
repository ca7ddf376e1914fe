"""The drive-bus interface: the cyclic exchange of CiA 402 process data.

Owns the contract between the motion worker and any bus (the simulated cell,
the pysoem EtherCAT master). The bus speaks counts and CiA 402 words only;
the worker converts joint degrees to axis counts before it calls
:meth:`DriveBus.exchange` and back after.

Per axis, master -> drive (RxPDO): controlword, mode of operation, target
position (counts). Drive -> master (TxPDO): statusword, position actual
(counts), mode of operation display, error code. The arrays are preallocated
by the bus and reused every cycle (no allocation in the cycle).

Digital I/O (an EL1809/EL2809-style terminal pair on the real bus, the same on
the simulated cell): :data:`DIGITAL_CHANNELS` inputs and as many outputs, each
a bit mask in an ``int``. Channels are numbered from 1 as on the terminals'
labels (DI1..DI16, DO1..DO16): channel ``n`` is bit ``n - 1``.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Protocol

# CiA 402 mode of operation: cyclic synchronous position.
MODE_CSP = 8
# Digital inputs and outputs of the cell (each a 16-bit mask; channel n is bit n - 1).
DIGITAL_CHANNELS = 16
DIGITAL_MASK = (1 << DIGITAL_CHANNELS) - 1
# Consecutive lost frames are tolerated for this long before the link counts as lost.
DEFAULT_LOST_FRAME_WINDOW_S = 0.020


@dataclass
class BusOutputs:
    """Master -> drives, one entry per axis (mutated in place each cycle)."""

    controlword: list[int] = field(default_factory=lambda: [0] * 6)
    mode_of_operation: list[int] = field(default_factory=lambda: [MODE_CSP] * 6)
    target_position: list[int] = field(default_factory=lambda: [0] * 6)
    # Digital outputs DO1..DO16 as a bit mask (DO n is bit n - 1).
    digital_out: int = 0


@dataclass
class BusInputs:
    """Drives -> master, one entry per axis (mutated in place each cycle).

    ``missed_frames`` counts the consecutive cycles whose frame did not come
    back complete (EtherCAT working counter wrong, or injected loss); 0 after
    a good frame. While it is above 0 every other field holds the last good
    values. Isolated misses are tolerated: ``link_ok`` turns False only when
    the misses last longer than the bus's lost-frame window (default
    :data:`DEFAULT_LOST_FRAME_WINDOW_S`), and ``link_error`` then names the
    slave (axis or I/O terminal) that stopped answering.
    """

    statusword: list[int] = field(default_factory=lambda: [0] * 6)
    position_actual: list[int] = field(default_factory=lambda: [0] * 6)
    mode_display: list[int] = field(default_factory=lambda: [0] * 6)
    error_code: list[int] = field(default_factory=lambda: [0] * 6)
    # Digital inputs DI1..DI16 as a bit mask (DI n is bit n - 1).
    digital_in: int = 0
    missed_frames: int = 0
    link_ok: bool = True
    link_error: str = ""


class LostFrameWatch:
    """The lost-frame rule every bus applies to its :class:`BusInputs`.

    A lost frame (working counter wrong, receive timeout, injected loss) keeps
    the last good values and counts in ``missed_frames``; the link is declared
    lost (``link_ok`` False, ``link_error`` naming who stopped answering) only
    when the misses have lasted longer than ``window_s``. A complete frame ends
    the count and brings the link back. Allocation-free except at the moment
    the link is declared lost (its message).
    """

    def __init__(self, window_s: float = DEFAULT_LOST_FRAME_WINDOW_S) -> None:
        if (isinstance(window_s, bool) or not isinstance(window_s, int | float)
                or not math.isfinite(window_s) or window_s < 0.0):
            raise ValueError(f"lost-frame window must be a finite number of seconds >= 0, "
                             f"got {window_s!r}")
        self.window_s = float(window_s)
        self.missed_s = 0.0

    def good(self, inputs: BusInputs) -> None:
        """A complete frame came back (its values are already in ``inputs``)."""
        inputs.missed_frames = 0
        self.missed_s = 0.0
        if not inputs.link_ok:
            inputs.link_ok = True
            inputs.link_error = ""

    def lost(self, inputs: BusInputs, dt_s: float, who: str | Callable[[], str]) -> None:
        """This cycle's frame did not come back complete; ``who`` names the slaves
        that did not answer (a callable is only called when the link is declared lost)."""
        inputs.missed_frames += 1
        self.missed_s += dt_s
        if inputs.link_ok and self.missed_s > self.window_s + 1e-9:
            inputs.link_ok = False
            name = who() if callable(who) else who
            inputs.link_error = (f"{name} stopped answering: no complete frame for "
                                 f"{self.missed_s * 1e3:.0f} ms ({inputs.missed_frames} "
                                 f"cycles; the lost-frame window is "
                                 f"{self.window_s * 1e3:g} ms)")


class DriveBus(Protocol):
    """A bus to six CiA 402 drives in cyclic synchronous position mode."""

    name: str
    n_axes: int

    def open(self) -> BusInputs:
        """Bring the bus to cyclic operation; return the first feedback."""
        ...

    def exchange(self, outputs: BusOutputs, dt_s: float) -> BusInputs:
        """One cycle: send ``outputs``, advance ``dt_s``, return the feedback.

        Never blocks longer than one cycle; a bus fault is reported through
        ``BusInputs.link_ok`` rather than an exception.
        """
        ...

    def close(self) -> None:
        """Leave cyclic operation (drives stay as the last outputs left them)."""
        ...
