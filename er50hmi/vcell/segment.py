"""A segment of virtual slaves: every frame passes each slave in turn.

Owns datagram addressing and working counters (ETG.1000.4): auto-increment
(APRD/APWR/APRW/ARMW: the slave that receives ADP 0 is addressed, each
slave increments ADP), configured station address (FPRD/FPWR/FPRW/FRMW),
broadcast (BRD ORs the slaves' data, BWR/BRW write all), logical
(LRD/LWR/LRW through each slave's FMMUs). The working counter grows by 1 per
successful read, 1 per successful write (2 for the write of a read-write
command), per slave; ARMW/FRMW count the addressed slave's read and each
other slave's write.
"""

from __future__ import annotations

from er50hmi.vcell import frames as f
from er50hmi.vcell.esc import Esc


class Segment:
    """Slaves in wiring order (position 0 is next to the master)."""

    def __init__(self, slaves: list[Esc]) -> None:
        self.slaves = slaves
        self.connected = len(slaves)
        for i, s in enumerate(slaves):
            s.position = i
        self._wire()

    def _wire(self) -> None:
        for i, s in enumerate(self.slaves):
            s.downstream = max(0, self.connected - 1 - i)

    def break_cable(self, position: int | None) -> None:
        """Cut the cable in front of ``position`` (None: repair it).

        The slave before the cut closes its port 1, so frames still come back, through
        the slaves before the cut only; the slaves after it see nothing.
        """
        self.connected = len(self.slaves) if position is None else position
        self._wire()

    def process(self, frame: bytearray, now_ns: int) -> list[f.Datagram]:
        """Run ``frame`` through every connected slave in place; its datagrams, processed."""
        datagrams = f.parse_frame(frame)
        reached = self.slaves[:self.connected]
        for s in reached:
            s.begin_frame(now_ns)
            for d in datagrams:
                self._datagram(s, d)
        for s in reached:
            s.end_frame()
        return datagrams

    @staticmethod
    def _datagram(s: Esc, d: f.Datagram) -> None:
        cmd = d.command
        buf = d.buf
        o = d.data_offset
        n = d.length
        inc = 0
        if cmd in (f.APRD, f.APWR, f.APRW, f.ARMW):
            addressed = d.adp == 0
            d.set_adp(d.adp + 1)
            if addressed:
                inc = _rw(s, cmd, d.ado, buf, o, n, read=cmd in (f.APRD, f.APRW, f.ARMW),
                          write=cmd in (f.APWR, f.APRW))
            elif cmd == f.ARMW:
                inc = 1 if s.write(d.ado, bytes(buf[o:o + n])) else 0
        elif cmd in (f.FPRD, f.FPWR, f.FPRW, f.FRMW):
            addressed = d.adp == s.station_address
            if addressed:
                inc = _rw(s, cmd, d.ado, buf, o, n, read=cmd in (f.FPRD, f.FPRW, f.FRMW),
                          write=cmd in (f.FPWR, f.FPRW))
            elif cmd == f.FRMW:
                inc = 1 if s.write(d.ado, bytes(buf[o:o + n])) else 0
        elif cmd in (f.BRD, f.BWR, f.BRW):
            d.set_adp(d.adp + 1)
            incoming = bytes(buf[o:o + n])
            if cmd in (f.BRD, f.BRW):
                data = s.read(d.ado, n)
                if data is not None:
                    for i in range(n):
                        buf[o + i] |= data[i]
                    inc += 1
            if cmd in (f.BWR, f.BRW) and s.write(d.ado, incoming):
                inc += 2 if cmd == f.BRW else 1
        elif cmd in (f.LRD, f.LWR, f.LRW):
            inc = s.logical(cmd, d.logical_address, buf, o, n)
        if inc:
            d.wkc = d.wkc + inc


def _rw(s: Esc, cmd: int, ado: int, buf: bytearray, o: int, n: int, *, read: bool,
        write: bool) -> int:
    inc = 0
    incoming = bytes(buf[o:o + n]) if write else b""
    if read:
        data = s.read(ado, n)
        if data is not None:
            buf[o:o + n] = data
            inc += 1
    if write and s.write(ado, incoming):
        inc += 2 if read else 1
    return inc
