"""The pysoem backend without a network: the privilege and interface checks, the identity
check, the CSP PDO assignment, the count conversion and the lost-frame window, against a
fake pysoem master that behaves as pysoem 1.1 does (config_init -1 when nothing answers,
slave.state cached until read_state, config_func called during config_map)."""

from __future__ import annotations

import struct
from dataclasses import replace

import pytest

from er50hmi.cellconfig import CellConfig, default_config
from er50hmi.fieldbus.bus import BusOutputs
from er50hmi.fieldbus.soem import (
    CAP_NET_ADMIN,
    CAP_NET_RAW,
    STATE_NONE,
    STATE_OP,
    STATE_SAFEOP,
    BusStartError,
    FoundSlave,
    SoemBus,
    effective_capabilities,
    identity_problems,
    interface_problem,
    privilege_problem,
)
from er50hmi.kinematics import load_robot

ROBOT = load_robot()
CPD = ROBOT.counts_per_deg


def _cfg(**kw: object) -> CellConfig:
    cfg = default_config(ROBOT.model.gear_ratio, ROBOT.model.encoder_counts_per_rev,
                         ifname="er50sfake")
    return replace(cfg, source="cell.toml", **kw)


class FakeSdoError(Exception):
    def __init__(self, slave_pos: int, index: int, subindex: int, abort_code: int,
                 desc: str) -> None:
        self.slave_pos, self.index, self.subindex = slave_pos, index, subindex
        self.abort_code, self.desc = abort_code, desc


class FakeSlave:
    def __init__(self, master: FakeMaster, pos: int, name: str, man: int, pid: int, rev: int,
                 drive: bool) -> None:
        self.master, self.pos = master, pos
        self.name, self.man, self.id, self.rev = name, man, pid, rev
        self.drive = drive
        self.config_func = None
        self.state = STATE_NONE
        self.al_status = 0
        self.sdo: dict[tuple[int, int], bytes] = {}
        self.refuse: set[tuple[int, int]] = set()
        self.output = bytes(7 if drive else 2)
        self.raw_position = 0
        self.statusword = 0x0250
        self.error_code = 0
        self.din = 0
        self.emcy: list[object] = []
        self.sync0_ns: int | None = None
        self.answers = True

    @property
    def input(self) -> bytes:
        if not self.drive:
            return struct.pack("<H", self.din)
        data = struct.pack("<HibH", self.statusword, self.raw_position, 8, self.error_code)
        if self.sdo.get((0x1A00, 0)) == b"\x05":
            data += struct.pack("<i", 7)
        return data

    def add_emergency_callback(self, fn: object) -> None:
        self.emcy.append(fn)

    def sdo_write(self, index: int, sub: int, data: bytes, ca: bool = False) -> None:
        if (index, sub) in self.refuse:
            raise FakeSdoError(self.pos, index, sub, 0x06040041,
                               "object cannot be mapped into the PDO")
        self.sdo[(index, sub)] = data

    def dc_sync(self, act: bool, sync0_cycle_time: int) -> None:
        self.sync0_ns = sync0_cycle_time

    def mbx_receive(self) -> int:
        return 0


class FakeMaster:
    """What SoemBus uses of pysoem.Master."""

    def __init__(self, identities: list[tuple[str, int, int, int]] | None = None) -> None:
        cfg = _cfg()
        ids = identities if identities is not None else [
            (s.name, s.vendor_id, s.product_code, s.revision or 0) for s in cfg.slaves]
        self.slaves = [FakeSlave(self, i, n, m, p, r, i <= 6)
                       for i, (n, m, p, r) in enumerate(ids, 1)]
        self.state = STATE_NONE
        self.opened = ""
        self.closed = False
        self.lose = 0            # the next N frames do not come back
        self.sent = 0

    def open(self, ifname: str) -> None:
        self.opened = ifname

    def config_init(self) -> int:
        return len(self.slaves) if self.slaves else -1

    def config_map(self) -> int:
        for s in self.slaves:
            if s.config_func is not None:
                s.config_func(s.pos - 1)
            s.state = STATE_SAFEOP
        return 100

    def config_dc(self) -> bool:
        return True

    @property
    def expected_wkc(self) -> int:
        return 3 * len(self.slaves)

    def state_check(self, state: int, timeout: int = 50000) -> int:
        if state == STATE_OP and self.state == STATE_OP:
            for s in self.slaves:
                s.state = STATE_OP
        return min(s.state for s in self.slaves)

    def write_state(self) -> int:
        return 1

    def read_state(self) -> int:
        for s in self.slaves:
            if not s.answers:
                s.state = STATE_NONE
        return min(s.state for s in self.slaves)

    def send_processdata(self) -> int:
        self.sent += 1
        return 1

    def receive_processdata(self, timeout: int = 2000) -> int:
        if self.lose:
            self.lose -= 1
            return -1
        return self.expected_wkc

    def close(self) -> None:
        self.closed = True


def _bus(master: FakeMaster | None = None, **kw: object) -> tuple[SoemBus, FakeMaster]:
    m = master or FakeMaster()
    return SoemBus(_cfg(**kw), CPD, master_factory=lambda: m), m


# ---- before the interface is opened ---------------------------------------------------------
def test_privileges_root_or_both_capabilities() -> None:
    both = 1 << CAP_NET_RAW | 1 << CAP_NET_ADMIN
    assert privilege_problem(euid=0, cap_eff=0) == ""
    assert privilege_problem(euid=1000, cap_eff=both) == ""
    why = privilege_problem(euid=1000, cap_eff=1 << CAP_NET_RAW)
    assert "the interpreter CAP_NET_ADMIN (missing now)" in why
    assert "setcap cap_net_raw,cap_net_admin+eip" in why and "root" in why


def test_capabilities_read_from_proc_status_text() -> None:
    text = "Name:\tpython\nCapInh:\t0000000000000000\nCapEff:\t0000000000003000\n"
    assert effective_capabilities(text) == 0x3000
    assert privilege_problem(euid=1000, cap_eff=effective_capabilities(text)) == ""
    assert effective_capabilities("Name: x\n") == -1


def test_missing_interface_says_what_to_do(tmp_path) -> None:
    (tmp_path / "eth7").mkdir()
    (tmp_path / "eth7" / "operstate").write_text("up\n")
    why = interface_problem("er50snope", str(tmp_path))
    assert "'er50snope' does not exist" in why and "ip link" in why and "eth7" in why
    assert interface_problem("eth7", str(tmp_path)) == ""
    (tmp_path / "eth7" / "operstate").write_text("down\n")
    assert "sudo ip link set eth7 up" in interface_problem("eth7", str(tmp_path))
    assert "--ifname" in interface_problem("")


# ---- identities ---------------------------------------------------------------------------
def _found(cfg: CellConfig) -> list[FoundSlave]:
    return [FoundSlave(i, s.name, s.vendor_id, s.product_code, s.revision or 0)
            for i, s in enumerate(cfg.slaves, 1)]


def test_identities_that_match_give_no_problem() -> None:
    cfg = _cfg()
    assert identity_problems(_found(cfg), cfg, "eth1") == []


def test_a_wrong_product_code_names_the_slave_and_both_values() -> None:
    cfg = _cfg()
    found = _found(cfg)
    found[2] = replace(found[2], product_code=0x1234, name="Other drive")
    (why,) = identity_problems(found, cfg, "eth1")
    assert why.startswith("slave 3 (A3): product code 0x00001234 found, 0x0000A802 configured")
    assert "'Other drive'" in why and "slaves[3]" in why


def test_a_wrong_revision_is_named_and_no_revision_accepts_any() -> None:
    cfg = _cfg()
    found = _found(cfg)
    found[0] = replace(found[0], revision=7)
    (why,) = identity_problems(found, cfg, "eth1")
    assert "slave 1 (A1): revision 0x00000007 found, 0x00010000 configured" in why
    any_rev = replace(cfg, slaves=(replace(cfg.slaves[0], revision=None), *cfg.slaves[1:]))
    assert identity_problems(found, any_rev, "eth1") == []


def test_a_missing_slave_is_named_with_what_to_check() -> None:
    cfg = _cfg()
    problems = identity_problems(_found(cfg)[:5], cfg, "eth1")
    assert problems[0].startswith("5 slaves answered on eth1, 7 are configured in cell.toml")
    assert "slave 6 (A6) (vendor 0x00E50E50 product 0x0000A802) did not answer" in problems[1]
    assert "slave 7 (DIO)" in problems[2]


def test_bring_up_refuses_a_segment_that_is_not_the_cell() -> None:
    m = FakeMaster()
    m.slaves[1].man = 0x99
    bus, _ = _bus(m)
    with pytest.raises(BusStartError, match=r"slave 2 \(A2\): vendor id 0x00000099 found"):
        bus.open()
    assert m.closed


def test_no_slave_answering_is_said_so() -> None:
    bus, m = _bus(FakeMaster(identities=[]))
    with pytest.raises(BusStartError, match="no EtherCAT slave answered on er50sfake"):
        bus.open()
    assert m.closed


# ---- bring-up ----------------------------------------------------------------------------------
def test_bring_up_assigns_the_csp_pdos_by_sdo_and_reaches_op() -> None:
    bus, m = _bus()
    inputs = bus.open()
    d = m.slaves[0]
    assert d.sdo[(0x1600, 0)] == b"\x03"
    assert [struct.unpack("<I", d.sdo[(0x1600, i)])[0] for i in (1, 2, 3)] == [
        0x60400010, 0x607A0020, 0x60600008]
    assert [struct.unpack("<I", d.sdo[(0x1A00, i)])[0] for i in range(1, 6)] == [
        0x60410010, 0x60640020, 0x60610008, 0x603F0010, 0x60F40020]
    assert d.sdo[(0x1C12, 1)] == struct.pack("<H", 0x1600) and d.sdo[(0x1C12, 0)] == b"\x01"
    assert d.sdo[(0x1C13, 1)] == struct.pack("<H", 0x1A00)
    assert d.sync0_ns == 2_000_000 and m.slaves[6].sync0_ns is None   # DIO: no DC
    assert m.slaves[6].sdo == {}                                       # fixed PDOs
    assert all(s.state == STATE_OP for s in m.slaves)
    assert inputs.link_ok and inputs.statusword == [0x0250] * 6
    # The first outputs: disable voltage, CSP, target = actual.
    assert struct.unpack("<Hib", d.output) == (0, 0, 8)
    bus.close()
    assert m.closed


def test_a_drive_that_cannot_map_the_following_error_is_mapped_without_it() -> None:
    m = FakeMaster()
    m.slaves[3].refuse.add((0x1A00, 5))
    bus, _ = _bus(m)
    bus.open()
    assert m.slaves[3].sdo[(0x1A00, 0)] == b"\x04"
    assert any("slave 4 (A4): 0x60F4 following error not mapped" in t
               for t in bus.take_messages())
    bus.exchange(BusOutputs(), 0.002)
    assert bus.following_error[0] == 7 and bus.following_error[3] == 0
    bus.close()


def test_a_refused_pdo_assignment_names_the_slave_and_the_object() -> None:
    m = FakeMaster()
    m.slaves[4].refuse.add((0x1600, 2))
    bus, _ = _bus(m)
    with pytest.raises(BusStartError, match=r"slave 5 \(A5\): SDO write 0x1600 failed:.*"
                                            r"abort_code 0x6040041"):
        bus.open()


def test_a_slave_stuck_in_safe_op_is_named_with_its_al_status() -> None:
    m = FakeMaster()

    def stuck(state: int, timeout: int = 50000) -> int:
        m.slaves[1].state = STATE_SAFEOP | 0x10
        m.slaves[1].al_status = 0x001B
        return STATE_SAFEOP

    m.write_state = lambda: setattr(m, "state_check", stuck) or 1   # type: ignore[method-assign]
    bus, _ = _bus(m)
    import er50hmi.fieldbus.soem as soem

    old = soem.OP_TIMEOUT_S
    soem.OP_TIMEOUT_S = 0.05
    try:
        with pytest.raises(BusStartError, match=r"did not reach OP.*slave 2 \(A2\) is in "
                                                r"SAFE-OP \+ ERROR, AL status 0x001B"):
            bus.open()
    finally:
        soem.OP_TIMEOUT_S = old


# ---- the cycle ------------------------------------------------------------------------------
def test_counts_go_through_offset_and_direction_both_ways() -> None:
    cfg = _cfg()
    axes = list(cfg.axes)
    axes[1] = replace(axes[1], direction=-1, offset_counts=1_000_000)
    axes[2] = replace(axes[2], offset_counts=2**31 - 10)        # wraps as a drive's int32
    m = FakeMaster()
    bus = SoemBus(replace(cfg, axes=tuple(axes)), CPD, master_factory=lambda: m)
    m.slaves[1].raw_position = 1_000_000 - 5000     # 5000 counts from zero, direction -1
    m.slaves[2].raw_position = -(2**31) + 5          # 15 counts past the offset, wrapped
    inputs = bus.open()
    assert inputs.position_actual[1] == 5000
    assert inputs.position_actual[2] == 15
    out = BusOutputs(target_position=[0, 6000, 20, 0, 0, 0], controlword=[0x0F] * 6)
    bus.exchange(out, 0.002)
    assert struct.unpack("<Hib", m.slaves[1].output) == (0x0F, 1_000_000 - 6000, 8)
    assert struct.unpack("<Hib", m.slaves[2].output)[1] == -(2**31) + 10
    bus.close()


def test_a_drive_scaled_unlike_the_robot_file_is_converted() -> None:
    cfg = _cfg()
    axes = list(cfg.axes)
    axes[0] = replace(axes[0], counts_per_rev=axes[0].counts_per_rev // 2)   # half the counts
    m = FakeMaster()
    bus = SoemBus(replace(cfg, axes=tuple(axes)), CPD, master_factory=lambda: m)
    m.slaves[0].raw_position = 1000
    assert bus.open().position_actual[0] == 2000
    bus.exchange(BusOutputs(target_position=[4000, 0, 0, 0, 0, 0]), 0.002)
    assert struct.unpack("<Hib", m.slaves[0].output)[1] == 2000
    bus.close()


def test_digital_io_goes_through_the_io_slave() -> None:
    bus, m = _bus()
    bus.open()
    m.slaves[6].din = 0b101
    inputs = bus.exchange(BusOutputs(digital_out=0x8001), 0.002)
    assert inputs.digital_in == 0b101
    assert struct.unpack("<H", m.slaves[6].output)[0] == 0x8001
    bus.close()


def test_an_isolated_lost_frame_keeps_the_last_good_inputs() -> None:
    bus, m = _bus()
    bus.open()
    m.slaves[0].raw_position = 100
    bus.exchange(BusOutputs(), 0.002)
    m.slaves[0].raw_position = 999
    m.lose = 1
    inputs = bus.exchange(BusOutputs(), 0.002)
    assert inputs.link_ok and inputs.missed_frames == 1
    assert inputs.position_actual[0] == 100
    inputs = bus.exchange(BusOutputs(), 0.002)
    assert inputs.link_ok and inputs.missed_frames == 0 and inputs.position_actual[0] == 999
    bus.close()


def test_misses_past_the_window_lose_the_link_naming_the_slave() -> None:
    bus, m = _bus(lost_frame_window_s=0.010)
    bus.open()
    m.slaves[4].answers = False
    m.lose = 100
    for _ in range(5):                     # 10 ms: inside the window
        inputs = bus.exchange(BusOutputs(), 0.002)
        assert inputs.link_ok
    assert bus.diagnose() == "slave 5 (A5)"   # what the diagnostics thread finds
    inputs = bus.exchange(BusOutputs(), 0.002)
    assert not inputs.link_ok
    assert inputs.link_error.startswith("slave 5 (A5) stopped answering: no complete frame "
                                        "for 12 ms (6 cycles")
    assert bus.take_messages() == ["slave 5 (A5) does not answer"]
    bus.diagnose()
    assert bus.take_messages() == []                     # said once, not every diagnosis
    for s in m.slaves[4:]:
        s.answers = False
    assert bus.diagnose() == ("slave 5 (A5) and the 2 slaves after it (the cable before "
                              "it?)")
    bus.close()


def test_reinit_brings_the_segment_back_with_the_drives_disabled() -> None:
    masters = [FakeMaster(), FakeMaster()]
    made = iter(masters)
    bus = SoemBus(_cfg(), CPD, master_factory=lambda: next(made))
    bus.open()
    masters[0].lose = 1000
    for _ in range(20):
        inputs = bus.exchange(BusOutputs(controlword=[0x0F] * 6), 0.002)
    assert not inputs.link_ok
    masters[1].slaves[0].raw_position = 42
    bus.reinit()
    assert masters[0].closed and masters[0].state == 1   # INIT requested on the old one
    assert struct.unpack("<Hib", masters[1].slaves[0].output) == (0, 42, 8)
    inputs = bus.exchange(BusOutputs(target_position=[42, 0, 0, 0, 0, 0]), 0.002)
    assert inputs.link_ok and inputs.position_actual[0] == 42
    bus.close()


def test_exchange_refuses_misuse() -> None:
    bus, _ = _bus()
    with pytest.raises(RuntimeError, match="not open"):
        bus.exchange(BusOutputs(), 0.002)
    bus.open()
    with pytest.raises(ValueError, match="dt_s"):
        bus.exchange(BusOutputs(), 0.0)
    bus.close()


def test_start_reinit_runs_beside_the_cycle_until_the_link_is_back() -> None:
    import time

    masters = [FakeMaster(), FakeMaster()]
    made = iter(masters)
    bus = SoemBus(_cfg(), CPD, master_factory=lambda: next(made))
    bus.open()
    masters[0].lose = 10_000
    out = BusOutputs()
    inputs = bus.exchange(out, 0.002)
    while inputs.link_ok:
        inputs = bus.exchange(out, 0.002)
    assert bus.start_reinit()
    assert not bus.start_reinit() or not bus.reinitialising   # one at a time
    deadline = time.monotonic() + 5.0
    while (not inputs.link_ok or bus.reinitialising) and time.monotonic() < deadline:
        inputs = bus.exchange(out, 0.002)    # never raises while the bus is rebuilt
        time.sleep(0.001)
    assert inputs.link_ok and not bus.reinitialising and masters[0].closed
    bus.close()
