"""The command line of the virtual cell: ``main(argv)`` runs it.

``python -m er50hmi.vcell --ifname IF [--drives 6] [--control PATH]`` (and the
``er50hmi vcell`` subcommand, which calls :func:`main`) runs until Ctrl-C or
SIGTERM (or the control command ``shutdown``), then closes its sockets and
removes the control socket file. Prints one line ``vcell ready: ...`` to
stdout once it answers frames. Exit status: 0 after a clean stop, 2 for a bad
argument or an interface it cannot open, 1 when the interface fails later.
"""

from __future__ import annotations

import argparse
import signal
import sys
from collections.abc import Sequence

from er50hmi.vcell.esc import DEFAULT_WATCHDOG_MS


def _mask(text: str) -> int:
    try:
        value = int(text, 0)
    except ValueError:
        value = -1
    if not 0 <= value <= 0xFFFF:
        raise argparse.ArgumentTypeError(f"{text!r} is not a 16-bit mask such as 0xFF00")
    return value


def main(argv: Sequence[str] | None = None, prog: str = "python -m er50hmi.vcell") -> int:
    p = argparse.ArgumentParser(prog=prog,
                                description="Virtual EtherCAT cell: N CiA 402 drives and a "
                                            "16/16 digital I/O terminal on a network interface.")
    p.add_argument("--ifname", required=True, help="network interface to answer frames on")
    p.add_argument("--drives", type=int, default=6, help="number of drives (default 6)")
    p.add_argument("--no-dio", action="store_true", help="leave out the DIO terminal")
    p.add_argument("--control", metavar="PATH", help="Unix socket for fault injection")
    p.add_argument("--no-emergencies", action="store_true",
                   help="drives do not send CoE emergency messages on faults")
    p.add_argument("--loopback", metavar="MASK", type=_mask, default=0,
                   help="wire DO n back to DI n for the bits of MASK (e.g. 0xFF00)")
    p.add_argument("--complete-access", action="store_true",
                   help="drives advertise SDO complete access (SOEM then reads the PDO "
                        "configuration that way)")
    p.add_argument("--watchdog-ms", type=float, default=DEFAULT_WATCHDOG_MS, metavar="MS",
                   help="the process-data watchdog the slaves power up with (default "
                        f"{DEFAULT_WATCHDOG_MS:g} ms, 1..6500; a master may set another)")
    args = p.parse_args(argv)

    from er50hmi.vcell.server import CellServer, VirtualCell
    try:
        cell = VirtualCell(args.drives, dio=not args.no_dio,
                           emergencies=not args.no_emergencies,
                           complete_access=args.complete_access, loopback=args.loopback,
                           watchdog_ms=args.watchdog_ms)
        server = CellServer(cell, args.ifname, args.control)
    except (ValueError, OSError) as exc:
        print(f"vcell: {exc}", file=sys.stderr)
        return 2

    def _stop(_signum: int, _frame: object) -> None:
        server.stop()

    signal.signal(signal.SIGTERM, _stop)
    signal.signal(signal.SIGINT, _stop)
    print(f"vcell ready: {len(cell.slaves)} slaves ({len(cell.drives)} drives"
          f"{', 1 DIO' if cell.dio else ''}) on {args.ifname}"
          f"{f', control {args.control}' if args.control else ''}", flush=True)
    try:
        server.serve()
    except OSError as exc:
        print(f"vcell: {exc}", file=sys.stderr)
        return 1
    print("vcell stopped", flush=True)
    return 0

