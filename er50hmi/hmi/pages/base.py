"""The page contract: a QWidget built from the :class:`~er50hmi.hmi.context.AppContext`.

A page connects to the controller's signals in its constructor (never polls the
cell), enables its controls from the guards' verdicts, and rebuilds its visible
strings in :meth:`Page.retranslate` when the language changes.
"""

from __future__ import annotations

from PySide6.QtWidgets import QWidget

from er50hmi.hmi.context import AppContext


class Page(QWidget):
    key = ""            # the --page name: "teach", "jog-joint", ...

    def __init__(self, ctx: AppContext, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self.ctx = ctx
        self.setObjectName(f"page-{self.key}")

    def title(self) -> str:
        """The page's name in the navigation (translated)."""
        raise NotImplementedError

    def retranslate(self) -> None:
        """Re-set every visible string (called after a language change)."""

    def release_holds(self) -> None:
        """End any hold-to-run press on this page (the window lost focus, a dialog)."""
        from er50hmi.hmi.widgets import HoldButton

        for b in self.findChildren(HoldButton):
            b.end_hold()
