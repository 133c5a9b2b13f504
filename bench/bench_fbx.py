"""FBX conversion benchmark: ``fbx.convert.kenney``.

End-to-end ``convert_file`` of ufbx/maya_kenney_character_7700_binary.fbx with default options
(reader child process, extraction, reduction, atomic write), against the baseline of ufbx's own
load of the same file in a fresh interpreter (``python -c "import ufbx; ufbx.load_file(...)"``),
the cheapest isolated read there is. Goal: <= 0.5 s.

This workspace sets PYTHONDONTWRITEBYTECODE and its virtualenv holds no bytecode, so every fresh
interpreter compiles numpy from source (~0.3 s here). The measure is taken as an installed
package runs: with bytecode caches (kept under build/pycache via PYTHONPYCACHEPREFIX, the
virtualenv is not touched); the figure without caches is in the row's params.
"""

from __future__ import annotations

import os
import subprocess
import sys
import tempfile
from pathlib import Path

from _common import ROOT, SHARED, best_time, record
from sinewy.fbx.convert import convert_file
from sinewy.fbx.worker import run_isolated

KENNEY = SHARED / "assets" / "fbx" / "ufbx" / "maya_kenney_character_7700_binary.fbx"
LOAD = "import sys, ufbx; ufbx.load_file(sys.argv[1])"


def _measure(out: Path) -> dict[str, float]:
    return {
        "convert": best_time(lambda: convert_file(KENNEY, out), repeat=5),
        "ufbx_load": best_time(lambda: subprocess.run([sys.executable, "-c", LOAD, str(KENNEY)],
                                                      check=True), repeat=5),
        "child_start": best_time(lambda: run_isolated(len, "", label="empty"), repeat=5),
    }


def main() -> None:
    if not KENNEY.is_file():
        print(f"skipped: {KENNEY} not found")
        return
    with tempfile.TemporaryDirectory() as folder:
        out = Path(folder) / "kenney.snw"
        uncached = _measure(out)
        os.environ.pop("PYTHONDONTWRITEBYTECODE", None)
        os.environ["PYTHONPYCACHEPREFIX"] = str(ROOT / "build" / "pycache")
        convert_file(KENNEY, out)  # fills the caches
        cached = _measure(out)
        size = out.stat().st_size
    print(f"without bytecode caches: convert {uncached['convert']:.3f} s, ufbx load "
          f"{uncached['ufbx_load']:.3f} s, empty reader child {uncached['child_start']:.3f} s")
    print(f"with bytecode caches:    convert {cached['convert']:.3f} s, ufbx load "
          f"{cached['ufbx_load']:.3f} s, empty reader child {cached['child_start']:.3f} s")
    record("fbx.convert.kenney", cached["convert"], "s", "ufbx load in a fresh interpreter",
           cached["ufbx_load"],
           {"file": KENNEY.name, "max_error_mm": 0.1, "influences": 4, "snw_bytes": size,
            "fbx_bytes": KENNEY.stat().st_size, "goal_s": 0.5,
            "reader_child_start_s": cached["child_start"],
            "without_bytecode_caches": uncached})


if __name__ == "__main__":
    main()
