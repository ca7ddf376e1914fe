"""The numbers the virtual EtherCAT cell and the pysoem backend share.

Owns the identities (vendor id, product code, revision) of the virtual slaves,
their sync-manager layout, the CSP process-data mapping of the drive (the
objects, their order, sizes and byte offsets in the PDO image) and the
default wiring of the digital inputs of the virtual cell. Plain constants,
no I/O: the cell configuration, the backend and the tests import them so
that they all speak the same numbers.

ASSUMPTION: the vendor id and product codes below are the virtual cell's own
(made up, not ETG-registered); a real cell configuration lists the real
drives' identities (read them with ``er50hmi`` bring-up or any EtherCAT
master's scan).
"""

from __future__ import annotations

from typing import NamedTuple


class Identity(NamedTuple):
    """What object 0x1018 and the SII EEPROM (words 0x08..0x0F) report."""

    vendor_id: int
    product_code: int
    revision: int
    serial: int = 0


# ---- identities ------------------------------------------------------------------
VENDOR_ID = 0x00E50E50
DRIVE_PRODUCT_CODE = 0x0000A802    # "CoolA8-like CiA 402 servo drive, virtual"
DRIVE_REVISION = 0x00010000
DIO_PRODUCT_CODE = 0x00001616      # 16 digital inputs, 16 digital outputs
DIO_REVISION = 0x00010000

DRIVE_IDENTITY = Identity(VENDOR_ID, DRIVE_PRODUCT_CODE, DRIVE_REVISION)
DIO_IDENTITY = Identity(VENDOR_ID, DIO_PRODUCT_CODE, DIO_REVISION)

DRIVE_NAME = "ER50 virtual CSP drive"
DIO_NAME = "ER50 virtual DIO 16/16"

# CiA 301 object 0x1000 device type of the drive: profile 402, servo drive.
DRIVE_DEVICE_TYPE = 0x00020192
DIO_DEVICE_TYPE = 0x00030191  # profile 401, digital in + out (not reachable: no mailbox)

# ---- sync managers (physical addresses in the slave's process RAM) ------------------
MBX_OUT_ADDR = 0x1000   # SM0: master -> slave mailbox
MBX_IN_ADDR = 0x1080    # SM1: slave -> master mailbox
MBX_SIZE = 128
DRIVE_SM2_ADDR = 0x1100  # RxPDO (outputs)
DRIVE_SM3_ADDR = 0x1180  # TxPDO (inputs)
DIO_SM0_ADDR = 0x0F00    # DIO outputs (no mailbox)
DIO_SM1_ADDR = 0x1000    # DIO inputs

# ---- the drive's CSP mapping (objects 0x1600 / 0x1A00, assigned by 0x1C12 / 0x1C13) ----
OD_CONTROLWORD = 0x6040
OD_STATUSWORD = 0x6041
OD_MODE_OF_OPERATION = 0x6060
OD_MODE_DISPLAY = 0x6061
OD_ERROR_CODE = 0x603F
OD_POSITION_ACTUAL = 0x6064
OD_TARGET_POSITION = 0x607A
OD_FOLLOWING_ERROR = 0x60F4
OD_RXPDO_MAP = 0x1600
OD_TXPDO_MAP = 0x1A00
OD_RXPDO_ASSIGN = 0x1C12
OD_TXPDO_ASSIGN = 0x1C13

# (index, subindex, bit length) in PDO order, as 0x1600/0x1A00 entries 0xIIIISSLL.
CSP_RXPDO: tuple[tuple[int, int, int], ...] = (
    (OD_CONTROLWORD, 0, 16),
    (OD_TARGET_POSITION, 0, 32),
    (OD_MODE_OF_OPERATION, 0, 8),
)
CSP_TXPDO: tuple[tuple[int, int, int], ...] = (
    (OD_STATUSWORD, 0, 16),
    (OD_POSITION_ACTUAL, 0, 32),
    (OD_MODE_DISPLAY, 0, 8),
    (OD_ERROR_CODE, 0, 16),
    (OD_FOLLOWING_ERROR, 0, 32),
)


def pdo_entry(index: int, subindex: int, bits: int) -> int:
    """A mapping entry as written to 0x16xx/0x1Axx: index << 16 | subindex << 8 | bits."""
    return (index << 16) | (subindex << 8) | bits


CSP_RXPDO_ENTRIES = tuple(pdo_entry(*e) for e in CSP_RXPDO)
CSP_TXPDO_ENTRIES = tuple(pdo_entry(*e) for e in CSP_TXPDO)

# Byte offsets in slave.output / slave.input with the default mapping
# (struct formats little endian: RxPDO "<HiB", TxPDO "<HiBHi").
RX_CONTROLWORD_OFS = 0
RX_TARGET_POSITION_OFS = 2
RX_MODE_OFS = 6
RXPDO_BYTES = 7
RXPDO_STRUCT = "<HiB"   # mode of operation is signed: use "<Hib" to pack a negative one
TX_STATUSWORD_OFS = 0
TX_POSITION_ACTUAL_OFS = 2
TX_MODE_DISPLAY_OFS = 6
TX_ERROR_CODE_OFS = 7
TX_FOLLOWING_ERROR_OFS = 9
TXPDO_BYTES = 13
TXPDO_STRUCT = "<HibHi"

# ---- the DIO slave: 16 inputs (SM1, 2 bytes), 16 outputs (SM0, 2 bytes) ---------------
DIO_N_INPUTS = 16
DIO_N_OUTPUTS = 16
DIO_INPUT_BYTES = 2
DIO_OUTPUT_BYTES = 2

# Default wiring of the virtual cell's inputs, as bit numbers of the DIO's input
# word (bit n = cell.toml's DI n+1, which numbers inputs from 1). The cell
# configuration decides the real mapping; the virtual cell starts with the
# E-stop chain closed (healthy) and nothing else set.
DI_ESTOP_CHAIN = 0          # 1 = chain closed (no E-stop)
DI_ENABLE_MIDDLE = 1        # three-position enabling device, middle position
DI_ENABLE_PANIC = 2         # enabling device pressed through (panic)
DI_MODE_KEY_AUTO = 3        # mode key switch: 1 = AUTOMATIC
DEFAULT_DI = 1 << DI_ESTOP_CHAIN

# ---- AL status codes the cell produces --------------------------------------------
AL_NO_ERROR = 0x0000
AL_INVALID_STATE_CHANGE = 0x0011
AL_UNKNOWN_STATE = 0x0012
AL_BOOTSTRAP_NOT_SUPPORTED = 0x0013
AL_INVALID_MAILBOX_CONFIG = 0x0016
AL_SM_WATCHDOG = 0x001B
AL_INVALID_OUTPUT_CONFIG = 0x001D
AL_INVALID_INPUT_CONFIG = 0x001E
