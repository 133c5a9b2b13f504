"""Print build/bench/results.jsonl as a table (the newest row of each measure): the value in CPU
time, its wall time, and the ratio on the best round and on the median round."""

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
    print(f"| {'measure':30s} | {'value (CPU)':>12s} | {'wall':>10s} | {'unit':8s} | "
          f"{'baseline':34s} | {'baseline value':>14s} | {'ratio':>7s} | {'median':>7s} |")
    print(f"|{'-' * 32}|{'-' * 14}|{'-' * 12}|{'-' * 10}|{'-' * 36}|{'-' * 16}|{'-' * 9}|"
          f"{'-' * 9}|")
    for row in rows.values():
        params = row.get("params", {})
        wall = f"{params['wall']:10.4g}" if "wall" in params else f"{'':10s}"
        median = f"{params['ratio_median']:7.2f}" if "ratio_median" in params else f"{'':7s}"
        print(f"| {row['name']:30s} | {row['value']:12.4g} | {wall} | {row['unit']:8s} | "
              f"{row['baseline']:34s} | {row['baseline_value']:14.4g} | {row['ratio']:7.2f} | "
              f"{median} |")


if __name__ == "__main__":
    main()
