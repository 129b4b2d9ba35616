#!/usr/bin/python3
"""Reading through `import brickfmt` against the usual Python ways, on the same
volume in the same run: a 256^3 box of level 0 (aligned to the 64^3 bricks and
chunks, and shifted by 32 voxels so that it straddles them) and the whole of
level 1, page cache warm, medians of RUNS reads (after one unmeasured read).

  brickfmt     f.level(k)[box] from a .brick file (64^3 bricks, ghost 1; lz4 and
               zstd:1, byte shuffle where it helps), decoded on every core, GIL released
  np.fromfile  the uncompressed raw file of that level: the z-slabs the box needs
               (np.fromfile with offset/count), then numpy slicing (a copy, so
               that it is a standalone array like the others)
  np.memmap    the same raw file, memory-mapped, sliced and copied
  zarr         zarr-python v2, 64^3 chunks, numcodecs Blosc lz4 clevel 5 + shuffle,
               Blosc on every core
  h5py         h5py, 64^3 chunks, the HDF5 Blosc plugin (32001): lz4 clevel 5 +
               shuffle (HDF5 decodes chunks on one thread)

Level 1 in the raw, zarr and h5py copies is brickfmt's own level 1 (brick-inspect
--extract-level 1), so every tool returns the same voxels (checked).

  /usr/bin/python3 bench/python_read_bench.py [-b BUILD] [-n RUNS] [-w WORK] [-o NAME] [INPUT]

INPUT is anything brick-convert reads (default synth:ct:1024x1024x512:u16, 1 GiB);
WORK keeps the prepared files between runs (default: a temporary directory,
removed). Writes bench/results/python-read-NAME.md and prints it. Needs the
build's Python module and tools, and bench/peers/setup.sh's packages.
"""

import argparse
import json
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
PLUGINS = "/usr/lib/x86_64-linux-gnu/hdf5/serial/plugins"


def sh(*cmd, **kw):
    return subprocess.run([str(c) for c in cmd], check=True, capture_output=True, text=True, **kw).stdout


def load():
    return open("/proc/loadavg").read().split()[0]


def prepare(build, source, work):
    """The raw levels, .brick files (lz4, zstd:1), zarr and HDF5 copies, once per WORK."""
    convert = os.path.join(build, "tools/converter/brick-convert")
    inspect = os.path.join(build, "tools/inspect/brick-inspect")
    done = os.path.join(work, "prepared.json")
    if os.path.exists(done):
        return json.load(open(done))
    import h5py
    import numcodecs
    import zarr

    log(f"preparing {source} in {work}")
    gen = os.path.join(work, "gen.brick")
    sh(convert, source, "--codec", "none", "-q", "-o", gen)
    info = json.loads(sh(inspect, gen, "--json"))
    dtype = np.dtype(info["voxel_type"])
    shapes = [tuple(l["dims"][::-1]) for l in info["levels"][:2]]
    raws = []
    for k in (0, 1):
        raws.append(os.path.join(work, f"level{k}.raw"))
        sh(inspect, gen, "--extract-level", k, "-o", raws[k], "-q")
    os.remove(gen)
    dims = ",".join(map(str, info["dims"]))
    bricks = {}
    for codec in ("lz4", "zstd:1"):
        bricks[codec] = os.path.join(work, f"{codec.replace(':', '')}.brick")
        sh(convert, raws[0], "--dims", dims, "--type", dtype.name, "--codec", codec, "--brick", 64, "-q",
           "-o", bricks[codec])
    blosc = numcodecs.Blosc(cname="lz4", clevel=5, shuffle=numcodecs.Blosc.SHUFFLE)
    zpath, hpath = os.path.join(work, "v.zarr"), os.path.join(work, "v.h5")
    g = zarr.open_group(zarr.DirectoryStore(zpath), mode="w")
    os.environ["HDF5_PLUGIN_PATH"] = PLUGINS
    with h5py.File(hpath, "w", libver="latest") as h:
        for k in (0, 1):
            src = np.memmap(raws[k], dtype=dtype, mode="r", shape=shapes[k])
            chunks = tuple(min(64, n) for n in shapes[k])
            z = g.create_dataset(str(k), shape=shapes[k], chunks=chunks, dtype=dtype, compressor=blosc)
            d = h.create_dataset(f"level{k}", shape=shapes[k], chunks=chunks, dtype=dtype,
                                 compression=32001, compression_opts=(0, 0, 0, 0, 5, 1, 1))
            for z0 in range(0, shapes[k][0], 64):
                slab = np.array(src[z0:z0 + 64])
                z[z0:z0 + 64] = slab
                d[z0:z0 + 64] = slab
    p = {"source": source, "dtype": dtype.name, "shapes": shapes, "raws": raws, "bricks": bricks,
         "zarr": zpath, "h5": hpath}
    json.dump(p, open(done, "w"))
    return p


def log(msg):
    print(f"[python-read] {msg}", file=sys.stderr, flush=True)


def fromfile_box(path, dtype, shape, box):
    """The z-slabs the box needs, read with np.fromfile, then sliced (a copy)."""
    z, y, x = box
    plane = shape[1] * shape[2]
    a = np.fromfile(path, dtype=dtype, count=(z.stop - z.start) * plane, offset=z.start * plane * dtype.itemsize)
    return np.ascontiguousarray(a.reshape((z.stop - z.start,) + shape[1:])[:, y, x])


def cpu_seconds():
    """User + system time of this process, all its threads (CLOCK_PROCESS_CPUTIME_ID)."""
    return time.process_time()


def timed(fn, runs):
    """Median and best wall time, and the median CPU time (all threads) of `runs` calls."""
    fn()  # warm: page cache, allocator, Blosc threads
    times, cpus = [], []
    for _ in range(runs):
        c0, t0 = cpu_seconds(), time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
        cpus.append(cpu_seconds() - c0)
        del out
    return statistics.median(times), min(times), statistics.median(cpus)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("input", nargs="?", default="synth:ct:1024x1024x512:u16")
    ap.add_argument("-b", "--build", default=os.path.join(ROOT, "build"))
    ap.add_argument("-n", "--runs", type=int, default=7)
    ap.add_argument("-w", "--work")
    ap.add_argument("-o", "--name")
    a = ap.parse_args()
    sys.path.insert(0, os.path.join(os.path.abspath(a.build), "python"))
    os.environ["HDF5_PLUGIN_PATH"] = PLUGINS
    import brickfmt
    import h5py
    import numcodecs
    import zarr
    from numcodecs import blosc

    blosc.set_nthreads(os.cpu_count())
    blosc.use_threads = True
    work = a.work or tempfile.mkdtemp(prefix="python-read.", dir=os.environ.get("TMPDIR", "/tmp"))
    os.makedirs(work, exist_ok=True)
    load_before = sh("uptime").strip()
    try:
        p = prepare(a.build, a.input, work)
        dtype = np.dtype(p["dtype"])
        shapes = [tuple(s) for s in p["shapes"]]
        z0 = shapes[0][0] // 2 - 128
        y0 = shapes[0][1] // 2 - 128
        x0 = shapes[0][2] // 2 - 128
        boxes = {
            "256³ box of level 0, on brick borders": (0, np.s_[z0 - z0 % 64:z0 - z0 % 64 + 256,
                                                             y0 - y0 % 64:y0 - y0 % 64 + 256,
                                                             x0 - x0 % 64:x0 - x0 % 64 + 256]),
            "256³ box of level 0, shifted by 32": (0, np.s_[z0 - z0 % 64 + 32:z0 - z0 % 64 + 288,
                                                          y0 - y0 % 64 + 32:y0 - y0 % 64 + 288,
                                                          x0 - x0 % 64 + 32:x0 - x0 % 64 + 288]),
            "the whole of level 1": (1, np.s_[:, :, :]),
        }
        files = {c: brickfmt.open(path) for c, path in p["bricks"].items()}
        zg = zarr.open_group(p["zarr"], mode="r")
        h5 = h5py.File(p["h5"], "r")
        rows = []
        for what, (k, box) in boxes.items():
            box = tuple(slice(*s.indices(n)[:2]) for s, n in zip(box, shapes[k]))
            mm = np.memmap(p["raws"][k], dtype=dtype, mode="r", shape=shapes[k])
            za, hd = zg[str(k)], h5[f"level{k}"]  # opened once, as a user keeps them
            tools = [
                ("brickfmt (lz4)", lambda k=k, box=box: files["lz4"].level(k)[box]),
                ("brickfmt (zstd:1)", lambda k=k, box=box: files["zstd:1"].level(k)[box]),
                ("np.fromfile (raw)", lambda k=k, box=box: fromfile_box(p["raws"][k], dtype, shapes[k], box)),
                ("np.memmap (raw)", lambda mm=mm, box=box: np.array(mm[box])),
                ("zarr (Blosc lz4 + shuffle)", lambda za=za, box=box: za[box]),
                ("h5py (Blosc lz4 + shuffle)", lambda hd=hd, box=box: hd[box]),
            ]
            want = np.array(mm[box])
            for name, fn in tools:
                got = fn()
                if not np.array_equal(got, want):
                    raise SystemExit(f"{name} read different voxels for {what}")
            results = {}
            for name, fn in tools:
                row_load = load()
                med, best, cpu = timed(fn, a.runs)
                results[name] = med
                rows.append((what, name, med, best, cpu, want.nbytes, row_load))
                log(f"{what}: {name}: {med * 1e3:.1f} ms (load {row_load})")
            rows.append((what, None, results, None, None, None, None))
        h5.close()
        load_after = sh("uptime").strip()
    finally:
        if not a.work:
            shutil.rmtree(work, ignore_errors=True)

    name = a.name or ("ct-" + "x".join(map(str, shapes[0][::-1])) + "-" + dtype.name
                      if a.input.startswith("synth:ct:") else os.path.basename(a.input).split(".")[0])
    versions = sh("dpkg-query", "-W", "-f", "${Package} ${Version}, ", "python3-numpy", "python3-zarr",
                  "python3-numcodecs", "python3-h5py", "hdf5-filter-plugin-blosc-serial").rstrip(", ")
    machine = sh("bash", os.path.join(HERE, "peers/machine.sh"), HERE).strip()
    cmd = "/usr/bin/python3 bench/python_read_bench.py" + (f" -n {a.runs}" if a.runs != 7 else "") + \
        (f" {a.input}" if a.input != "synth:ct:1024x1024x512:u16" else "")
    head = git_head()
    out = [f"# Python reads: brickfmt against np.fromfile, zarr and h5py ({name})", "",
           f"Input: {a.input}, level 0 {'×'.join(map(str, shapes[0]))} (z×y×x) {dtype.name}, "
           f"level 1 {'×'.join(map(str, shapes[1]))}. Medians (and best) of {a.runs} reads after one unmeasured read, "
           "page cache warm, every result checked against the raw file. brickfmt: 64³ bricks, ghost 1, lz4 or zstd:1 "
           "(byte shuffle per brick where it helps), all cores; zarr and h5py: 64³ chunks, Blosc lz4 clevel 5 + "
           "byte shuffle (zarr's Blosc on all cores; HDF5 decodes on one thread).",
           f"Generated by `{cmd}` on {time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}, brickfmt {head}.", "",
           machine, f"Load: before `{load_before}`; after `{load_after}`; the 1-minute load when each row started "
           "is in its row.", ""]
    if float(load_before.split("load average:")[1].split(",")[0]) > 0.5:
        out += ["**The machine was shared with other work during this run (load > 0.5): times are noisy; rerun "
                "on a quiet machine.**", ""]
    out += [f"Versions: {versions}.", "",
            "CPU ms is the process's user + system time per read, all threads together (time.process_time): "
            "less disturbed by other work on the machine than the wall time.", "",
            "| read | tool | median ms | best ms | CPU ms | MB/s (median) | load |",
            "| --- | --- | ---: | ---: | ---: | ---: | ---: |"]
    summary = []
    for what, tool, med, best, cpu, nbytes, row_load in rows:
        if tool is None:
            r = med
            b = r["brickfmt (lz4)"]
            summary.append(f"- {what}: brickfmt (lz4) is {r['zarr (Blosc lz4 + shuffle)'] / b:.2f}× faster than "
                           f"zarr and {r['h5py (Blosc lz4 + shuffle)'] / b:.2f}× faster than h5py (goal ≥ 2×); "
                           f"its time is {b / r['np.fromfile (raw)']:.2f}× np.fromfile's (goal ≤ 1.5×) and "
                           f"{b / r['np.memmap (raw)']:.2f}× np.memmap's.")
            continue
        out.append(f"| {what} | {tool} | {med * 1e3:.1f} | {best * 1e3:.1f} | {cpu * 1e3:.0f} | {nbytes / 1e6 / med:.0f} "
                   f"| {row_load} |")
    out += [""] + summary
    text = "\n".join(out) + "\n"
    path = os.path.join(HERE, "results", f"python-read-{name}.md")
    open(path, "w").write(text)
    print(text)
    log(f"wrote {path}")


def git_head():
    try:
        return sh("git", "-C", ROOT, "rev-parse", "--short", "HEAD").strip()
    except subprocess.CalledProcessError:
        return "?"


if __name__ == "__main__":
    main()
