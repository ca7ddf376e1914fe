"""The Jog (Cartesian) page (being built)."""

from __future__ import annotations

from er50hmi.hmi.pages.base import Page


class CartesianJogPage(Page):
    key = "jog-cartesian"

    def title(self) -> str:
        return self.tr("Jog (Cartesian)")
