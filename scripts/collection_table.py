#!/usr/bin/python3
"""Per-task Markdown table of a scripted (learning-curve) collection, from its report.

Usage: scripts/collection_table.py FILE.h5.report.json [--sub-range 0.15,0.65]

Per task: the success share and the return range (min..max, mean) of the sub-optimal half (the
first half of the run) and of the whole run (near-optimal), and the final policy's success. With
--sub-range LO,HI every task's sub-optimal success share must lie in [LO, HI]; the tasks outside
are listed after the table and the script exits 1.
"""
import argparse
import json
import sys


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("report")
    ap.add_argument("--sub-range", default="")
    a = ap.parse_args()
    try:
        with open(a.report) as f:
            rep = json.load(f)
        tasks = rep["tasks"]
        if not isinstance(tasks, dict):
            raise KeyError("tasks")
    except (OSError, ValueError, KeyError) as e:
        print(f"{a.report}: not a collection report ({e})", file=sys.stderr)
        sys.exit(2)
    lo = hi = None
    if a.sub_range:
        try:
            lo, hi = (float(x) for x in a.sub_range.split(","))
        except ValueError:
            print(f"--sub-range '{a.sub_range}': expected LO,HI", file=sys.stderr)
            sys.exit(2)
    print("| task | sub-optimal success | sub-optimal return (min..max, mean) | near-optimal success "
          "| near-optimal return (min..max, mean) | final policy success |")
    print("|---|---|---|---|---|---|")
    outside = []
    for name, t in tasks.items():
        h1, h2, fin = t["first_half"], t["second_half"], t["final_policy"]
        n1, n2 = h1["episodes"], h2["episodes"]
        near_sr = (h1["success_rate"] * n1 + h2["success_rate"] * n2) / (n1 + n2)
        near_mean = (h1["mean_return"] * n1 + h2["mean_return"] * n2) / (n1 + n2)
        near_min, near_max = min(h1["min_return"], h2["min_return"]), max(h1["max_return"], h2["max_return"])
        print(f"| {name} | {h1['success_rate']:.2f} ({n1} episodes) | {h1['min_return']:.0f}..{h1['max_return']:.0f}, "
              f"{h1['mean_return']:.0f} | {near_sr:.2f} ({n1 + n2}) | {near_min:.0f}..{near_max:.0f}, {near_mean:.0f} "
              f"| {fin['success_rate']:.2f} |")
        if lo is not None and not lo <= h1["success_rate"] <= hi:
            outside.append(f"{name} ({h1['success_rate']:.2f})")
    if lo is not None:
        print()
        if outside:
            print(f"Outside {lo:.2f}-{hi:.2f}: " + ", ".join(outside))
            sys.exit(1)
        print(f"Every task's sub-optimal half succeeds on {lo:.0%} to {hi:.0%} of its episodes.")


if __name__ == "__main__":
    main()
