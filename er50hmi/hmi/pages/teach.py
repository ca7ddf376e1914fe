"""The Teach page (being built)."""

from __future__ import annotations

from er50hmi.hmi.pages.base import Page


class TeachPage(Page):
    key = "teach"

    def title(self) -> str:
        return self.tr("Teach")
