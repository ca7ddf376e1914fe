"""How every benchmark ends: one JSON object on stdout, then the verdict.

``finish(result, missed)`` prints the result as one JSON line (with
``targets_missed`` listing the missed targets by key), names each missed
target on stderr and exits 1 when any target was missed, 0 otherwise. A
benchmark run with ``--no-fail`` (for exploring) always exits 0.
"""

from __future__ import annotations

import json
import sys
from collections.abc import Iterable


def missed_targets(checks: Iterable[tuple[str, float, str, float]]) -> list[str]:
    """Each check is (key, value, "<=" or ">=", target); returns the missed ones as text."""
    missed = []
    for key, value, op, target in checks:
        ok = value <= target if op == "<=" else value >= target
        if not ok:
            missed.append(f"{key} = {value:g} (target {op} {target:g})")
    return missed


def finish(result: dict, missed: list[str], argv: list[str] | None = None) -> None:
    """Print ``result`` (plus ``targets_missed``) and exit 1 if any target was missed."""
    argv = sys.argv[1:] if argv is None else argv
    result = {**result, "targets_missed": missed}
    print(json.dumps(result), flush=True)
    for line in missed:
        print(f"target missed: {line}", file=sys.stderr)
    if missed and "--no-fail" not in argv:
        sys.exit(1)
