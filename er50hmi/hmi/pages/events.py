"""The Events page (being built)."""

from __future__ import annotations

from er50hmi.hmi.pages.base import Page


class EventsPage(Page):
    key = "events"

    def title(self) -> str:
        return self.tr("Events")
