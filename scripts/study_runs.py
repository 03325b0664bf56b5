#!/usr/bin/python3
"""The per-run table of a study, from its published run folders alone.

    scripts/study_runs.py results/mt10-axes [--eval-file eval.json] [--match TEXT]

One markdown row per published run that has the evaluation file, in the order of the run ids:
the suite mean of that evaluation (success rate or return, as eval.json's `metric`), the best
periodic evaluation (eval_history.jsonl, chosen after the fact), the training processes' wall time
summed over their segments with the UTC span, the final evaluation's wall time, the number of
segments in provenance.json (one per process that worked on the run: more than two means it was
resumed), and the builds, numerics fingerprints and kernel sets that the segments record.
"""
import argparse
import datetime as dt
import glob
import json
import os
import signal
import sys


def utc(s):
    return dt.datetime.strptime(s, "%Y-%m-%dT%H:%M:%SZ")


def duration(seconds):
    seconds = int(round(seconds))
    h, rest = divmod(seconds, 3600)
    m, s = divmod(rest, 60)
    return f"{h} h {m:02d} min" if h else f"{m} min {s:02d} s"


def seconds_of(segment):
    """A segment's wall time: recorded, or from its start and end (a stopped segment has no seconds)."""
    if "seconds" in segment:
        return segment["seconds"]
    if "end" in segment:
        return (utc(segment["end"]) - utc(segment["start"])).total_seconds()
    return 0.0


def row(folder, run_id, eval_file):
    e = json.load(open(os.path.join(folder, eval_file)))
    final = sum(t["metric"] for t in e["tasks"]) / len(e["tasks"])
    history = os.path.join(folder, "eval_history.jsonl")
    periodic = [json.loads(l) for l in open(history) if l.strip()] if os.path.exists(history) else []
    best = max((h["mean"] for h in periodic), default=None)
    p = json.load(open(os.path.join(folder, "provenance.json")))
    segments = p.get("segments", [])
    train = [s for s in segments if s["stage"] == "train"]
    evals = [s for s in segments if s["stage"] == "eval " + eval_file]
    span = ""
    if train and "end" in train[-1]:
        span = f" ({utc(train[0]['start']):%m-%d %H:%M}-{utc(train[-1]['end']):%H:%M} UTC)"
    builds = sorted({s["build"]["commit"][:7] + ("+dirty" if s["build"].get("dirty") else "") for s in segments})
    prints = sorted({s.get("fingerprint", "?")[:8] for s in segments})
    kernels = sorted({s.get("blas", "?") for s in segments})
    cells = [
        f"`{run_id}`",
        f"{final:.3f}",
        "-" if best is None else f"{best:.3f}",
        duration(sum(seconds_of(s) for s in train)) + span,
        duration(seconds_of(evals[-1])) if evals else "-",
        str(len(segments)),
        ", ".join(builds),
        ", ".join(prints),
        ", ".join(kernels),
    ]
    return "| " + " | ".join(cells) + " |"


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("study", help="the study's publish folder (results/<study>), which holds runs/")
    ap.add_argument("--eval-file", default="eval.json", help="the evaluation a row shows (default eval.json)")
    ap.add_argument("--match", default="", help="only the runs whose id contains this text")
    a = ap.parse_args()
    root = os.path.join(a.study, "runs")
    if not os.path.isdir(root):
        print(f"study_runs.py: {root}: no such folder (expected a study's publish folder)", file=sys.stderr)
        sys.exit(2)
    found = sorted(os.path.dirname(f) for f in glob.glob(os.path.join(root, "**", a.eval_file), recursive=True))
    print("| run | final | best periodic | train | eval | segments | build | fingerprint | kernels |")
    print("|---|---|---|---|---|---|---|---|---|")
    for folder in found:
        run_id = os.path.relpath(folder, root)
        if a.match in run_id:
            print(row(folder, run_id, a.eval_file))


if __name__ == "__main__":
    signal.signal(signal.SIGPIPE, signal.SIG_DFL)  # `| head` ends the output quietly
    main()
