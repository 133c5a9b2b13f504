"""``make lint``'s type check (scripts/typecheck.py): the tree passes against its baseline, and
an error the baseline does not hold fails it, named."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SCRIPT = ROOT / "scripts" / "typecheck.py"


def check(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, str(SCRIPT), *args], cwd=ROOT, capture_output=True,
                          text=True, timeout=600)


def test_core_is_within_its_baseline_and_a_new_error_fails(tmp_path: Path) -> None:
    done = check("sinewy.core")
    assert done.returncode == 0 and "none beyond the baseline" in done.stdout, done.stdout
    baseline = (ROOT / "scripts" / "typecheck-baseline.txt").read_text().splitlines()
    core = [line for line in baseline if "packages/core/" in line]
    assert core, "the planted error needs one of core's baseline errors to take away"
    planted = tmp_path / "baseline.txt"
    planted.write_text("\n".join(line for line in baseline if line != core[0]) + "\n")
    done = check("sinewy.core", "--baseline", str(planted))
    assert done.returncode == 1, done.stdout
    assert core[0].split(" ", 1)[1] in done.stdout
