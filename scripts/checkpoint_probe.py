#!/usr/bin/python3
"""Checkpoints of a running training at chosen steps, and paired comparisons of their evaluations.

  checkpoint_probe.py capture RUN_DIR OUT_PREFIX STEP[,STEP...]
      Watches RUN_DIR/checkpoint (rewritten every train.checkpoint_every steps) and copies it, with
      config.json and dataset.json, into OUT_PREFIX-STEP/ when it holds one of the steps, so that
      `harmodt eval OUT_PREFIX-STEP` can evaluate it later. Exits when every step is copied, or
      with status 1 when training has passed a step it could not catch.
  checkpoint_probe.py compare EVAL_JSON [EVAL_JSON...]
      The suite mean of each eval.json and its per-task difference to the first, with a 95%
      percentile bootstrap over the tasks (10,000 resamples, seed 0).

results/mt50-study/README.md ("Periodic evaluations come right after a mask update") used it.
"""
import json
import os
import random
import shutil
import struct
import sys
import time


def checkpoint_step(path):
    """The step in a harmodt checkpoint's header: magic (12 bytes), version (u32), length (u64), JSON."""
    with open(path, 'rb') as f:
        if f.read(12) != b'HARMODT-CKPT':
            raise ValueError('%s: not a harmodt checkpoint' % path)
        f.read(4)
        (n,) = struct.unpack('<Q', f.read(8))
        return json.loads(f.read(n))['step']


def capture(run_dir, prefix, steps):
    left = set(steps)
    src = os.path.join(run_dir, 'checkpoint')
    while left:
        try:
            s = checkpoint_step(src)
        except (OSError, ValueError, KeyError, struct.error):
            time.sleep(0.5)  # not written yet, or being replaced
            continue
        if s in left:
            out = '%s-%d' % (prefix, s)
            os.makedirs(out, exist_ok=True)
            tmp = os.path.join(out, 'checkpoint.tmp')
            shutil.copy(src, tmp)
            if checkpoint_step(tmp) == s:  # the file was not replaced while it was copied
                os.replace(tmp, os.path.join(out, 'checkpoint'))
                for f in ('config.json', 'dataset.json'):
                    shutil.copy(os.path.join(run_dir, f), out)
                left.discard(s)
                print(time.strftime('%H:%M:%S'), 'captured', out, flush=True)
        if left and s > max(left):
            print('training passed steps it could not catch: %s' % sorted(left), file=sys.stderr)
            return 1
        time.sleep(1)
    return 0


def compare(paths):
    rates = [{t['name']: t['success_rate'] for t in json.load(open(p))['tasks']} for p in paths]
    names = sorted(rates[0])
    rng = random.Random(0)
    for p, r in zip(paths, rates):
        if sorted(r) != names:
            raise SystemExit('%s: other tasks than %s' % (p, paths[0]))
        d = [r[n] - rates[0][n] for n in names]
        boot = sorted(sum(d[rng.randrange(len(d))] for _ in d) / len(d) for _ in range(10000))
        print('%-50s mean %.3f  minus the first: %+.3f [%+.3f, %+.3f]' %
              (p, sum(r.values()) / len(r), sum(d) / len(d), boot[249], boot[9749]))
    return 0


if __name__ == '__main__':
    if len(sys.argv) >= 5 and sys.argv[1] == 'capture':
        sys.exit(capture(sys.argv[2], sys.argv[3], [int(s) for s in sys.argv[4].split(',')]))
    if len(sys.argv) >= 3 and sys.argv[1] == 'compare':
        sys.exit(compare(sys.argv[2:]))
    print(__doc__, file=sys.stderr)
    sys.exit(2)
