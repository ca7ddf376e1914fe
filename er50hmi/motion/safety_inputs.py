"""The safety inputs: the E-stop chain, the enabling device and the mode key, read
from mapped digital inputs.

Owns the mapping (:class:`SafetyInputMap`, a small picklable part of the cell's
configuration: which DI channel carries which signal, or none) and the decoding
of the sixteen input bits into what they mean (:class:`SafetyInputs`). The
worker acts on the decoded signals (``worker._check_safety_inputs``): an open
E-stop chain is the same latched category-1 stop as the E-stop button, the
enabling device gates MANUAL motion together with the hold-to-run lease, the
mode key sets the operating mode.

Software is not a safety function. These inputs let the controller *react*
(brake on the path, refuse motion, show the state); a real cell needs its
safety controller wired to the drives' safe torque off (STO), which stops the
robot whatever this program does.

Channels are numbered 1..16 (DI1..DI16), bit ``n - 1`` of the input mask.
Every signal is active-high and fail-safe: a broken wire reads as an open
E-stop chain, a released enabling device, the key at MANUAL.
"""

from __future__ import annotations

from dataclasses import dataclass

from er50hmi.motion.commands import DIGITAL_CHANNELS, OperatingMode

# What Status.enabling_device says ("" when no enabling device is mapped).
ENABLING_RELEASED = "released"
ENABLING_MIDDLE = "middle"
ENABLING_PANIC = "panic"
ENABLING_DISCREPANCY = "discrepancy"   # the two contacts disagree: treated as released
# What Status.estop_chain says ("" when no chain is mapped).
CHAIN_CLOSED = "closed"
CHAIN_OPEN = "open"


@dataclass(frozen=True)
class SafetyInputMap:
    """Which digital input carries which safety signal (None: not wired to the bus).

    - ``estop_chain``: on while the hardwired emergency-stop chain is closed.
    - ``enabling``: the three-position enabling device's two contacts, both on in
      the middle (enabling) position; released or pushed through both are off. A
      device with one contact gives the same channel twice.
    - ``enabling_panic``: on while the enabling device is pushed through (panic),
      where the device has that contact; without it the panic position reads as
      released (both stop the robot).
    - ``mode_key``: the mode key switch, on = AUTOMATIC, off = MANUAL.

    The simulated cell maps none by default: the behaviour without a mapping is
    the software E-stop, the hold-to-run lease and the SetMode command alone.
    """

    estop_chain: int | None = None
    enabling: tuple[int, int] | None = None
    enabling_panic: int | None = None
    mode_key: int | None = None

    def channels(self) -> list[tuple[str, int]]:
        """(signal, DI channel) of everything mapped."""
        out: list[tuple[str, int]] = []
        if self.estop_chain is not None:
            out.append(("estop_chain", self.estop_chain))
        if self.enabling is not None:
            out.extend((f"enabling[{i}]", ch) for i, ch in enumerate(self.enabling))
        if self.enabling_panic is not None:
            out.append(("enabling_panic", self.enabling_panic))
        if self.mode_key is not None:
            out.append(("mode_key", self.mode_key))
        return out

    def problems(self, channels: int = DIGITAL_CHANNELS) -> list[str]:
        """What is wrong with the mapping (each naming the signal and the value)."""
        out: list[str] = []
        if self.enabling is not None and (not isinstance(self.enabling, tuple)
                                          or len(self.enabling) != 2):
            return [f"safety inputs: enabling must be two DI channels (contact a, contact b), "
                    f"got {self.enabling!r}"]
        if self.enabling_panic is not None and self.enabling is None:
            out.append("safety inputs: enabling_panic needs the enabling device's contacts "
                       "(enabling) as well")
        seen: dict[int, str] = {}
        channels_mapped = self.channels()
        if self.enabling is not None and self.enabling[0] == self.enabling[1]:
            # A one-contact enabling device: both contacts are that input.
            channels_mapped = [(n, ch) for n, ch in channels_mapped if n != "enabling[1]"]
        for name, ch in channels_mapped:
            if isinstance(ch, bool) or not isinstance(ch, int) or not 1 <= ch <= channels:
                out.append(f"safety inputs: {name} = {ch!r} is not a digital input: the cell "
                           f"has DI1..DI{channels}")
                continue
            if ch in seen:
                out.append(f"safety inputs: {name} and {seen[ch]} are both on DI{ch}")
            seen[ch] = name
        return out


def _bit(ch: int | None) -> int:
    return 0 if ch is None else 1 << (ch - 1)


class SafetyInputs:
    """Decodes the input mask into the safety signals (a few integer operations)."""

    def __init__(self, mapping: SafetyInputMap) -> None:
        bad = mapping.problems()
        if bad:
            raise ValueError("; ".join(bad))
        self.map = mapping
        self._chain = _bit(mapping.estop_chain)
        self._en_a = _bit(mapping.enabling[0]) if mapping.enabling else 0
        self._en_b = _bit(mapping.enabling[1]) if mapping.enabling else 0
        self._panic = _bit(mapping.enabling_panic)
        self._key = _bit(mapping.mode_key)
        # Read every cycle: a plain attribute.
        self.any_mapped = bool(self._chain or self._en_a or self._key)

    def chain(self, di: int) -> str:
        if not self._chain:
            return ""
        return CHAIN_CLOSED if di & self._chain else CHAIN_OPEN

    def enabling(self, di: int) -> str:
        if not self._en_a:
            return ""
        if self._panic and di & self._panic:
            return ENABLING_PANIC
        a, b = bool(di & self._en_a), bool(di & self._en_b)
        if a and b:
            return ENABLING_MIDDLE
        return ENABLING_DISCREPANCY if a != b else ENABLING_RELEASED

    def mode_key(self, di: int) -> OperatingMode | None:
        if not self._key:
            return None
        return OperatingMode.AUTOMATIC if di & self._key else OperatingMode.MANUAL

    def describe(self, signal: str) -> str:
        """The signal with its channel(s), for messages: 'E-stop chain (DI3)'."""
        m = self.map
        if signal == "estop_chain":
            return f"E-stop chain (DI{m.estop_chain})"
        if signal == "enabling" and m.enabling is not None:
            panic = f", panic DI{m.enabling_panic}" if m.enabling_panic is not None else ""
            return f"enabling device (DI{m.enabling[0]} and DI{m.enabling[1]}{panic})"
        if signal == "mode_key":
            return f"mode key (DI{m.mode_key})"
        return signal
