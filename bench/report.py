"""Print build/bench/results.jsonl as a table (the newest row of each measure)."""

from __future__ import annotations

import json

from _common import RESULTS


def main() -> None:
    """Print the newest result of every measure, in the order they were first recorded."""
    if not RESULTS.exists():
        print(f"no results yet: {RESULTS} is missing (run make bench)")
        return
    rows: dict[str, dict] = {}
    for line in RESULTS.read_text().splitlines():
        if line.strip():
            row = json.loads(line)
            rows[row["name"]] = row
    print(f"| {'measure':30s} | {'value':>12s} | {'unit':8s} | {'baseline':34s} | "
          f"{'baseline value':>14s} | {'ratio':>7s} |")
    print(f"|{'-' * 32}|{'-' * 14}|{'-' * 10}|{'-' * 36}|{'-' * 16}|{'-' * 9}|")
    for row in rows.values():
        print(f"| {row['name']:30s} | {row['value']:12.4g} | {row['unit']:8s} | "
              f"{row['baseline']:34s} | {row['baseline_value']:14.4g} | {row['ratio']:7.2f} |")


if __name__ == "__main__":
    main()
