"""The drive-bus interface: the cyclic exchange of CiA 402 process data.

Owns the contract between the motion worker and any bus (the simulated cell,
the pysoem EtherCAT master). The bus speaks counts and CiA 402 words only;
the worker converts joint degrees to axis counts before it calls
:meth:`DriveBus.exchange` and back after.

Per axis, master -> drive (RxPDO): controlword, mode of operation, target
position (counts). Drive -> master (TxPDO): statusword, position actual
(counts), mode of operation display, error code. The arrays are preallocated
by the bus and reused every cycle (no allocation in the cycle).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Protocol

# CiA 402 mode of operation: cyclic synchronous position.
MODE_CSP = 8


@dataclass
class BusOutputs:
    """Master -> drives, one entry per axis (mutated in place each cycle)."""

    controlword: list[int] = field(default_factory=lambda: [0] * 6)
    mode_of_operation: list[int] = field(default_factory=lambda: [MODE_CSP] * 6)
    target_position: list[int] = field(default_factory=lambda: [0] * 6)


@dataclass
class BusInputs:
    """Drives -> master, one entry per axis (mutated in place each cycle).

    ``link_ok`` is False when the cycle's frame did not come back complete
    (EtherCAT working counter wrong, or injected communication loss); the
    other fields then hold the last good values.
    """

    statusword: list[int] = field(default_factory=lambda: [0] * 6)
    position_actual: list[int] = field(default_factory=lambda: [0] * 6)
    mode_display: list[int] = field(default_factory=lambda: [0] * 6)
    error_code: list[int] = field(default_factory=lambda: [0] * 6)
    link_ok: bool = True
    link_error: str = ""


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
