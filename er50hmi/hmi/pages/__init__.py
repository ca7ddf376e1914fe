"""The HMI's pages, in navigation order (one module each)."""

from __future__ import annotations

from er50hmi.hmi.pages.base import Page
from er50hmi.hmi.pages.events import EventsPage
from er50hmi.hmi.pages.frames import FramesPage
from er50hmi.hmi.pages.io import IoPage
from er50hmi.hmi.pages.jog_cartesian import CartesianJogPage
from er50hmi.hmi.pages.jog_joint import JointJogPage
from er50hmi.hmi.pages.program import ProgramPage
from er50hmi.hmi.pages.settings import SettingsPage
from er50hmi.hmi.pages.teach import TeachPage

PAGE_CLASSES: tuple[type[Page], ...] = (
    TeachPage, JointJogPage, CartesianJogPage, ProgramPage, FramesPage, IoPage,
    SettingsPage, EventsPage)
PAGE_KEYS = tuple(p.key for p in PAGE_CLASSES)

__all__ = ["PAGE_CLASSES", "PAGE_KEYS", "Page"]
