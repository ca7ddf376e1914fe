"""The HMI's languages: English (the source strings) and Simplified Chinese.

Owns loading the translations (``resources/translations/er50hmi_<lang>.qm``, built
from the ``.ts`` files by ``python -m er50hmi.hmi.i18n build``), choosing the
language (the setting, else the system locale), and translating texts that come
from the motion core (guard reasons, refusals, events, status warnings), which
are plain English strings: those are looked up in the ``core`` context (formatted
ones through templates), and shown as they are when unknown.

Keeping the translations current: ``python -m er50hmi.hmi.i18n update`` runs
pyside6-lupdate over every ``er50hmi/hmi/**/*.py`` into the ``.ts`` files (new
strings unfinished, vanished ones dropped), regenerates the ``core`` context from
the core's sources (keeping its translations), builds the ``.qm`` files and lists
every message still to translate. Translate those in the ``.ts`` (Qt Linguist:
``pyside6-linguist``), then ``build``. ``tests/hmi/test_i18n.py`` fails while any
string lupdate finds has no finished translation.
"""

from __future__ import annotations

import re
import sys
from pathlib import Path
from typing import Any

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
    _cache.clear()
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
    """A core message (guard reason, refusal) in the current language where known.

    Exact texts are looked up in the ``core`` context; a formatted reason (the
    guards' f-strings, e.g. "J2 is at its range limit 150 deg: ...") is matched
    against the templates of :func:`core_templates` and its values put back into the
    translated template; "a: b" joins of known parts (the executor's refusals) are
    translated part by part. Unknown texts are shown as they are."""
    if not text or not _installed:
        return text
    hit = _cache.get(text)
    if hit is not None:
        return hit
    out = _translate_core(text)
    if len(_cache) > 4096:
        _cache.clear()
    _cache[text] = out
    return out


_cache: dict[str, str] = {}


def _tr_core(text: str) -> str | None:
    out = QCoreApplication.translate(CORE_CONTEXT, text)
    return out if out != text else None


def _translate_core(text: str) -> str:
    out = _tr_core(text)
    if out is not None:
        return out
    for template, rx in _template_patterns():
        m = rx.fullmatch(text)
        if m is None:
            continue
        tr = _tr_core(template)
        if tr is None:
            break
        try:
            return tr.format(*(reason_text(g) for g in m.groups()))
        except (IndexError, KeyError, ValueError):
            break
    if ": " in text:
        head, tail = text.split(": ", 1)
        a, b = _tr_core(head), reason_text(tail)
        if a is not None and b != tail:
            return f"{a}：{b}"
    return text


def _sources() -> list[Path]:
    import er50hmi.motion.guards as g
    import er50hmi.program.executor as ex

    motion = Path(g.__file__ or "").parent
    return [Path(g.__file__ or ""), Path(ex.__file__ or ""), motion / "worker.py",
            motion / "handlers.py", motion / "cell.py", motion / "jogs.py",
            motion / "status_builder.py", Path(__file__).with_name("controller.py")]


# Calls whose message argument an operator reads: (function name, argument index).
_MESSAGE_CALLS = {"_no": -1, "Verdict": -1, "_event": -1, "_reply": -1, "Event": 3,
                  "_error_stop": -1, "_robot_ready": -1, "_mark_lost": -1,
                  "ControllerLost": -1}
# Words the core puts into its messages ("operating mode AUTOMATIC", "already in MANUAL").
_CORE_WORDS = ("MANUAL", "AUTOMATIC")


def _message_nodes(tree: Any) -> list[Any]:
    """The message expressions of the guards' verdicts, events and refusals."""
    import ast

    out = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Call):
            name = getattr(node.func, "id", "") or getattr(node.func, "attr", "")
            i = _MESSAGE_CALLS.get(name)
            if i is not None and len(node.args) > (i if i >= 0 else -i - 1):
                out.append(node.args[i])
        elif (isinstance(node, ast.Assign) and len(node.targets) == 1
              and (getattr(node.targets[0], "attr", "") == "failure"
                   or getattr(node.targets[0], "id", "") == "why")):
            out.append(node.value)      # the controller's "why it is not connected"
        elif isinstance(node, ast.FunctionDef) and (node.name.startswith("_needs")
                                                     or node.name.endswith("_refusal")):
            out.extend(sub.value for sub in ast.walk(node)
                       if isinstance(sub, ast.Return) and sub.value is not None)
        elif isinstance(node, ast.FunctionDef) and node.name == "warnings_at":
            # The status warnings (near a singularity or a limit).
            out.extend(sub.args[0] for sub in ast.walk(node)
                       if isinstance(sub, ast.Call) and getattr(sub.func, "attr", "") == "append"
                       and sub.args)
    return out


def _variants(node: Any) -> list[tuple[str, int]]:
    """The texts an expression can give, as (template, number of placeholders): a
    constant, an f-string (values become {0}, {1}, ...), either branch of ``a if c else
    b``, the texts of ``a or b``, and ``+`` of those; [] for anything else."""
    import ast

    if isinstance(node, ast.Constant):
        return [(str(node.value).replace("{", "{{").replace("}", "}}"), 0)] if isinstance(
            node.value, str) else []
    if isinstance(node, ast.JoinedStr):
        parts, n = [], 0
        for v in node.values:
            if isinstance(v, ast.Constant):
                parts.append(str(v.value).replace("{", "{{").replace("}", "}}"))
            else:
                parts.append(f"{{{n}}}")
                n += 1
        return [("".join(parts), n)]
    if isinstance(node, ast.IfExp):
        return _variants(node.body) + _variants(node.orelse)
    if isinstance(node, ast.BoolOp):      # crashed or "the motion worker thread ended"
        return [v for value in node.values for v in _variants(value)]
    if isinstance(node, ast.BinOp) and isinstance(node.op, ast.Add):
        out = []
        for left, nl in _variants(node.left):
            for right, nr in _variants(node.right):
                # Renumber the right side's placeholders after the left side's.
                shifted = re.sub(r"\{(\d+)\}", lambda m, nl=nl: f"{{{int(m.group(1)) + nl}}}",
                                 right)
                out.append((left + shifted, nl + nr))
        return out
    return []


def _core_messages() -> tuple[list[str], list[str]]:
    """(literal messages, templates) of :func:`_sources`."""
    import ast

    literals: list[str] = list(_CORE_WORDS)
    templates: list[str] = []
    for path in _sources():
        tree = ast.parse(path.read_text(encoding="utf-8"))
        nodes = _message_nodes(tree)
        if path.name == "executor.py":
            # refusal() joins a state text and the way out: "the program is paused: stop
            # it first"; both halves are translated on their own.
            for node in ast.walk(tree):
                if isinstance(node, ast.Assign) and any(
                        getattr(t, "id", "") == "_STATE_TEXT" for t in node.targets):
                    nodes.extend(getattr(node.value, "values", []))
                if isinstance(node, ast.FunctionDef) and node.name == "refusal":
                    nodes.extend(sub.value for sub in ast.walk(node)
                                 if isinstance(sub, ast.Assign))
        for node in nodes:
            for text, n in _variants(node):
                if n == 0:
                    text = text.replace("{{", "{").replace("}}", "}")
                    if text.strip() and text not in literals:
                        literals.append(text)
                    continue
                # Too little fixed text ("no {0} {1}") would match unrelated messages.
                fixed = re.sub(r"\{\d+\}", "", text)
                if text not in templates and len(fixed.replace(" ", "")) >= 8:
                    templates.append(text)
    return literals, templates


def core_strings() -> list[str]:
    """The literal reasons of the guards and executor controls, the motion core's event
    and refusal texts and the controller's "not connected" verdicts (``core`` context)."""
    return _core_messages()[0]


def core_templates() -> list[str]:
    """The formatted reasons and events (f-strings) of the same sources as templates with
    ``{0}``, ``{1}``, ... where the values go (a translation keeps the placeholders)."""
    return _core_messages()[1]


_patterns: list[tuple[str, re.Pattern[str]]] = []


def _template_patterns() -> list[tuple[str, re.Pattern[str]]]:
    if not _patterns:
        # The most specific first: the longest fixed text.
        for t in sorted(core_templates(), key=lambda t: -len(re.sub(r"\{\d+\}", "", t))):
            pieces = re.split(r"(\{\d+\})", t)
            rx = "".join("(.+?)" if re.fullmatch(r"\{\d+\}", p) else
                         re.escape(p.replace("{{", "{").replace("}}", "}")) for p in pieces)
            _patterns.append((t, re.compile(rx, re.DOTALL)))
    return _patterns


# ---- the .ts files -------------------------------------------------------------------------
def hmi_sources() -> list[Path]:
    """Every Python file of the HMI package (what lupdate scans)."""
    return sorted(Path(__file__).resolve().parent.rglob("*.py"))


def _read_ts(path: Path) -> dict[tuple[str, str], str]:
    """(context, source) -> finished translation of a .ts file."""
    import xml.etree.ElementTree as ET

    if not path.is_file():
        return {}
    out: dict[tuple[str, str], str] = {}
    for ctx in ET.parse(path).getroot().iter("context"):
        name = ctx.findtext("name") or ""
        for msg in ctx.iter("message"):
            tr = msg.find("translation")
            src = msg.findtext("source") or ""
            if tr is not None and tr.text and tr.get("type") not in ("unfinished", "vanished",
                                                                      "obsolete"):
                out[(name, src)] = tr.text
    return out


def _write_core_context(path: Path, old: dict[tuple[str, str], str]) -> None:
    """Replace the ``core`` context of ``path`` by the core reasons and templates, keeping
    the translations they had (lupdate cannot see them: they are not ``tr()`` calls)."""
    import xml.etree.ElementTree as ET

    tree = ET.parse(path)
    root = tree.getroot()
    for ctx in list(root.iter("context")):
        if ctx.findtext("name") == CORE_CONTEXT:
            root.remove(ctx)
    ctx = ET.SubElement(root, "context")
    ET.SubElement(ctx, "name").text = CORE_CONTEXT
    for src in core_strings() + core_templates():
        msg = ET.SubElement(ctx, "message")
        ET.SubElement(msg, "source").text = src
        tr = ET.SubElement(msg, "translation")
        text = old.get((CORE_CONTEXT, src))
        if text:
            tr.text = text
        else:
            tr.set("type", "unfinished")
    ET.indent(tree, space="    ")
    body = ET.tostring(root, encoding="unicode")
    path.write_text('<?xml version="1.0" encoding="utf-8"?>\n<!DOCTYPE TS>\n' + body + "\n",
                    encoding="utf-8")


def unfinished(path: Path) -> list[tuple[str, str]]:
    """(context, source) of every message of ``path`` without a finished translation."""
    import xml.etree.ElementTree as ET

    out: list[tuple[str, str]] = []
    for ctx in ET.parse(path).getroot().iter("context"):
        name = ctx.findtext("name") or ""
        for msg in ctx.iter("message"):
            tr = msg.find("translation")
            if tr is None or tr.get("type") == "unfinished" or not (tr.text or "").strip():
                out.append((name, msg.findtext("source") or ""))
    return out


def _tool(name: str) -> str:
    return str(Path(sys.executable).with_name(name))


def update() -> int:
    """lupdate over the HMI's sources into every .ts (new strings unfinished, vanished ones
    dropped), the ``core`` context regenerated, then the .qm files built; prints what is
    left to translate. Returns the number of unfinished messages."""
    import subprocess

    root = Path(__file__).resolve().parents[2]
    left = 0
    for lang in LANGUAGES:
        if lang == "en":
            continue
        ts = translations_dir() / f"er50hmi_{lang}.ts"
        old = _read_ts(ts)
        files = [str(p.relative_to(root)) for p in hmi_sources()]
        subprocess.run([_tool("pyside6-lupdate"), *files, "-ts", str(ts), "-no-obsolete",
                        "-locations", "none", "-target-language", lang], check=True, cwd=root)
        _write_core_context(ts, old)
        todo = unfinished(ts)
        left += len(todo)
        for ctx, src in todo:
            print(f"unfinished {lang} [{ctx}] {src!r}")
    build()
    return left


def build() -> None:
    """Compile the .ts files to .qm with pyside6-lrelease."""
    import subprocess

    for ts in sorted(translations_dir().glob("*.ts")):
        subprocess.run([_tool("pyside6-lrelease"), str(ts), "-qm", str(ts.with_suffix(".qm"))],
                       check=True)


def main(argv: list[str]) -> int:
    """``update``: lupdate + the core context + build, listing what is left to translate;
    ``build``: compile the .ts files to .qm."""
    if argv[:1] == ["build"]:
        build()
        return 0
    if argv[:1] == ["update"]:
        update()
        return 0
    print("usage: python -m er50hmi.hmi.i18n update|build", file=sys.stderr)
    return 2


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
