"""The type check of ``make lint``: mypy over every distribution's package, held to a committed
baseline that only shrinks.

An error is keyed by its file, message and code (not its line, so moving code does not count).
An error beyond the baseline's count for its key fails the check; errors fixed leave the
baseline larger than the tree, which is reported until ``--update`` writes it afresh.
"""

from __future__ import annotations

import argparse
import collections
import re
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
BASELINE = ROOT / "scripts" / "typecheck-baseline.txt"
ERROR = re.compile(r"^(?P<file>[^:]+):\d+(?::\d+)?: error: (?P<message>.*)$")


def packages() -> list[str]:
    """``sinewy.<name>`` of every distribution with code."""
    return sorted(f"sinewy.{p.name}" for p in ROOT.glob("packages/*/src/sinewy/*") if p.is_dir())


def errors(names: list[str]) -> collections.Counter[str]:
    args = [sys.executable, "-m", "mypy", "--ignore-missing-imports", "--no-error-summary",
            "--cache-dir", str(ROOT / "build" / "mypy")]
    for name in names:
        args += ["-p", name]
    done = subprocess.run(args, cwd=ROOT, capture_output=True, text=True)
    if done.returncode not in (0, 1):
        raise SystemExit(f"typecheck: mypy failed to run:\n{done.stdout}{done.stderr}")
    found = collections.Counter()
    for line in done.stdout.splitlines():
        if (match := ERROR.match(line)) is not None:
            found[f"{match['file']}: {match['message']}"] += 1
    return found


def read_baseline(path: Path) -> collections.Counter[str]:
    counted = collections.Counter()
    if path.exists():
        for line in path.read_text().splitlines():
            count, _, key = line.partition(" ")
            if key:
                counted[key] = int(count)
    return counted


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--update", action="store_true", help="write the baseline afresh")
    parser.add_argument("--baseline", type=Path, default=BASELINE)
    parser.add_argument("packages", nargs="*", help="sinewy.<name> packages (default: all)")
    options = parser.parse_args(argv)
    found = errors(options.packages or packages())
    if options.update:
        options.baseline.write_text("".join(f"{n} {k}\n" for k, n in sorted(found.items())))
        print(f"typecheck: baseline written: {sum(found.values())} errors")
        return 0
    allowed = read_baseline(options.baseline)
    new = found - allowed
    fixed = allowed - found
    if new:
        print(f"typecheck: {sum(new.values())} type errors beyond the baseline "
              f"({options.baseline}):")
        for key, count in sorted(new.items()):
            print(f"  {key}" + (f" (x{count})" if count > 1 else ""))
        return 1
    note = (f"; {sum(fixed.values())} fixed: shrink the baseline with "
            "`python scripts/typecheck.py --update`" if fixed else "")
    print(f"typecheck: {sum(found.values())} errors, none beyond the baseline{note}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
