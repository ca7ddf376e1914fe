"""What every page is built with: the controller, the cell's files, settings, and the hub.

Owns :class:`AppContext` (handed to each page's constructor), the :class:`Hub`
of cross-page signals (the Teach page adds lines to the editor's program, the
Program page shows a path preview in the 3D view, ...);
the open programs themselves are :mod:`er50hmi.hmi.document`.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

from PySide6.QtCore import QObject, QSettings, Signal

from er50hmi.program.files import ProgramStore

if TYPE_CHECKING:
    from er50hmi.app import CellPlan
    from er50hmi.cellfolder import CellFolder
    from er50hmi.hmi.controller import CellController


class Hub(QObject):
    """Signals between pages (none of them is about the robot: that is the controller's)."""

    show_page = Signal(str)                    # a page key: "teach", "jog-joint", ...
    program_document_changed = Signal(object)  # the current ProgramDocument or None
    insert_program_text = Signal(str)          # text for the editor, at its cursor
    preview_path = Signal(object)              # (N, 3) float array, base frame mm, or None
    executor_status = Signal(object)           # ExecutorStatus of the program run, or None
    language_changed = Signal(str)
    frames_changed = Signal()                  # the cell folder's frames were written
    settings_changed = Signal(str)             # a QSettings key the Settings page changed

    def __init__(self, parent: QObject | None = None) -> None:
        super().__init__(parent)
        # For a view made after the path was sent (the 3D view comes after the first frame).
        self.last_preview_path: object = None
        self.preview_path.connect(self._keep_preview)

    def _keep_preview(self, path: object) -> None:
        self.last_preview_path = path


@dataclass
class AppContext:
    controller: CellController
    plan: CellPlan
    cell_folder: CellFolder
    store: ProgramStore
    settings: QSettings
    hub: Hub
    bus_from_command_line: bool = False
    lang: str = "en"
    extra: dict[str, Any] = field(default_factory=dict)

    @property
    def robot(self) -> Any:
        return self.plan.robot
