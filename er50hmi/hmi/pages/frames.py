"""The Frames page (being built)."""

from __future__ import annotations

from er50hmi.hmi.pages.base import Page


class FramesPage(Page):
    key = "frames"

    def title(self) -> str:
        return self.tr("Frames")
