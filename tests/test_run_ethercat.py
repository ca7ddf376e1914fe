"""``er50hmi run --bus soem``: a program with motion and digital I/O runs in real time
through the motion process over the real pysoem master against the virtual EtherCAT
cell (its own process, on a veth pair), and its outputs reach the I/O terminal."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

from tests.fieldbus.test_soem_vcell import _cell_dir
from tests.vcell.conftest import vcell, veth  # noqa: F401  (fixtures)

ROOT = Path(__file__).resolve().parents[1]


def _wide_window(tmp_path: Path, ifname: str) -> str:
    """A cell folder for the virtual cell: its cell.toml with the 150 ms lost-frame window
    the Python slave needs on a loaded test machine (the 20 ms rule is tested on the bus)."""
    folder = tmp_path / "cell"
    folder.mkdir(exist_ok=True)
    return _cell_dir(folder, ifname)


def test_run_io_demo_over_ethercat(tmp_path, vcell):  # noqa: F811
    vcell.client.loopback(0)
    proc = subprocess.run(
        [sys.executable, "-m", "er50hmi", "run", "--bus", "soem", "--ifname", vcell.ifname,
         "--cell-dir", _wide_window(tmp_path, vcell.ifname),
         str(ROOT / "programs" / "io_demo.txt")],
        capture_output=True, text=True, timeout=120, cwd=ROOT)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    out = proc.stdout
    assert f"on EtherCAT on {vcell.ifname} (real time" in out
    assert "WaitDI 2, off, 5;" in out and "SetDO 2, off;" in out and "done:" in out
    assert vcell.client.get_outputs() & 0b11 == 0       # DO1, DO2 off again at the end


ACC = re.compile(r"^\s+(P\d) \((end|via)\): error (\d+\.\d+) mm$")
PATH = re.compile(r"^  line (\d+) \w+ .*: commanded max (\d+\.\d+) mm, actual max (\d+\.\d+) mm$")


def _accuracy(out: str) -> tuple[dict[str, float], dict[int, tuple[float, float]]]:
    points = {m.group(1): float(m.group(3)) for m in map(ACC.match, out.splitlines()) if m}
    paths = {int(m.group(1)): (float(m.group(2)), float(m.group(3)))
             for m in map(PATH.match, out.splitlines()) if m}
    return points, paths


def test_the_reference_experiment_over_ethercat_meets_the_simulated_cells_targets(
        tmp_path, vcell):  # noqa: F811
    """The published experiment's points and path (MoveJ to P0, MoveL P0-P1, MoveC
    P1-P2-P3) over the bus, in real time, against the same run on the simulated cell:
    every taught point reached to 0.01 mm, the commanded path on the ideal line and arc
    to 0.001 mm, the drives' actual path as on the simulated cell. At 250 mm/s instead of
    the paper's 5 mm/s: the same geometry in 10 s of real time, not 6 minutes."""
    text = (ROOT / "programs" / "paper_experiment.txt").read_text(encoding="utf-8")
    fast = (text.replace("MoveJ P0, 10;", "MoveJ P0, 100;")
            .replace("MoveL [P0, P1];", "MoveL [P0, P1], 250;")
            .replace("MoveC [P1, P2, P3];", "MoveC [P1, P2, P3], 250;"))
    assert fast.count(", 250;") == 2
    prog = tmp_path / "experiment_250.txt"
    prog.write_text(fast, encoding="utf-8")
    cell_dir = _wide_window(tmp_path, vcell.ifname)
    runs = {}
    for bus, extra in (("soem", ["--ifname", vcell.ifname]), ("sim", ["--fast"])):
        proc = subprocess.run(
            [sys.executable, "-m", "er50hmi", "run", "--bus", bus, *extra, "--cell-dir",
             cell_dir, "--report", str(tmp_path / f"{bus}.md"), str(prog)],
            capture_output=True, text=True, timeout=120, cwd=ROOT)
        assert proc.returncode == 0, proc.stdout + proc.stderr
        runs[bus] = _accuracy(proc.stdout)
    (points, paths), (sim_points, sim_paths) = runs["soem"], runs["sim"]
    assert set(points) == set(sim_points) == {"P0", "P1", "P2", "P3"}
    assert all(err <= 0.01 for err in points.values()), points
    assert set(paths) == set(sim_paths) and len(paths) == 2
    for line, (cmd, act) in paths.items():
        assert cmd <= 0.001, (line, cmd)
        assert abs(act - sim_paths[line][1]) <= 0.001, (line, act, sim_paths[line])


def test_a_faulted_cell_refuses_a_run_until_reset_is_asked_for(tmp_path, vcell):  # noqa: F811
    cell_dir = _wide_window(tmp_path, vcell.ifname)
    vcell.client.drive_fault(2, 0x5400)
    base = [sys.executable, "-m", "er50hmi", "run", "--bus", "soem", "--ifname", vcell.ifname,
            "--cell-dir", cell_dir]
    prog = str(ROOT / "programs" / "io_demo.txt")
    proc = subprocess.run([*base, prog], capture_output=True, text=True, timeout=120, cwd=ROOT)
    assert proc.returncode == 1, proc.stdout + proc.stderr
    assert "A3" in proc.stderr and "er50hmi run --reset" in proc.stderr
    assert "line 8" not in proc.stdout                   # nothing ran
    proc = subprocess.run([*base, "--reset", prog], capture_output=True, text=True,
                          timeout=120, cwd=ROOT)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert "reset:" in proc.stdout and "done:" in proc.stdout
