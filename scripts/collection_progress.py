#!/usr/bin/python3
"""Per-task table of a SAC collection, read from its parts folder or its finished report.

Usage: scripts/collection_progress.py PARTS_DIR|REPORT.json [--expected N] [--walk 0.5]
                                      [--check OLD_TABLE.md]

Each finished task leaves PARTS_DIR/<task>.json (collect's per-task checkpoint: report and
fingerprint). Once the dataset is written the parts are gone; its report (FILE.h5.report.json)
then holds the same per-task reports under "tasks". The table gives, per finished task, the final
policy's mean return and its mean forward_reward term (for ant-dir: the velocity along the goal,
m/s), and the task's wall time.
With --check, each task also present in an earlier table (this script's output) is compared with
it: the return and velocity must agree to the printed digits, else the script says which differ
and exits 1 (a collection is deterministic in (seed, task), so a rerun must reproduce them).
"""
import argparse
import glob
import json
import os
import re
import sys


def load_parts(parts_dir):
    rows = []
    for path in sorted(glob.glob(os.path.join(parts_dir, "*.json"))):
        with open(path) as f:
            part = json.load(f)
        rows.append(row(part.get("report", part), os.path.basename(path)[:-5]))
    return rows


def row(rep, name):
    fin = rep.get("final_policy", {})
    terms = rep.get("final_terms", {})
    return {
        "task": rep.get("task", name),
        "return": fin.get("mean_return"),
        "forward": terms.get("forward_reward"),
        "seconds": rep.get("seconds"),
    }


def load_report(path):
    try:
        with open(path) as f:
            report = json.load(f)
    except ValueError as e:
        print(f"collection_progress: {path}: not valid JSON ({e})", file=sys.stderr)
        sys.exit(2)
    tasks = report.get("tasks") if isinstance(report, dict) else None
    if not isinstance(tasks, dict):
        print(f"collection_progress: {path}: not a collection report (no \"tasks\" object)", file=sys.stderr)
        sys.exit(2)
    return [row(rep, name) for name, rep in tasks.items()]


def fmt_row(r):
    fwd = "" if r["forward"] is None else f"{r['forward']:.3f}"
    return f"| {r['task']} | {r['return']:.1f} | {fwd} | {r['seconds']:.0f} |"


def read_table(path):
    old = {}
    for line in open(path):
        m = re.match(r"\|\s*(\S+)\s*\|\s*(-?[\d.]+)\s*\|\s*(-?[\d.]*)\s*\|", line)
        if m:
            old[m.group(1)] = (m.group(2), m.group(3))
    return old


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("parts_dir", help="the parts folder, or the finished collection's report")
    ap.add_argument("--expected", type=int, default=0, help="tasks in the split (for the heading)")
    ap.add_argument("--walk", type=float, default=0.5, help="velocity counted as walking, m/s")
    ap.add_argument("--check", help="an earlier table to compare the common tasks with")
    a = ap.parse_args()
    if os.path.isdir(a.parts_dir):
        rows = load_parts(a.parts_dir)
    elif os.path.isfile(a.parts_dir):
        rows = load_report(a.parts_dir)
    else:
        print(f"collection_progress: {a.parts_dir}: no such folder or report", file=sys.stderr)
        sys.exit(2)
    n = len(rows)
    of = f" of {a.expected}" if a.expected else ""
    walking = sum(1 for r in rows if r["forward"] is not None and r["forward"] >= a.walk)
    print(f"# Tasks collected: {n}{of}\n")
    print(f"Final policy: 5 deterministic episodes after each task's run (its report). "
          f"Final policies at >= {a.walk} m/s along the goal: {walking} of {n}.\n")
    print("| task | final policy return | final policy velocity along goal, m/s | collection wall, s |")
    print("|---|---|---|---|")
    for r in rows:
        print(fmt_row(r))
    if a.check:
        old = read_table(a.check)
        bad, same = [], 0
        for r in rows:
            if r["task"] not in old:
                continue
            ret, fwd = old[r["task"]]
            now = (f"{r['return']:.1f}", "" if r["forward"] is None else f"{r['forward']:.3f}")
            if now == (ret, fwd):
                same += 1
            else:
                bad.append(f"{r['task']}: {now} now, {(ret, fwd)} in {a.check}")
        print(f"\ncollection_progress: {same} tasks agree with {a.check}, {len(bad)} differ", file=sys.stderr)
        for b in bad:
            print("  " + b, file=sys.stderr)
        sys.exit(1 if bad else 0)


if __name__ == "__main__":
    main()
