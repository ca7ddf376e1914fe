"""The HMI's languages: English (the source strings) and Simplified Chinese.

Owns loading the translations (``resources/translations/er50hmi_<lang>.qm``, built
from the ``.ts`` files by ``python -m er50hmi.hmi.i18n build``), choosing the
language (the setting, else the system locale), and translating texts that come
from the motion core (guard reasons, refusals), which are plain English strings:
those are looked up in the ``core`` context, and shown as they are when unknown.
"""

from __future__ import annotations

import sys
from pathlib import Path

from PySide6.QtCore import QCoreApplication, QLocale, QTranslator

from er50hmi.paths import resources_dir

LANGUAGES = {"en": "English", "zh_CN": "简体中文"}
CORE_CONTEXT = "core"
_installed: list[QTranslator] = []


def translations_dir() -> Path:
    return resources_dir() / "translations"


def system_language() -> str:
    name = QLocale.system().name()  # "zh_CN", "en_US", ...
    return "zh_CN" if name.startswith("zh") else "en"


def install(lang: str) -> str:
    """Install the translator for ``lang`` ("en", "zh_CN", or "" for the system's);
    returns the language in effect."""
    app = QCoreApplication.instance()
    assert app is not None, "install() needs the QApplication"
    lang = lang or system_language()
    if lang not in LANGUAGES:
        lang = "en"
    for t in _installed:
        app.removeTranslator(t)
    _installed.clear()
    if lang != "en":
        t = QTranslator(app)
        if t.load(str(translations_dir() / f"er50hmi_{lang}.qm")):
            app.installTranslator(t)
            _installed.append(t)
        qt = QTranslator(app)
        from PySide6.QtCore import QLibraryInfo

        if qt.load(f"qtbase_{lang}", QLibraryInfo.path(QLibraryInfo.LibraryPath.TranslationsPath)):
            app.installTranslator(qt)
            _installed.append(qt)
    return lang


def reason_text(text: str) -> str:
    """A core message (guard reason, refusal) in the current language where known."""
    if not text:
        return text
    return QCoreApplication.translate(CORE_CONTEXT, text)


def core_strings() -> list[str]:
    """The literal reasons of the guards and executor controls, for the ``core`` context."""
    import ast

    import er50hmi.motion.guards as g
    import er50hmi.program.executor as ex

    found: list[str] = []
    for mod in (g, ex):
        tree = ast.parse(Path(mod.__file__ or "").read_text(encoding="utf-8"))
        for node in ast.walk(tree):
            if (isinstance(node, ast.Call) and getattr(node.func, "id", "") in ("_no", "Verdict")
                    and node.args and isinstance(node.args[-1], ast.Constant)
                    and isinstance(node.args[-1].value, str) and node.args[-1].value
                    and node.args[-1].value not in found):
                found.append(node.args[-1].value)
    return found


def main(argv: list[str]) -> int:
    """``build``: compile the .ts files to .qm with pyside6-lrelease."""
    import subprocess

    if argv[:1] != ["build"]:
        print("usage: python -m er50hmi.hmi.i18n build", file=sys.stderr)
        return 2
    tool = Path(sys.executable).with_name("pyside6-lrelease")
    for ts in sorted(translations_dir().glob("*.ts")):
        subprocess.run([str(tool), str(ts), "-qm", str(ts.with_suffix(".qm"))], check=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
