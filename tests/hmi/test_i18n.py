"""Translations: every tr() string lupdate finds has a finished Chinese translation in the
.ts and the compiled .qm; the core reasons are translated too; started in Chinese the
window, the E-stop, tooltips of disabled buttons and the event list are Chinese."""

from __future__ import annotations

import re
import subprocess
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

from PySide6.QtCore import QTranslator

from er50hmi.hmi import i18n
from er50hmi.motion import commands as c
from tests.hmi.conftest import make_hmi

TS = i18n.translations_dir() / "er50hmi_zh_CN.ts"
_PLACEHOLDER = re.compile(r"\{\d+(?::[^}]*)?\}")


def _messages(path: Path) -> dict[tuple[str, str], tuple[str, str]]:
    """(context, source) -> (translation type, translation text)."""
    out = {}
    for ctx in ET.parse(path).getroot().iter("context"):
        name = ctx.findtext("name") or ""
        for msg in ctx.iter("message"):
            tr = msg.find("translation")
            assert tr is not None
            out[(name, msg.findtext("source") or "")] = (tr.get("type", ""), tr.text or "")
    return out


def test_every_string_is_translated_in_the_ts_and_the_qm(qapp, tmp_path):
    committed = _messages(TS)
    # What lupdate finds in the HMI's sources now (other pages may have added strings).
    fresh = tmp_path / "fresh.ts"
    root = Path(i18n.__file__).resolve().parents[2]
    files = [str(p.relative_to(root)) for p in i18n.hmi_sources()]
    subprocess.run([str(Path(sys.executable).with_name("pyside6-lupdate")), *files, "-ts",
                    str(fresh), "-locations", "none", "-silent"], check=True, cwd=root)
    found = set(_messages(fresh))
    assert len(found) > 200
    core = {(i18n.CORE_CONTEXT, s) for s in i18n.core_strings() + i18n.core_templates()}
    missing = sorted((found | core) - {k for k, (kind, text) in committed.items()
                                       if kind == "" and text.strip()})
    assert not missing, (f"{len(missing)} strings without a finished translation (run "
                         f"python -m er50hmi.hmi.i18n update, translate, build): {missing[:10]}")
    for (_, src), (_, text) in committed.items():
        assert sorted(_PLACEHOLDER.findall(src)) == sorted(_PLACEHOLDER.findall(text)), (
            f"placeholders differ: {src!r} -> {text!r}")
    qm = QTranslator()
    assert qm.load(str(TS.with_suffix(".qm")))
    stale = [(ctx, src) for ctx, src in sorted(found | core)
             if not qm.translate(ctx, src)]
    assert not stale, f"the .qm lacks {len(stale)} translations (build it): {stale[:10]}"


def test_started_in_chinese_window_tooltips_reasons_and_events(qtbot, tmp_path):
    gen = make_hmi(qtbot, tmp_path, lang="zh_CN")
    h = next(gen)
    try:
        w = h.window
        assert w.windowTitle() == "er50hmi — 埃夫特 ER50"
        assert w.safety.estop.text() == "急停"
        assert w.safety.power.text() == "上电"
        assert [w.nav.item(i).text() for i in range(3)] == ["示教", "关节点动", "笛卡尔点动"]
        # A disabled button's tooltip: the guard's reason in Chinese.
        h.wait(lambda: not w.safety.reset.isEnabled(), 3, "Reset disabled")
        assert w.safety.reset.toolTip() == "无需复位：没有错误"
        # Formatted reasons and the executor's joined ones.
        assert i18n.reason_text("J2 is at its range limit 150 deg: jog it the other way") \
            == "J2 已到达行程极限 150 度：请向反方向点动"
        assert i18n.reason_text("the program is paused: stop it first") == "程序已暂停：请先停止"
        assert i18n.reason_text("something nobody translated") == "something nobody translated"
        # A refusal in the event list, with its reason translated.
        page = h.page("events")
        h.controller.send(c.Power(on=False))
        want = "Power 被拒绝：驱动器已经下电"

        def texts():
            return [page.proxy.index(r, 3).data() for r in range(page.proxy.rowCount())]

        h.wait(lambda: want in texts(), 5, "the refusal in Chinese")
        assert page.proxy.index(texts().index(want), 1).data() == "警告"
        assert page.severity_boxes[next(iter(page.severity_boxes))].text() == "信息"
    finally:
        gen.close()
        i18n.install("en")
