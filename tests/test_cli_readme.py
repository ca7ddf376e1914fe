"""The README's command-line examples work when pasted, and the reference experiment among
them meets its targets (SPEC section 5: the counterpart of the published Table 3).

Every ``er50hmi ...`` line of the README's "Command line" section runs in a shell, in
a scratch folder holding a copy of ``programs/``, with the venv's ``bin`` on PATH (as
the README says) and ``--dir`` pointing at a scratch programs folder.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest

from er50hmi.motion.recorder import COLUMNS

ROOT = Path(__file__).resolve().parent.parent
README = ROOT / "README.md"


def readme_commands() -> list[str]:
    """The ``er50hmi`` lines of the README's "Command line" code blocks, continuations joined."""
    text = README.read_text(encoding="utf-8")
    section = text.split("\n## Command line\n", 1)[1].split("\n## ", 1)[0]
    commands: list[str] = []
    pending = ""
    for line in section.splitlines():
        if not line.startswith("    "):
            continue
        code = line.strip()
        if pending:
            code = pending + " " + code
            pending = ""
        if code.endswith("\\"):
            pending = code[:-1].rstrip()
            continue
        if code.startswith("er50hmi "):
            commands.append(code)
    return commands


@dataclass(frozen=True)
class Pasted:
    command: str
    returncode: int
    stdout: str
    stderr: str


@pytest.fixture(scope="module")
def pasted(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, list[Pasted]]:
    work = tmp_path_factory.mktemp("readme")
    shutil.copytree(ROOT / "programs", work / "programs")
    folder = work / "my-programs"
    folder.mkdir()  # a folder named by --dir must exist (only the default one is created)
    env = dict(os.environ, XDG_DATA_HOME=str(work / "data"),
               PATH=f"{Path(sys.executable).parent}{os.pathsep}{os.environ.get('PATH', '')}")
    results = []
    for command in readme_commands():
        # --dir right after the program name: options go before the command too.
        line = command.replace("er50hmi ", f"er50hmi --dir {folder} ", 1)
        res = subprocess.run(["bash", "-c", line], cwd=work, env=env, capture_output=True,
                             text=True, timeout=300)
        results.append(Pasted(command, res.returncode, res.stdout, res.stderr))
    return work, results


def test_readme_says_how_to_reach_the_command() -> None:
    text = README.read_text(encoding="utf-8")
    assert ".venv/bin/er50hmi" in text and "PATH" in text
    commands = readme_commands()
    assert len(commands) >= 15
    for command in commands:
        assert "|" not in command.split("#", 1)[0], f"shorthand or pipe in: {command}"


def test_every_readme_command_works_when_pasted(pasted: tuple[Path, list[Pasted]]) -> None:
    work, results = pasted
    failed = [f"{r.command}\n  exit {r.returncode}: {r.stderr.strip()}" for r in results
              if r.returncode != 0 or r.stderr]
    assert not failed, "\n".join(failed)
    by_command = {r.command.split("#", 1)[0].strip(): r for r in results}
    listed = by_command["er50hmi points cell1 list"].stdout
    assert "P0 (line 1)" in listed and "Pick (line 2)" in listed
    shown = by_command["er50hmi programs show cell1"].stdout
    assert "Point Pick = " in shown and "Home" not in shown
    assert "checked 1 file: 0 errors" in by_command["er50hmi check cell1"].stdout
    assert not (work / "data").exists()  # --dir was honoured: the user folder is untouched


def test_reference_experiment_meets_its_targets(pasted: tuple[Path, list[Pasted]]) -> None:
    """The README's paper-experiment command, run above under --fast: its files."""
    work, results = pasted
    assert any("run programs/paper_experiment.txt" in r.command for r in results)
    trace, report, plot = work / "trace.csv", work / "report.md", work / "path.png"
    text = report.read_text(encoding="utf-8")
    errors = {}
    for row in text.splitlines():
        cells = [c.strip() for c in row.strip("|").split("|")]
        if len(cells) == 5 and cells[0] in ("P0", "P1", "P2", "P3"):
            errors[cells[0]] = float(cells[4])
    assert set(errors) == {"P0", "P1", "P2", "P3"}
    assert all(e <= 0.01 for e in errors.values()), errors
    assert "Commanded path within 0.001 mm of the ideal line / circle: met" in text
    assert plot.stat().st_size > 10_000 and plot.read_bytes()[:4] == b"\x89PNG"
    with trace.open(encoding="utf-8") as f:
        assert tuple(f.readline().strip().split(",")) == COLUMNS
    data = np.loadtxt(trace, delimiter=",", skiprows=1)
    dt = np.diff(data[:, 0])
    assert np.allclose(dt, 0.002, atol=1e-9)  # one row per cycle, none lost
    assert data[-1, 0] > 340.0  # the 348 s of motion at 5 mm/s (plus the approach)
