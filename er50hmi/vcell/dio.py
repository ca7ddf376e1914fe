"""A virtual 16-in / 16-out digital I/O terminal (EL1809/EL2809-like, no mailbox).

Owns the I/O slave's application: its SII description (no mailbox, SM0 =
outputs at 0x0F00, SM1 = inputs at 0x1000, the PDOs in the SII only, as
simple terminals have), the inputs the control socket sets (E-stop chain,
enabling device, any DI), the outputs the master writes in OP (all off
outside OP: the terminal's safe state) and an optional loopback of outputs to
inputs.
"""

from __future__ import annotations

import struct

from er50hmi.vcell import identity as ids
from er50hmi.vcell.coe import BOOL
from er50hmi.vcell.esc import AL_OP, AL_PREOP, AL_SAFEOP, Esc
from er50hmi.vcell.sii import (
    FMMU_INPUTS,
    FMMU_OUTPUTS,
    SM_TYPE_INPUTS,
    SM_TYPE_OUTPUTS,
    SiiDescription,
    SiiPdo,
    SiiPdoEntry,
    SiiSyncManager,
)


def dio_sii(identity: ids.Identity = ids.DIO_IDENTITY) -> SiiDescription:
    outs = tuple(SiiPdoEntry(0x7000, i + 1, 1, BOOL) for i in range(ids.DIO_N_OUTPUTS))
    ins = tuple(SiiPdoEntry(0x6000, i + 1, 1, BOOL) for i in range(ids.DIO_N_INPUTS))
    return SiiDescription(
        identity=identity, name=ids.DIO_NAME, order="ER50-VDIO16",
        sync_managers=(
            SiiSyncManager(ids.DIO_SM0_ADDR, ids.DIO_OUTPUT_BYTES, 0x44, 0x01, SM_TYPE_OUTPUTS),
            SiiSyncManager(ids.DIO_SM1_ADDR, ids.DIO_INPUT_BYTES, 0x00, 0x01, SM_TYPE_INPUTS),
        ),
        fmmus=(FMMU_OUTPUTS, FMMU_INPUTS),
        rxpdos=(SiiPdo(0x1600, 0, outs),),
        txpdos=(SiiPdo(0x1A00, 1, ins),),
    )


class DioApp:
    """16 inputs (``inputs``, bit n = DI n) and 16 outputs (``outputs``, bit n = DO n)."""

    def __init__(self, inputs: int = ids.DEFAULT_DI, loopback: int = 0) -> None:
        self.inputs = inputs & 0xFFFF
        self.outputs = 0
        # Wiring DO n back to DI n for the bits in this mask (a program's SetDO can then
        # satisfy its own WaitDI, as a test rig's jumpers would).
        self.loopback = loopback & 0xFFFF
        self.esc: Esc | None = None
        self.cycles = 0

    def attach(self, esc: Esc) -> None:
        self.esc = esc

    def set_input(self, bit: int, value: bool) -> None:
        if isinstance(bit, bool) or not isinstance(bit, int) or not 0 <= bit < ids.DIO_N_INPUTS:
            raise ValueError(f"DI {bit!r} does not exist: the terminal has DI 0..15")
        self.set_inputs((self.inputs | (1 << bit)) if value else (self.inputs & ~(1 << bit)))

    def set_loopback(self, mask: int) -> None:
        if isinstance(mask, bool) or not isinstance(mask, int) or not 0 <= mask <= 0xFFFF:
            raise ValueError(f"loopback mask {mask!r} must be within 0..0xFFFF")
        self.loopback = mask
        self._loop_back()

    def _loop_back(self) -> None:
        if self.loopback:
            self.inputs = (self.inputs & ~self.loopback) | (self.outputs & self.loopback)

    def set_inputs(self, word: int) -> None:
        if isinstance(word, bool) or not isinstance(word, int) or not 0 <= word <= 0xFFFF:
            raise ValueError(f"inputs word {word!r} must be within 0..0xFFFF")
        self.inputs = word
        if self.esc is not None and self.esc.state in (AL_SAFEOP, AL_OP):
            self._publish(self.esc)

    # ---- SlaveApp ----------------------------------------------------------------------
    def mailbox(self, esc: Esc, request: bytes) -> list[bytes]:
        return []  # no mailbox: the ESC never delivers one

    def check_transition(self, esc: Esc, current: int, requested: int) -> int:
        if current == AL_PREOP and requested == AL_SAFEOP:
            for n, code in ((0, ids.AL_INVALID_OUTPUT_CONFIG), (1, ids.AL_INVALID_INPUT_CONFIG)):
                want = esc.sii.sync_managers[n]
                start, length, _control, _act = esc.sm(n)
                if not (esc.sm_enabled(n) and start == want.start and length == want.length):
                    return code
        return 0

    def state_changed(self, esc: Esc, previous: int, state: int) -> None:
        if state != AL_OP:
            self.outputs = 0
            self._loop_back()
        if state in (AL_SAFEOP, AL_OP):
            self._publish(esc)

    def watchdog_expired(self, esc: Esc) -> None:
        self.outputs = 0
        self._loop_back()

    def power_cycle(self, esc: Esc) -> None:
        self.outputs = 0   # the inputs are wired signals: they keep their levels
        self._loop_back()

    def cycle(self, esc: Esc, dt_s: float) -> None:
        self.cycles += 1
        if esc.state == AL_OP:
            buf = esc.sm_buffer(SM_TYPE_OUTPUTS)
            if buf is not None:
                self.outputs = struct.unpack_from("<H", esc.mem, buf[0])[0]
        self._loop_back()
        self._publish(esc)

    def _publish(self, esc: Esc) -> None:
        buf = esc.sm_buffer(SM_TYPE_INPUTS)
        if buf is not None:
            struct.pack_into("<H", esc.mem, buf[0], self.inputs)
