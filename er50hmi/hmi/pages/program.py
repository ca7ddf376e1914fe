"""The Program page (being built)."""

from __future__ import annotations

from er50hmi.hmi.pages.base import Page


class ProgramPage(Page):
    key = "program"

    def title(self) -> str:
        return self.tr("Program")
