"""The Jog (joint) page (being built)."""

from __future__ import annotations

from er50hmi.hmi.pages.base import Page


class JointJogPage(Page):
    key = "jog-joint"

    def title(self) -> str:
        return self.tr("Jog (joint)")
