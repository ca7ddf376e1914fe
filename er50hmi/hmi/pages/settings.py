"""The Settings page (being built)."""

from __future__ import annotations

from er50hmi.hmi.pages.base import Page


class SettingsPage(Page):
    key = "settings"

    def title(self) -> str:
        return self.tr("Settings")
