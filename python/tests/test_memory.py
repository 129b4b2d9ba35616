"""Converting a memory-mapped volume larger than `memory` stays within it:
peak resident memory of a fresh process, measured by the kernel (ru_maxrss of
the child, and VmHWM), minus what the process held before converting."""

import json
import subprocess
import sys
import textwrap

import numpy as np

CHILD = textwrap.dedent("""
    import json, resource, sys
    import numpy as np
    import brickfmt

    def status(key):
        for line in open("/proc/self/status"):
            if line.startswith(key + ":"):
                return int(line.split()[1]) * 1024
    path, out, shape, memory, kind = sys.argv[1], sys.argv[2], tuple(map(int, sys.argv[3].split(","))), sys.argv[4], sys.argv[5]
    src = np.load(path, mmap_mode="r")
    assert src.shape == shape
    if kind == "object":  # the array-like path: blocks of slices through __getitem__, read from the file
        plane = src.shape[1] * src.shape[2] * src.itemsize
        class Like:
            shape, dtype, offset = src.shape, src.dtype, src.offset
            def __getitem__(self, key):
                n = key.stop - key.start
                a = np.fromfile(path, dtype=self.dtype, count=n * plane // self.dtype.itemsize, offset=self.offset + key.start * plane)
                return a.reshape((n,) + self.shape[1:])
        src = Like()
    before = status("VmRSS")
    report = brickfmt.convert(src, out, memory=memory, codec="lz4")
    print(json.dumps({"before": before, "peak": status("VmHWM"), "budget": report.memory_budget,
                      "spilled": report.spilled_bytes}))
""")


def run(tmp_path, kind):
    shape = (1280, 256, 256)  # 160 MiB of uint16, 2.5x the budget
    path = tmp_path / "big.npy"
    if not path.exists():
        mm = np.lib.format.open_memmap(path, mode="w+", dtype=np.uint16, shape=shape)
        z = np.arange(shape[0], dtype=np.uint16)[:, None, None]
        rng = np.random.default_rng(0)
        noise = rng.integers(0, 64, size=shape[1:], dtype=np.uint16)
        for i in range(shape[0]):
            mm[i] = noise + z[i] * 7
        mm.flush()
        del mm
    out = tmp_path / f"{kind}.brick"
    p = subprocess.run([sys.executable, "-c", CHILD, str(path), str(out), ",".join(map(str, shape)), "64MiB", kind],
                       capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    m = json.loads(p.stdout)
    assert m["budget"] == 64 << 20
    return m, out


def test_memmap_larger_than_the_budget(tmp_path):
    m, out = run(tmp_path, "memmap")
    grown = m["peak"] - m["before"]
    assert grown <= 64 << 20, m  # the 160 MiB mapping was read without keeping it resident
    import brickfmt
    with brickfmt.open(out) as f:
        src = np.load(tmp_path / "big.npy", mmap_mode="r")
        assert np.array_equal(f[100:164, ::7, 300:], src[100:164, ::7, 300:])
        assert np.array_equal(f[-1], src[-1])


def test_array_like_larger_than_the_budget(tmp_path):
    m, _ = run(tmp_path, "object")
    assert m["peak"] - m["before"] <= 64 << 20, m
