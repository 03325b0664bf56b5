"""scripts/study_runs.py on a hand-made published run: the row's figures, computed by hand."""
import json
import os
import subprocess
import sys

SCRIPT = os.path.join(os.path.dirname(__file__), "..", "study_runs.py")


def segment(stage, start, end, seconds=None, commit="abcdef0123", stopped=None):
    s = {"stage": stage, "start": start, "end": end, "build": {"commit": commit, "dirty": False},
         "fingerprint": "5288e2c3bdc03415", "blas": "Cooperlake"}
    if seconds is not None:
        s["seconds"] = seconds
    if stopped:
        s["stopped"] = stopped
    return s


def make_run(folder, metrics, history, segments):
    os.makedirs(folder)
    with open(os.path.join(folder, "eval.json"), "w") as f:
        json.dump({"tasks": [{"name": f"t{i}", "metric": m} for i, m in enumerate(metrics)]}, f)
    with open(os.path.join(folder, "eval_history.jsonl"), "w") as f:
        for step, mean in history:
            f.write(json.dumps({"step": step, "mean": mean}) + "\n")
    with open(os.path.join(folder, "provenance.json"), "w") as f:
        json.dump({"segments": segments}, f)


def run(*args):
    return subprocess.run([sys.executable, SCRIPT, *args], capture_output=True, text=True)


def test_a_resumed_run_sums_its_training_segments(tmp_path):
    study = tmp_path / "study"
    # Stopped after 58 s (no "seconds" recorded: from start and end), then 1229.6 s more; evaluated in 104.5 s.
    make_run(str(study / "runs" / "near" / "harmodt-r" / "s1"), [0.5, 0.8, 0.65], [(3000, 0.6), (6000, 0.75)],
             [segment("train", "2026-12-25T02:11:31Z", "2026-12-25T02:12:29Z", stopped="interrupted"),
              segment("train", "2026-12-25T02:36:03Z", "2026-12-25T02:56:33Z", 1229.6, commit="1234567890"),
              segment("eval eval.json", "2026-12-25T02:56:33Z", "2026-12-25T02:58:17Z", 104.5)])
    make_run(str(study / "runs" / "near" / "prompt-dt" / "s0"), [0.25, 0.25], [(3000, 0.5)],
             [segment("train", "2026-12-24T23:00:00Z", "2026-12-24T23:10:00Z", 600.0),
              segment("eval eval.json", "2026-12-24T23:10:00Z", "2026-12-24T23:10:45Z", 45.0)])
    r = run(str(study))
    assert r.returncode == 0, r.stderr
    lines = r.stdout.splitlines()
    assert lines[0].startswith("| run | final | best periodic | train |")
    assert len(lines) == 4
    # 58 s + 1229.6 s = 1287.6 s: 21 min 28 s; final (0.5 + 0.8 + 0.65) / 3 = 0.65; best 0.75.
    assert lines[2] == ("| `near/harmodt-r/s1` | 0.650 | 0.750 | 21 min 28 s (12-25 02:11-02:56 UTC) | "
                        "1 min 44 s | 3 | 1234567, abcdef0 | 5288e2c3 | Cooperlake |")
    assert lines[3].startswith("| `near/prompt-dt/s0` | 0.250 | 0.500 | 10 min 00 s (12-24 23:00-23:10 UTC) |")
    only = run(str(study), "--match", "prompt-dt").stdout.splitlines()
    assert len(only) == 3 and "prompt-dt" in only[2]


def test_a_folder_without_runs_is_exit_code_2(tmp_path):
    r = run(str(tmp_path))
    assert r.returncode == 2
    assert "runs: no such folder" in r.stderr
