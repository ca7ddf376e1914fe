"""The virtual EtherCAT cell: software EtherCAT slaves on a network interface.

Answers raw EtherCAT frames so that a real master (pysoem / SOEM) brings N
virtual CiA 402 drives and a 16/16 digital I/O terminal up to OP and
exchanges process data with them. ``python -m er50hmi.vcell --ifname IF``
runs it; :mod:`er50hmi.vcell.identity` holds the numbers a master needs.

| module        | owns |
|---------------|------|
| `identity.py` | identities, SM addresses, the CSP PDO mapping, default DI wiring, AL codes |
| `frames.py`   | EtherCAT frame and datagram parsing/building |
| `esc.py`      | one slave's registers: AL state machine, SMs, FMMUs, SII access, DC |
| `sii.py`      | the SII EEPROM image |
| `coe.py`      | object dictionary, SDO server, PDO configuration objects |
| `drive.py`    | the CiA 402 drive application (around fieldbus.simdrive.SimDrive) |
| `dio.py`      | the digital I/O terminal application |
| `segment.py`  | the chain of slaves, addressing and working counters |
| `server.py`   | the raw socket, fault injection, the control socket and its client |
| `cli.py`      | `main(argv)`: the command line (`python -m er50hmi.vcell`, `er50hmi vcell`) |
"""
