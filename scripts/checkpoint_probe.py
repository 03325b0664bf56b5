#!/usr/bin/python3
"""Probes of a training run: its checkpoints at chosen steps, paired comparisons of their
evaluations, and what a mask update moved.

  checkpoint_probe.py capture RUN_DIR OUT_PREFIX STEP[,STEP...]
      Watches RUN_DIR/checkpoint (rewritten every train.checkpoint_every steps) and copies it, with
      config.json and dataset.json, into OUT_PREFIX-STEP/ when it holds one of the steps, so that
      `harmodt eval OUT_PREFIX-STEP` can evaluate it later. Exits when every step is copied, or
      with status 1 when training has passed a step it could not catch.
  checkpoint_probe.py compare EVAL_JSON [EVAL_JSON...]
      The suite mean of each eval.json and its per-task difference to the first, with a 95%
      percentile bootstrap over the tasks (10,000 resamples, seed 0).
  checkpoint_probe.py moved BEFORE_CHECKPOINT AFTER_CHECKPOINT
      The entries one mask update moved (two checkpoints of one run with one update between them):
      per task, how many were pruned and regrown in weight matrices, LayerNorm gains and biases,
      and the mean |theta| (of the later checkpoint) of the pruned, regrown and kept entries.
  checkpoint_probe.py kinds MASKS_JSON [MASKS_JSON...]
      Mask density by kind of tensor (weight matrices, LayerNorm gains, biases), weighted by size
      and averaged over tasks, from the output of `harmodt masks RUN --json`.

results/mt50-study/README.md ("Periodic evaluations come right after a mask update") used it.
"""
import json
import os
import random
import shutil
import struct
import sys
import time


def read_header(f, path):
    """A harmodt checkpoint's header: magic (12 bytes), version (u32), length (u64), JSON."""
    if f.read(12) != b'HARMODT-CKPT':
        raise ValueError('%s: not a harmodt checkpoint' % path)
    f.read(4)
    (n,) = struct.unpack('<Q', f.read(8))
    return json.loads(f.read(n))


def checkpoint_step(path):
    with open(path, 'rb') as f:
        return read_header(f, path)['step']


def read_checkpoint(path):
    """Header, float tensors by name, and the packed mask words (run/checkpoint.cc's layout: after
    the header, tensors as name, rank, sizes, float32 data; the masks as name, count, uint64 words)."""
    import numpy as np
    u64 = lambda f: struct.unpack('<Q', f.read(8))[0]
    tensors, words = {}, None
    with open(path, 'rb') as f:
        h = read_header(f, path)
        while True:
            b = f.read(8)
            if not b:
                break
            name = f.read(struct.unpack('<Q', b)[0]).decode()
            if name == 'masks':
                n = u64(f)
                words = np.frombuffer(f.read(8 * n), dtype='<u8')
                continue
            shape = tuple(u64(f) for _ in range(u64(f)))
            n = int(np.prod(shape)) if shape else 1
            tensors[name] = np.frombuffer(f.read(4 * n), dtype='<f4').reshape(shape)
    return h, tensors, words


def kind_of(name):
    """A masked tensor's kind from its name: biases, LayerNorm gains (h*.ln1/ln2, ln_f) or matrices."""
    if name.endswith('.bias'):
        return 'bias'
    return 'ln gain' if '.ln' in '.' + name else 'matrix'


KINDS = ('matrix', 'ln gain', 'bias')


def moved(before, after):
    import numpy as np
    h0, _, w0 = read_checkpoint(before)
    h1, t1, w1 = read_checkpoint(after)
    layers = h1['mask_layers']
    tasks = len(h1['tasks'])
    n = sum(int(np.prod(l['shape'])) for l in layers)

    def bits(words):  # [tasks, n]; bit j of a task's row is bit j % 64 of word j / 64
        per = len(words) // tasks
        b = np.unpackbits(words.reshape(tasks, per).view(np.uint8), axis=1, bitorder='little')
        return b[:, :n].astype(bool)

    kind = np.concatenate([np.full(int(np.prod(l['shape'])), KINDS.index(kind_of(l['name'])))
                           for l in layers])
    theta = np.abs(np.concatenate([t1[l['name']].ravel() for l in layers]))
    m0, m1 = bits(w0), bits(w1)
    sets = {'pruned': m0 & ~m1, 'regrown': ~m0 & m1, 'kept': m0 & m1}
    print('%s -> %s: %d tasks, %d entries' % (h0['step'], h1['step'], tasks, n))
    for what, sel in sets.items():
        per_kind = ', '.join('%s %.1f' % (k, (sel[:, kind == i]).sum() / tasks) for i, k in enumerate(KINDS))
        print('%-8s per task: %s; mean |theta| %.4f' % (what, per_kind, np.broadcast_to(theta, sel.shape)[sel].mean()))
    return 0


def kinds(paths):
    for p in paths:
        d = json.load(open(p))
        size = {l['name']: l['numel'] for l in d['layers']}
        out = []
        for k in KINDS:
            names = [l for l in size if kind_of(l) == k]
            total = sum(size[l] for l in names)
            dens = [sum(t['layers'][l] * size[l] for l in names) / total for t in d['tasks'].values()]
            out.append('%s %.3f (%d entries)' % (k, sum(dens) / len(dens), total))
        print('%-60s %s' % (p, '  '.join(out)))
    return 0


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
    if len(sys.argv) == 4 and sys.argv[1] == 'moved':
        sys.exit(moved(sys.argv[2], sys.argv[3]))
    if len(sys.argv) >= 3 and sys.argv[1] == 'kinds':
        sys.exit(kinds(sys.argv[2:]))
    print(__doc__, file=sys.stderr)
    sys.exit(2)
