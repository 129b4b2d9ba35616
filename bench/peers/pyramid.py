"""Streaming 2x2x2 mean pyramid in numpy, shared by the Python peers.

The pyramid is the one brick-convert builds with its default `--filter mean`
(spec/FORMAT.md, "Levels of detail"): the level schedule (which axes are halved
from level to level) is taken from brick-convert's own output (brick-inspect
--json, passed in as --levels), and each coarse voxel is the mean of its whole
level-0 footprint, from exact integer sums (float64 sums for float voxels),
rounded once, ties to even. At an odd extent the last coarse voxel has a
shorter footprint. So the coarse levels equal brickfmt's voxel for voxel for
integer voxels (verify.py checks that).

Streaming: level 0 is read from the raw file (plain reads) in z-slabs of CHUNK
planes; each level passes its footprint sums down to the next one in a cascade
and emits its values in slabs of CHUNK planes (whole chunk rows, so a chunked
writer never rewrites a chunk). Memory is one level-0 slab plus, per coarse
level, up to 1.5 slabs of 64-bit sums -- independent of the volume's depth.
"""

import json
import os
import sys

import numpy as np

CHUNK = 64
TYPES = {
    "uint8": "u1", "int8": "i1", "uint16": "u2", "int16": "i2", "uint32": "u4",
    "int32": "i4", "uint64": "u8", "int64": "i8", "float32": "f4", "float64": "f8",
}


def common_args(parser):
    parser.add_argument("--raw", required=True, help="raw input, little-endian, x fastest")
    parser.add_argument("--levels", required=True,
                        help="brick-inspect --json output (or its 'levels' list), or @FILE with it: "
                             "the level schedule, dims and cumulative factors per level")
    parser.add_argument("--type", required=True, help="voxel type: uint16, float32, ...")
    parser.add_argument("--out", required=True)
    return parser


def parse(parser):
    """Parses the arguments; returns (args, levels, numpy dtype)."""
    a = common_args(parser).parse_args()
    return a, load_levels(a.levels), dtype_of(a.type)


def load_levels(text):
    if text.startswith("@"):
        with open(text[1:]) as f:
            text = f.read()
    levels = json.loads(text)
    if isinstance(levels, dict):
        levels = levels["levels"]
    # brick-inspect's "factors" are cumulative from level 0; keep the step from
    # the finer level (1 or 2 per axis)
    out, prev = [], (1, 1, 1)
    for l in levels:
        cum = tuple(l["factors"])
        out.append((tuple(l["dims"]), tuple(c // p for c, p in zip(cum, prev))))
        prev = cum
    return out


def dtype_of(name):
    return np.dtype("<" + TYPES[name])


def level_shapes(levels):
    """numpy shapes (z, y, x) of every level."""
    return [(d[2], d[1], d[0]) for d, _ in levels]


class _Level:
    """One coarse level of the cascade: reduces its finer level's sums."""

    def __init__(self, k, levels, dtype, n0):
        self.k = k
        dims, f = levels[k]
        self.f = f  # per-axis factor from level k-1 (x, y, z)
        self.dims = dims
        self.dtype = dtype
        self.acc = np.float64 if dtype.kind == "f" else (np.int64 if dtype.kind == "i" else np.uint64)
        # cumulative factor from level 0 and footprint length of every voxel, per axis
        cum = [1, 1, 1]
        for _, ff in levels[1:k + 1]:
            cum = [c * a for c, a in zip(cum, ff)]
        self.count = []
        for a in range(3):
            i = np.arange(dims[a], dtype=np.int64)
            self.count.append((np.minimum((i + 1) * cum[a], n0[a]) - i * cum[a]).astype(self.acc))
        self.carry = None  # one unpaired z plane of sums
        self.buf = []  # reduced planes waiting to be emitted
        self.buffered = 0
        self.z_out = 0  # next z to emit

    def _reduce_xy(self, s):
        s = s.astype(self.acc, copy=False)
        if self.f[0] == 2:
            out = s[:, :, 0::2].copy()
            out[:, :, : s.shape[2] // 2] += s[:, :, 1::2]
            s = out
        if self.f[1] == 2:
            out = s[:, 0::2, :].copy()
            out[:, : s.shape[1] // 2, :] += s[:, 1::2, :]
            s = out
        return s

    def push(self, sums):
        """sums: (dz, y, x) footprint sums of the finer level, in z order."""
        # reduce in pieces of 8 planes so the 64-bit copy of a level-0 slab stays small
        for p in range(0, sums.shape[0], 8):
            s = self._reduce_xy(sums[p:p + 8])
            if self.f[2] == 2:
                if self.carry is not None:
                    s = np.concatenate([self.carry, s])
                    self.carry = None
                if s.shape[0] % 2:
                    self.carry = s[-1:].copy()
                    s = s[:-1]
                s = s[0::2] + s[1::2]
            if s.shape[0]:
                self.buf.append(s)
                self.buffered += s.shape[0]
        while self.buffered >= CHUNK:
            yield from self._emit(CHUNK)

    def finish(self):
        if self.carry is not None:
            self.buf.append(self.carry)
            self.buffered += 1
            self.carry = None
        while self.buffered:
            yield from self._emit(min(CHUNK, self.buffered))

    def _emit(self, n):
        allbuf = np.concatenate(self.buf) if len(self.buf) > 1 else self.buf[0]
        s, rest = allbuf[:n], allbuf[n:]
        self.buf = [rest] if rest.shape[0] else []
        self.buffered = rest.shape[0]
        z0 = self.z_out
        self.z_out += n
        v = np.empty(s.shape, dtype=self.dtype)
        cyx = self.count[1][:, None] * self.count[0][None, :]
        for p in range(0, n, 8):  # in pieces of 8 planes: the temporaries stay small
            sp = s[p:p + 8]
            c = self.count[2][z0 + p:z0 + p + sp.shape[0], None, None] * cyx
            if self.dtype.kind == "f":
                v[p:p + 8] = sp / c
            else:
                q = sp // c
                r = sp - q * c
                up = (2 * r > c) | ((2 * r == c) & (q % 2 == 1))
                v[p:p + 8] = q + up.astype(self.acc)
        yield self.k, z0, v, s


def read_slabs(raw, shape, dtype):
    """(z0, array (dz, y, x)) for the raw file in slabs of CHUNK planes, read with
    plain read() calls (not np.memmap, whose mapped file pages would count in the
    peer's resident memory)."""
    plane = shape[1] * shape[2]
    with open(raw, "rb", buffering=0) as f:
        for z0 in range(0, shape[0], CHUNK):
            dz = min(CHUNK, shape[0] - z0)
            slab = np.empty((dz, shape[1], shape[2]), dtype=dtype)
            view = memoryview(slab.reshape(-1).view(np.uint8))
            got = 0
            while got < view.nbytes:
                n = f.readinto(view[got:])
                if not n:
                    raise EOFError(f"{raw}: short read at plane {z0}")
                got += n
            assert slab.size == dz * plane
            yield z0, slab


def stream(raw, levels, dtype):
    """Yields (level, z0, values) with values (dz, y, x) of the level's type,
    dz = CHUNK except for a level's last slab; each level in z order."""
    n0 = levels[0][0]
    shape = level_shapes(levels)[0]
    chain = [_Level(k, levels, dtype, n0) for k in range(1, len(levels))]

    def feed(k, sums):  # feed level k (index k-1 in chain) and pass on what it emits
        for kk, z0, v, s in chain[k - 1].push(sums):
            yield kk, z0, v
            if kk < len(levels) - 1:
                yield from feed(kk + 1, s)

    def flush(k):
        for kk, z0, v, s in chain[k - 1].finish():
            yield kk, z0, v
            if kk < len(levels) - 1:
                yield from feed(kk + 1, s)
        if k < len(levels) - 1:
            yield from flush(k + 1)

    for z0, slab in read_slabs(raw, shape, dtype):
        yield 0, z0, slab
        if len(levels) > 1:
            yield from feed(1, slab)
        del slab
    if len(levels) > 1:
        yield from flush(1)


def report(out, info):
    """One line of JSON on stderr that run.sh keeps as the peer's note."""
    sys.stderr.write("peer-info " + json.dumps({"file": os.path.basename(out), **info}) + "\n")


def tree_bytes(path):
    if os.path.isfile(path):
        return os.path.getsize(path)
    return sum(os.path.getsize(os.path.join(d, f)) for d, _, fs in os.walk(path) for f in fs)
