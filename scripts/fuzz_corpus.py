"""Generates the corrupted-input corpus of scripts/fuzz_corpus.sh (run with Debian's /usr/bin/python3,
which has h5py and numpy).

Usage: fuzz_corpus.py WORK SEALED.h5 NPZ_DIR [SEED]
  WORK       output folder: WORK/cases/*.h5, WORK/npz/<case>/t/0.npz and WORK/manifest.tsv
  SEALED.h5  a harmodt-written (sealed) dataset to corrupt
  NPZ_DIR    a valid DIR/<task>/<i>.npz layout; its first file is corrupted for the npz cases
  SEED       seed of the random mutations (default 15); the hand-made cases are the same for any seed

manifest.tsv, one case a line: id, command (stats | import), input, expect (refuse | read | any), and
optionally a text the refusal's message must contain.
"""
import io
import os
import random
import struct
import sys
import zlib

import h5py
import numpy as np

WORK, SEALED, NPZ_DIR = sys.argv[1], sys.argv[2], sys.argv[3]
SEED = int(sys.argv[4]) if len(sys.argv) > 4 else 15
rng = random.Random(SEED)
os.makedirs(f"{WORK}/cases", exist_ok=True)
os.makedirs(f"{WORK}/npz", exist_ok=True)
manifest = open(f"{WORK}/manifest.tsv", "w")
count = 0


def add_h5(kind, data, expect="any", contains=""):
    global count
    path = f"{WORK}/cases/{count:05d}-{kind}.h5"
    with open(path, "wb") as f:
        f.write(data)
    manifest.write(f"{count:05d}\tstats\t{path}\t{expect}\t{contains}\n")
    count += 1


def add_npz(kind, members_or_bytes, expect="refuse", contains="", make=None):
    """A case folder DIR/t/0.npz (+ 1.npz, valid) for `harmodt data import-npz DIR`; `make(path)`
    creates 0.npz itself (a FIFO, a symlink) instead of the bytes."""
    global count
    d = f"{WORK}/npz/{count:05d}-{kind}"
    os.makedirs(f"{d}/t", exist_ok=True)
    if make:
        make(f"{d}/t/0.npz")
    else:
        data = members_or_bytes if isinstance(members_or_bytes, bytes) else make_zip(members_or_bytes)
        with open(f"{d}/t/0.npz", "wb") as f:
            f.write(data)
    with open(f"{d}/t/1.npz", "wb") as f:
        f.write(GOOD_NPZ)
    manifest.write(f"{count:05d}\timport\t{d}/t/0.npz\t{expect}\t{contains}\n")
    count += 1


# ---------------------------------------------------------------- mutations of whole files


def flip(b):
    b = bytearray(b)
    for _ in range(rng.randint(1, 3)):
        b[rng.randrange(len(b))] ^= rng.randint(1, 255)
    return bytes(b)


def zero_block(b):
    b = bytearray(b)
    at = rng.randrange(len(b))
    n = min(len(b) - at, rng.randint(8, 512))
    b[at:at + n] = bytes(n)
    return bytes(b)


def set_byte_in_head(b, head=4096):
    b = bytearray(b)
    b[rng.randrange(min(head, len(b)))] = rng.choice([0x00, 0xFF, 0x7F, 0x80])
    return bytes(b)


def mutate(kind, good, cuts, flips, zeros, heads, cut_expect="refuse", changed_expect="any"):
    """`changed_expect`: the outcome expected of a flip, zeroed block or head byte that changed the
    file (one that left it unchanged, such as zeros over zeros, must read)."""
    def add(name, data):
        add_h5(name, data, "read" if data == good else changed_expect)
    for _ in range(cuts):
        add_h5(kind + "-cut", good[: rng.randrange(len(good))], cut_expect)
    for _ in range(flips):
        add(kind + "-flip", flip(good))
    for _ in range(zeros):
        add(kind + "-zero", zero_block(good))
    for _ in range(heads):
        add(kind + "-head", set_byte_in_head(good))


# ---------------------------------------------------------------- h5py-written files


def write_h5py(path, libver="earliest", edit=None, S=5, A=2, horizon=20):
    """A valid dataset as h5py writes it (no user block), then `edit(f)` to break it."""
    r = np.random.default_rng(3)
    with h5py.File(path, "w", libver=libver) as f:
        f.attrs.update(format="harmodt-dataset", format_version=1, family="fuzz", obs_dim=S, act_dim=A,
                       collector="h5py", quality="expert", seed=1, horizon=horizon, return_scale=100.0,
                       target_return=50.0, num_tasks=3)
        for idx, name in enumerate(["a", "b", "c"]):
            g = f.create_group("tasks/" + name)
            g.attrs["name"] = name
            g.attrs["index"] = idx
            g.attrs["goal"] = 0.5 * idx
            for part, eps in (("episodes", 4), ("prompts", 2 if idx == 1 else 0)):
                if eps == 0:
                    continue
                e = g.create_group(part)
                off = np.concatenate([[0], np.cumsum(r.integers(3, 12, eps))])
                n = int(off[-1])
                e["observations"] = r.standard_normal((n, S)).astype(np.float32)
                e["actions"] = r.uniform(-1, 1, (n, A)).astype(np.float32)
                e.create_dataset("rewards", data=r.standard_normal(n).astype(np.float32), compression="gzip",
                                 chunks=(4,))
                term = np.zeros(n, dtype=bool)
                term[off[1:] - 1] = True
                e["terminals"] = term
                e["truncations"] = np.zeros(n, dtype=np.uint8)
                e["success"] = r.integers(0, 2, n).astype(bool)
                e["episode_offsets"] = off.astype(np.int64)
        if edit:
            edit(f)


def h5py_bytes(**kw):
    path = f"{WORK}/tmp.h5"
    write_h5py(path, **kw)
    with open(path, "rb") as f:
        data = f.read()
    os.remove(path)
    return data


def replace(f, key, data, **kw):
    del f[key]
    f.create_dataset(key, data=data, **kw)


N0 = None  # rows of tasks/a/episodes (set below)


def structural_cases():
    """Files h5py writes that break the schema: wrong dims, dtypes, links, values."""
    S, A = 5, 2
    o = "tasks/a/episodes/"
    cases = {
        "obs-dim-attr": lambda f: f.attrs.__setitem__("obs_dim", 6),
        "obs-float16": lambda f: replace(f, o + "observations", f[o + "observations"][:].astype(np.float16)),
        "obs-complex": lambda f: replace(f, o + "observations", f[o + "observations"][:].astype(np.complex64)),
        "obs-strings": lambda f: replace(f, o + "observations", np.full((N0, S), b"x", dtype="S4")),
        "obs-3d": lambda f: replace(f, o + "observations", np.zeros((N0, S, 1), dtype=np.float32)),
        "obs-scalar": lambda f: replace(f, o + "observations", np.float32(1)),
        "obs-transposed": lambda f: replace(f, o + "observations", np.zeros((S, N0), dtype=np.float32)),
        "obs-1e300": lambda f: replace(f, o + "observations", np.full((N0, S), 1e300)),
        "obs-int64-huge": lambda f: replace(f, o + "observations", np.full((N0, S), 2**62, dtype=np.int64)),
        "obs-bigendian": lambda f: replace(f, o + "observations", f[o + "observations"][:].astype(">f4")),
        "obs-compound": lambda f: replace(f, o + "observations",
                                          np.zeros((N0, S), dtype=[("x", "<f4"), ("y", "<i4")])),
        "obs-vlen": lambda f: replace(f, o + "observations", np.array([b"a"] * N0, dtype=object),
                                      dtype=h5py.string_dtype()),
        "rewards-2d": lambda f: replace(f, o + "rewards", np.zeros((N0, 1), dtype=np.float32)),
        "rewards-short": lambda f: replace(f, o + "rewards", np.zeros(N0 - 1, dtype=np.float32)),
        "rewards-nan": lambda f: replace(f, o + "rewards", np.full(N0, np.nan, dtype=np.float32)),
        "rewards-group": lambda f: (f.__delitem__(o + "rewards"), f.create_group(o + "rewards")),
        "rewards-missing": lambda f: f.__delitem__(o + "rewards"),
        "rewards-huge-chunked": lambda f: (f.__delitem__(o + "rewards"),
                                           f.create_dataset(o + "rewards", shape=(2**40,), dtype="f4",
                                                            chunks=(1024,), maxshape=(None,))),
        "rewards-lzf": lambda f: replace(f, o + "rewards", np.zeros(N0, dtype=np.float32), compression="lzf"),
        "rewards-shuffle-scaleoffset": lambda f: replace(f, o + "rewards", np.zeros(N0, dtype=np.float32),
                                                         shuffle=True, scaleoffset=2, chunks=(4,)),
        "actions-int": lambda f: replace(f, o + "actions", np.zeros((N0, A), dtype=np.int16)),
        "terminals-2": lambda f: replace(f, o + "terminals", np.full(N0, 2, dtype=np.uint8)),
        "terminals-half": lambda f: replace(f, o + "terminals", np.full(N0, 0.5)),
        "terminals-int8-neg": lambda f: replace(f, o + "terminals", np.full(N0, -1, dtype=np.int8)),
        "offsets-float": lambda f: replace(f, o + "episode_offsets", f[o + "episode_offsets"][:].astype(float)),
        "offsets-decreasing": lambda f: replace(f, o + "episode_offsets", np.array([0, 5, 3, N0])),
        "offsets-start-1": lambda f: replace(f, o + "episode_offsets", np.array([1, N0])),
        "offsets-huge": lambda f: replace(f, o + "episode_offsets", np.array([0, 2**40])),
        "offsets-negative": lambda f: replace(f, o + "episode_offsets", np.array([0, -5, N0])),
        "offsets-2d": lambda f: replace(f, o + "episode_offsets", np.array([[0, N0]])),
        "offsets-empty": lambda f: replace(f, o + "episode_offsets", np.zeros(0, dtype=np.int64)),
        "offsets-uint64-max": lambda f: replace(f, o + "episode_offsets",
                                                np.array([0, 2**64 - 1], dtype=np.uint64)),
        "format-other": lambda f: f.attrs.__setitem__("format", "harmodt-datasets"),
        "format-int": lambda f: f.attrs.__setitem__("format", 1),
        "format-fixed-bytes": lambda f: f.attrs.create("format", np.bytes_(b"harmodt-dataset")),
        "format-missing": lambda f: f.attrs.__delitem__("format"),
        "version-2": lambda f: f.attrs.__setitem__("format_version", 2),
        "version-float": lambda f: f.attrs.__setitem__("format_version", 1.0),
        "obs-dim-0": lambda f: f.attrs.__setitem__("obs_dim", 0),
        "obs-dim-huge": lambda f: f.attrs.__setitem__("obs_dim", 2**40),
        "act-dim-neg": lambda f: f.attrs.__setitem__("act_dim", -2),
        "horizon-uint64-max": lambda f: f.attrs.create("horizon", np.uint64(2**64 - 1)),
        "seed-negative": lambda f: f.attrs.__setitem__("seed", -1),
        "return-scale-0": lambda f: f.attrs.__setitem__("return_scale", 0.0),
        "return-scale-array": lambda f: f.attrs.__setitem__("return_scale", np.array([1.0, 2.0])),
        "target-nan": lambda f: f.attrs.__setitem__("target_return", np.nan),
        "num-tasks-4": lambda f: f.attrs.__setitem__("num_tasks", 4),
        "index-repeated": lambda f: f["tasks/b"].attrs.__setitem__("index", 0),
        "index-99": lambda f: f["tasks/b"].attrs.__setitem__("index", 99),
        "name-mismatch": lambda f: f["tasks/b"].attrs.__setitem__("name", "x"),
        "param-string": lambda f: f["tasks/b"].attrs.__setitem__("goal", "far"),
        "param-array": lambda f: f["tasks/b"].attrs.__setitem__("goal", np.arange(3.0)),
        "tasks-dataset": lambda f: (f.__delitem__("tasks"), f.create_dataset("tasks", data=[1, 2, 3])),
        "tasks-empty": lambda f: (f.__delitem__("tasks"), f.create_group("tasks")),
        "soft-link-cycle": lambda f: (f.__delitem__("tasks/c"), f.__setitem__("tasks/c", h5py.SoftLink("/tasks"))),
        "soft-link-dangling": lambda f: (f.__delitem__(o + "rewards"),
                                         f.__setitem__(o + "rewards", h5py.SoftLink("/nowhere"))),
        "external-link": lambda f: (f.__delitem__(o + "rewards"),
                                    f.__setitem__(o + "rewards", h5py.ExternalLink("/etc/hostname", "/x"))),
        "hard-link-cycle": lambda f: f.__setitem__(o + "self", f["tasks/a"]),
        "episodes-missing": lambda f: f.__delitem__("tasks/a/episodes"),
        "prompts-empty-group": lambda f: f.create_group("tasks/a/prompts"),
    }
    for name, edit in cases.items():
        # Accepted by design (docs/data-format.md): fixed-length strings, other float and integer
        # types converted to float32, members the schema does not name.
        expect = "any" if name in ("format-fixed-bytes", "obs-bigendian", "obs-int64-huge", "hard-link-cycle",
                                   "rewards-shuffle-scaleoffset", "obs-float16", "actions-int") else "refuse"
        try:
            add_h5("struct-" + name, h5py_bytes(edit=edit), expect)
        except Exception as e:  # h5py refused to write it: not a case
            print(f"skipped struct-{name}: {e}", file=sys.stderr)
    # A fletcher32-checksummed chunk with a flipped byte: libhdf5's own filter must refuse it.
    STRUCT_PATH = f"{WORK}/tmp.h5"
    write_h5py(STRUCT_PATH)
    with h5py.File(STRUCT_PATH, "r+") as f:
        replace(f, o + "observations", f[o + "observations"][:], fletcher32=True, chunks=(4, 5))
        f.flush()
        off = f[o + "observations"].id.get_chunk_info(0).byte_offset
    b = bytearray(open(STRUCT_PATH, "rb").read())
    b[off + 3] ^= 0x10
    os.remove(STRUCT_PATH)
    add_h5("struct-fletcher32-flip", bytes(b), "refuse")


# ---------------------------------------------------------------- npz files


def npy(arr=None, header=None, body=None, magic=b"\x93NUMPY", version=(1, 0), hlen=None):
    """An .npy blob; `header` (a dict literal string) and `body` override what `arr` gives."""
    if arr is not None:
        header = header or "{'descr': '%s', 'fortran_order': False, 'shape': %s, }" % (
            arr.dtype.str, repr(arr.shape))
        body = arr.tobytes() if body is None else body
    h = header.encode("latin1")
    h += b" " * ((64 - (10 + len(h) + 1) % 64) % 64) + b"\n"
    n = len(h) if hlen is None else hlen
    return magic + bytes(version) + struct.pack("<H", n) + h + body


def make_zip(members, method=8, lie=None):
    """A zip of (name, bytes) members; `lie` edits the central-directory fields of member 0."""
    out, central = io.BytesIO(), []
    for i, (name, data) in enumerate(members):
        nb = name.encode()
        crc = zlib.crc32(data)
        if method == 8:
            co = zlib.compressobj(6, zlib.DEFLATED, -15)
            comp = co.compress(data) + co.flush()
        else:
            comp = data
        fields = dict(crc=crc, comp=len(comp), uncomp=len(data), method=method, flags=0)
        if lie and i == 0:
            fields.update(lie)
        local = out.tell()
        out.write(struct.pack("<IHHHHHIIIHH", 0x04034B50, 20, fields["flags"], fields["method"], 0, 0,
                              fields["crc"], fields["comp"], fields["uncomp"], len(nb), 0) + nb + comp)
        central.append(struct.pack("<IHHHHHHIIIHHHHHII", 0x02014B50, 20, 20, fields["flags"],
                                   fields["method"], 0, 0, fields["crc"], fields["comp"], fields["uncomp"],
                                   len(nb), 0, 0, 0, 0, 0, local) + nb)
    cd = out.tell()
    for c in central:
        out.write(c)
    out.write(struct.pack("<IHHHHIIH", 0x06054B50, 0, 0, len(central), len(central), out.tell() - cd, cd, 0))
    return out.getvalue()


def npy_head(descr, shape):
    """The header of an .npy blob of `descr` and `shape`, without data (no array is made)."""
    return npy(header="{'descr': '%s', 'fortran_order': False, 'shape': %s, }" % (descr, repr(shape)), body=b"")


def bomb_zip(name, header_arr, total, claim=None):
    """A deflate member of `total` bytes: a small npy header (claiming `header_arr`'s shape, or
    `header_arr` itself when it is bytes) + zeros; the zip headers say it unpacks to `claim` bytes
    (default: the truth)."""
    claim = total if claim is None else claim
    head = header_arr if isinstance(header_arr, bytes) else npy(header_arr, body=b"")
    co = zlib.compressobj(9, zlib.DEFLATED, -15)
    crc, comp, chunk = zlib.crc32(head), [co.compress(head)], bytes(1 << 20)
    left = total - len(head)
    while left > 0:
        c = chunk[: min(left, len(chunk))]
        crc = zlib.crc32(c, crc)
        comp.append(co.compress(c))
        left -= len(c)
    comp.append(co.flush())
    comp = b"".join(comp)
    nb = name.encode()
    local = struct.pack("<IHHHHHIIIHH", 0x04034B50, 20, 0, 8, 0, 0, crc, len(comp), claim, len(nb), 0) + nb
    central = struct.pack("<IHHHHHHIIIHHHHHII", 0x02014B50, 20, 20, 0, 8, 0, 0, crc, len(comp), claim, len(nb),
                          0, 0, 0, 0, 0, 0) + nb
    return local + comp + central + struct.pack("<IHHHHIIH", 0x06054B50, 0, 0, 1, 1, len(central),
                                                len(local) + len(comp), 0)


def npz_cases():
    r = np.random.default_rng(5)
    T, S, A = 12, 5, 2
    obs = r.standard_normal((T, S)).astype(np.float32)
    act = r.standard_normal((T, A)).astype(np.float32)
    rew = r.standard_normal(T).astype(np.float32)
    term = np.zeros(T, dtype=bool)

    def ep(**over):
        m = {"observations": npy(obs), "actions": npy(act), "rewards": npy(rew), "terminals": npy(term)}
        m.update(over)
        return [(k + ".npy", v) for k, v in m.items() if v is not None]

    f4 = obs.dtype.str
    add_npz("valid", ep(), "read")
    add_npz("valid-stored", make_zip(ep(), method=0), "read")
    lying = {
        "shape-more-rows": npy(header="{'descr': '%s', 'fortran_order': False, 'shape': (13, 5), }" % f4,
                               body=obs.tobytes()),
        "shape-fewer-rows": npy(header="{'descr': '%s', 'fortran_order': False, 'shape': (11, 5), }" % f4,
                                body=obs.tobytes()),
        "shape-negative": npy(header="{'descr': '%s', 'fortran_order': False, 'shape': (-12, 5), }" % f4,
                              body=obs.tobytes()),
        "shape-huge": npy(header="{'descr': '%s', 'fortran_order': False, 'shape': (4611686018427387904, 2), }"
                          % f4, body=obs.tobytes()),
        "shape-overflow": npy(header="{'descr': '%s', 'fortran_order': False, 'shape': (4294967296, "
                              "4294967296, 16), }" % f4, body=b""),
        "shape-17-dims": npy(header="{'descr': '%s', 'fortran_order': False, 'shape': (%s), }"
                             % (f4, "1, " * 17), body=b"\0\0\0\0"),
        "shape-not-int": npy(header="{'descr': '%s', 'fortran_order': False, 'shape': (12.5, 5), }" % f4,
                             body=obs.tobytes()),
        "descr-f8-for-f4": npy(header="{'descr': '<f8', 'fortran_order': False, 'shape': (12, 5), }",
                               body=obs.tobytes()),
        "descr-object": npy(header="{'descr': '|O', 'fortran_order': False, 'shape': (12, 5), }",
                            body=obs.tobytes()),
        "descr-complex": npy(obs.astype(np.complex64)),
        "descr-float16": npy(obs.astype(np.float16)),
        "descr-structured": npy(header="{'descr': [('x', '<f4')], 'fortran_order': False, 'shape': (12, 5), }",
                                body=obs.tobytes()),
        "descr-garbage": npy(header="{'descr': '<q9', 'fortran_order': False, 'shape': (12, 5), }",
                             body=obs.tobytes()),
        "fortran": npy(header="{'descr': '%s', 'fortran_order': True, 'shape': (12, 5), }" % f4,
                       body=obs.tobytes()),
        "bad-magic": npy(obs, magic=b"\x93NUMPX"),
        "version-9": npy(obs, version=(9, 0)),
        "hlen-past-end": npy(obs, hlen=60000),
        "hlen-zero": npy(obs, hlen=0),
        "dict-unclosed": npy(header="{'descr': '<f4', 'fortran_order': False, 'shape': (12, 5), ", body=b""),
        "dict-no-shape": npy(header="{'descr': '<f4', 'fortran_order': False, }", body=obs.tobytes()),
        "dict-empty": npy(header="", body=obs.tobytes()),
        "nan": npy(np.full((T, S), np.nan, dtype=np.float32)),
        "f8-overflow-f4": npy(np.full((T, S), 1e300)),
        "empty-episode": npy(np.zeros((0, S), dtype=np.float32)),
    }
    for name, blob in lying.items():
        add_npz("npy-" + name, ep(observations=blob), "refuse")
    add_npz("rows-differ", ep(actions=npy(act[:-1])), "refuse")
    add_npz("rewards-missing", ep(rewards=None), "refuse")
    add_npz("terminals-2", ep(terminals=npy(np.full(T, 2, dtype=np.uint8))), "refuse")
    add_npz("terminals-bool-byte-2", ep(terminals=npy(term, body=bytes([2] * T))), "refuse")
    add_npz("duplicate-member", ep() + [("rewards.npy", npy(rew))], "refuse")
    # Lying zip fields.
    add_npz("zip-uncomp-4g", make_zip(ep(), lie=dict(uncomp=0xFFFFFFFE)), "refuse")
    add_npz("zip-uncomp-small", make_zip(ep(), lie=dict(uncomp=100)), "refuse")
    add_npz("zip-comp-huge", make_zip(ep(), lie=dict(comp=0x7FFFFFFF)), "refuse")
    add_npz("zip-crc", make_zip(ep(), lie=dict(crc=0)), "refuse")
    add_npz("zip-method-12", make_zip(ep(), lie=dict(method=12)), "refuse")
    add_npz("zip-encrypted", make_zip(ep(), lie=dict(flags=1)), "refuse")
    add_npz("zip-stored-size-lie", make_zip(ep(), method=0, lie=dict(uncomp=10)), "refuse")
    many = make_zip(ep())
    add_npz("zip-count-65535", many[:-22] + struct.pack("<IHHHHIIH", 0x06054B50, 0, 0, 0xFFFF, 0xFFFF,
                                                         *struct.unpack("<II", many[-10:-2]), 0), "refuse")
    add_npz("zip-cd-offset-past-end", many[:-6] + struct.pack("<IH", 0x7FFFFFF0, 0), "refuse")
    add_npz("zip-empty", make_zip([]), "refuse")
    add_npz("not-a-zip", b"hello, not a zip\n" * 10, "refuse")
    # Zip bombs: 1 GiB of zeros in 1 MB of deflate whose npy header claims a (12, 5) array, the same
    # claiming 4 GiB - 2 bytes (over the reader's 1100:1 bound), and one claiming 100 bytes.
    add_npz("bomb-1gib", bomb_zip("observations.npy", obs, 1 << 30), "refuse")
    add_npz("bomb-claims-4gib", bomb_zip("observations.npy", obs, 1 << 30, claim=0xFFFFFFFE), "refuse")
    add_npz("bomb-claims-100", bomb_zip("observations.npy", obs, 1 << 30, claim=100), "refuse")
    # Truncations and flips of a valid episode file.
    good = make_zip(ep())
    for _ in range(40):
        add_npz("npz-cut", good[: rng.randrange(len(good))], "refuse")
    for _ in range(60):
        add_npz("npz-flip", flip(good), "any")


# ---------------------------------------------------------------- hand-made reliability cases


def metadata_cases():
    """h5py files whose metadata contradict the data or are not text; a damaged `format`."""
    def long_episode(f):  # one 2000-step episode under a horizon of 500
        e = f["tasks/a/episodes"]
        n = 2000
        for k in ("observations", "actions"):
            replace(e, k, np.ones((n, e[k].shape[1]), dtype=np.float32))
        for k in ("rewards",):
            replace(e, k, np.ones(n, dtype=np.float32))
        for k in ("terminals", "truncations", "success"):
            replace(e, k, np.zeros(n, dtype=np.uint8))
        replace(e, "episode_offsets", np.array([0, n]))
    cases = {
        "horizon-2": (dict(horizon=2), None, "more than the dataset's horizon 2"),
        "episode-2000-horizon-500": (dict(horizon=500), long_episode, "more than the dataset's horizon 500"),
        "param-nan": ({}, lambda f: f["tasks/b"].attrs.__setitem__("goal", np.nan), "not a finite number"),
        "param-inf": ({}, lambda f: f["tasks/b"].attrs.__setitem__("goal", -np.inf), "not a finite number"),
        "quality-garbage": ({}, lambda f: f.attrs.__setitem__("quality", np.bytes_(bytes(range(1, 40)))),
                            "quality"),
        "quality-huge": ({}, lambda f: f.attrs.__setitem__("quality", "x" * 100000), "more than 256"),
        "collector-latin1": ({}, lambda f: f.attrs.__setitem__("collector", np.bytes_("caf\xe9".encode("latin1"))),
                             "not valid UTF-8"),
        "family-control": ({}, lambda f: f.attrs.__setitem__("family", "fuzz\x1b[2J"), "control byte"),
        "format-deleted": ({}, lambda f: f.attrs.__delitem__("format"), "the file is damaged"),
    }
    for name, (kw, edit, text) in cases.items():
        add_h5("meta-" + name, h5py_bytes(edit=edit, **kw), "refuse", text)
    add_h5("meta-no-schema", h5py_bytes(edit=lambda f: [f.attrs.__delitem__(k) for k in list(f.attrs)] +
                                        [f.__delitem__("tasks")]), "refuse", "not a harmodt dataset")


def chunk_index_cases(n_cases):
    """A gzip-chunked foreign file (observations in chunks of 250 rows) with one byte of its chunk
    index (a v1 B-tree node, which libhdf5 1.10 does not checksum) flipped: the flips that h5py
    reads back as changed data without an error must be refused."""
    path = f"{WORK}/tmp.h5"
    r = np.random.default_rng(7)
    n, S = 1000, 5
    obs = r.standard_normal((n, S)).astype(np.float32)
    with h5py.File(path, "w") as f:
        f.attrs.update(format="harmodt-dataset", format_version=1, family="fuzz", obs_dim=S, act_dim=1,
                       collector="h5py", quality="", seed=1, horizon=500, return_scale=1.0, target_return=1.0,
                       num_tasks=1)
        g = f.create_group("tasks/a")
        g.attrs.update(name="a", index=0)
        e = g.create_group("episodes")
        e.create_dataset("observations", data=obs, chunks=(250, S), compression="gzip")
        e["actions"] = np.zeros((n, 1), np.float32)
        e["rewards"] = np.zeros(n, np.float32)
        for k in ("terminals", "truncations", "success"):
            e[k] = np.zeros(n, np.uint8)
        e["episode_offsets"] = np.array([0, 500, 1000])
    good = open(path, "rb").read()
    os.remove(path)
    add_h5("chunked-valid", good, "read")
    trees = [i for i in range(len(good) - 5) if good[i:i + 4] == b"TREE" and good[i + 4] == 1]
    # The node: signature, type, level, entries used, two sibling addresses, then keys (chunk size,
    # filter mask, offsets) and child addresses, 216 bytes for the 4 chunks.
    flips = [(t + off, x) for t in trees for off in range(6, 216) for x in (0x01, 0x04, 0x10, 0x80)]
    rng.shuffle(flips)
    added = 0
    for at, x in flips:
        b = bytearray(good)
        b[at] ^= x
        try:
            with h5py.File(io.BytesIO(bytes(b)), "r") as f:
                got = f["tasks/a/episodes/observations"][:]
        except Exception:
            continue  # libhdf5 notices: not the silent case
        if np.array_equal(got, obs):
            continue
        # Silently changed: whole chunks of zeros must be refused; other changes (a chunk read at
        # another address) may pass as plausible data.
        zero_chunk = any(not got[k:k + 250].any() for k in range(0, n, 250))
        add_h5("chunk-index-flip", bytes(b), "refuse" if zero_chunk else "any")
        added += 1
        if added == n_cases:
            break


def npz_reliability_cases():
    """npz episodes that are not files, bombs that would exhaust memory, bytes that break messages."""
    add_npz("fifo", None, "refuse", "a FIFO", make=os.mkfifo)
    add_npz("dev-zero", None, "refuse", "a character device", make=lambda p: os.symlink("/dev/zero", p))
    add_npz("symlink-loop", None, "refuse", "cannot read", make=lambda p: os.symlink(os.path.basename(p), p))
    add_npz("dangling-symlink", None, "refuse", "cannot read", make=lambda p: os.symlink(p + ".nowhere", p))
    add_npz("directory", None, "refuse", "a directory", make=os.mkdir)
    # A 2 MB member inflating to 2 GB whose header claims that much (float32 [13421772, 40]), and a
    # real member of float32 [25000000, 39] zeros (3.9 GB unpacked): over the 1 GiB memory cap.
    head = npy_head("<f4", (13421772, 40))
    add_npz("bomb-2gb-claimed", bomb_zip("observations.npy", head, 1 << 31), "refuse", "memory cap")
    head = npy_head("<f4", (25000000, 39))
    add_npz("bomb-3.9gb-real", bomb_zip("observations.npy", head, len(head) + 25000000 * 39 * 4), "refuse",
            "memory cap")
    # Headers ending in a newline inside the echoed text, and control bytes in a member name.
    T = 12
    obs = np.zeros((T, 5), np.float32)
    for name, header in (("npy-header-newline", "{'descr': '<f4', 'fortran_order': Maybe,\n"),
                         ("npy-header-unclosed-newline", "{'descr': '<f4'\n")):
        add_npz(name, [("observations.npy", npy(header=header, body=obs.tobytes()))], "refuse", "bad .npy header")
    members = [("observations.npy", npy(obs)), ("actions.npy", npy(np.zeros((T, 2), np.float32))),
               ("rewards.npy", npy(np.zeros(T, np.float32))), ("terminals.npy", npy(np.zeros(T, bool)))]
    add_npz("member-name-control", members + [("\x1b[2J\x07bell.npy", b"garbage")], "refuse", "\\x1b[2J")


first_npz = None
for root, _, files in sorted(os.walk(NPZ_DIR)):
    for name in sorted(files):
        if name.endswith(".npz") and first_npz is None:
            first_npz = os.path.join(root, name)
GOOD_NPZ = open(first_npz, "rb").read()

# Bases: an h5py file (earliest format, like h5py's default), one with libver="latest" (checksummed
# metadata) and the harmodt-written sealed file.
plain = h5py_bytes()
add_h5("h5py-valid", plain, "read")
latest = h5py_bytes(libver="latest")
add_h5("h5py-latest-valid", latest, "read")
sealed = open(SEALED, "rb").read()
add_h5("sealed-valid", sealed, "read")
with h5py.File(io.BytesIO(plain), "r") as f:
    N0 = int(f["tasks/a/episodes/episode_offsets"][-1])
mutate("h5py", plain, cuts=120, flips=300, zeros=100, heads=80)
mutate("h5py-latest", latest, cuts=40, flips=100, zeros=40, heads=20)
mutate("sealed", sealed, cuts=40, flips=100, zeros=30, heads=0, changed_expect="refuse")
for i in range(78):  # every byte of the checksum header's text, and a padding byte
    b = bytearray(sealed)
    b[i] ^= 0x01
    add_h5("sealed-header", bytes(b), "refuse")
structural_cases()
npz_cases()
metadata_cases()
chunk_index_cases(40)
npz_reliability_cases()
manifest.close()
print(f"{count} cases in {WORK}/manifest.tsv (seed {SEED})")
