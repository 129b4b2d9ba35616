#!/usr/bin/python3
"""brick-serve's and brick-export's views read by other people's readers.

For every fixture (every voxel type, odd sizes, a 1-slice volume, a
1-voxel volume, several components, int64 beyond int32, and the real MRI
/usr/share/mricron/templates/ch2.nii.gz), against `brick-inspect
--extract-level` of every level:
  - zarr-python (Debian python3-zarr 2.13) reads the OME-Zarr view over HTTP
    through fsspec + aiohttp, and the static `brick-export --to ome-zarr` tree
    from disk;
  - precomputed_reader.py (written from Neuroglancer's spec) reads the virtual
    precomputed view over HTTP, the unsharded export and the sharded exports
    (identity and murmurhash3_x86_128) from disk.
Plus the tools' command-line contract (help, version, refusing to overwrite,
memory budget, no partial trees). Prints 'N passed, N failed'."""

import argparse
import gzip
import http.client
import json
import os
import shutil
import subprocess
import sys
import tempfile
import urllib.parse

import numpy as np
import zarr

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import precomputed_reader as pr  # noqa: E402

NUMPY = {"uint8": "<u1", "int8": "<i1", "uint16": "<u2", "int16": "<i2", "uint32": "<u4", "int32": "<i4",
         "uint64": "<u8", "int64": "<i8", "float32": "<f4", "float64": "<f8"}
passed = failed = 0


def ok(cond, what):
    global passed, failed
    if cond:
        passed += 1
    else:
        failed += 1
        print("FAIL:", what, flush=True)


def run(args, **kw):
    return subprocess.run(args, stdout=subprocess.PIPE, stderr=subprocess.PIPE, timeout=600, **kw)


class Http:
    """Keep-alive GETs to the loopback server."""

    def __init__(self, base):
        u = urllib.parse.urlparse(base)
        self.host, self.port, self.prefix = u.hostname, u.port, u.path.rstrip("/")
        self.conn = http.client.HTTPConnection(self.host, self.port, timeout=30)

    def get(self, path, headers=None):
        for attempt in range(2):
            try:
                self.conn.request("GET", self.prefix + path, headers=headers or {})
                r = self.conn.getresponse()
                return r.status, dict((k.lower(), v) for k, v in r.getheaders()), r.read()
            except (http.client.HTTPException, ConnectionError):
                self.conn.close()
                self.conn = http.client.HTTPConnection(self.host, self.port, timeout=30)
        raise RuntimeError("no answer for " + path)


def levels_of(inspect, path, work):
    """Every level as extracted by brick-inspect: arrays indexed [z, y, x, c]."""
    d = json.loads(run([inspect, path, "--json"]).stdout)
    out = []
    for k, lv in enumerate(d["levels"]):
        raw = os.path.join(work, "level.raw")
        r = run([inspect, path, "--extract-level", str(k), "-o", raw, "-q"])
        assert r.returncode == 0, r.stderr
        dims = lv["dims"]
        a = np.fromfile(raw, dtype=NUMPY[d["voxel_type"]]).reshape(dims[2], dims[1], dims[0], d["components"])
        out.append(a)
    return d, out


def same(a, b):
    if a.shape != b.shape or a.dtype != b.dtype:
        return False
    if a.dtype.kind == "f":
        return bool(np.array_equal(a, b, equal_nan=True))
    return bool(np.array_equal(a, b))


def precomputed_expected(desc, level):
    """What the precomputed view must hold for a level: [x, y, z, c], in its served type."""
    a = level.transpose(2, 1, 0, 3)
    t = desc["voxel_type"]
    if t == "float64":
        return a.astype("<f4")
    if t == "int64":
        return a.astype("<i4") if a.min() >= -2**31 and a.max() < 2**31 else a.astype("<f4")
    return a


def check_precomputed(name, desc, levels, fetch, label, expect_sharded=False):
    info = json.loads(fetch("info"))
    try:
        pr.validate_info(info)
        ok(True, "")
    except (pr.SpecError, KeyError) as e:
        ok(False, "%s %s: info against the spec: %s" % (name, label, e))
        return
    ok(len(info["scales"]) == len(levels), "%s %s: one scale per level" % (name, label))
    ok(all(("sharding" in s) == expect_sharded for s in info["scales"]), "%s %s: sharding" % (name, label))
    if desc["voxel_type"] in ("float64",) or (desc["voxel_type"] == "int64" and info["data_type"] == "float32"):
        ok(any("served as" in w for w in info["brickfmt"]["warnings"]), "%s %s: warning in info" % (name, label))
    for k, lv in enumerate(levels):
        s = info["scales"][k]
        ok(s["size"] == list(lv.shape[2::-1]), "%s %s: scale %d size" % (name, label, k))
        ok(s["chunk_sizes"] == [desc["brick_inner"]], "%s %s: chunk size = brick" % (name, label))
        try:
            got = pr.read_scale(lambda key: fetch(key), info, k)
        except pr.SpecError as e:
            ok(False, "%s %s scale %d: %s" % (name, label, k, e))
            continue
        ok(same(got, precomputed_expected(desc, lv)), "%s %s: scale %d equals --extract-level %d" % (name, label, k, k))


def check_zarr(name, desc, levels, group, label):
    attrs = group.attrs.asdict()
    ms = attrs["multiscales"][0]
    ok(ms["version"] == "0.4", "%s %s: NGFF version" % (name, label))
    c = desc["components"]
    axes = [a["name"] for a in ms["axes"]]
    ok(axes == (["c"] if c > 1 else []) + ["z", "y", "x"], "%s %s: axes %s" % (name, label, axes))
    for k, lv in enumerate(levels):
        arr = group[ms["datasets"][k]["path"]]
        want = lv.transpose(3, 0, 1, 2) if c > 1 else lv[..., 0]
        got = arr[...]
        ok(got.dtype == np.dtype(NUMPY[desc["voxel_type"]]), "%s %s: level %d dtype" % (name, label, k))
        ok(same(got, want), "%s %s: level %d equals --extract-level" % (name, label, k))
        t = ms["datasets"][k]["coordinateTransformations"]
        geo = desc["levels"][k]
        ok(t[0]["type"] == "scale" and t[1]["type"] == "translation", "%s %s: transform order" % (name, label))
        ok(t[0]["scale"][-3:] == geo["spacing"][::-1], "%s %s: level %d scale = spacing" % (name, label, k))
        ok(t[1]["translation"][-3:] == geo["origin"][::-1], "%s %s: level %d translation = origin" % (name, label, k))


def make_fixtures(convert, work):
    fx = []

    def conv(name, args):
        path = os.path.join(work, "data", name + ".brick")
        r = run([convert] + args + ["-o", path, "-q"])
        assert r.returncode == 0, (args, r.stderr)
        fx.append(path)

    os.makedirs(os.path.join(work, "data"))
    for t in ("u8", "i8", "u16", "i16", "u32", "i32", "u64", "i64", "f32", "f64"):
        conv("noise-" + t, ["synth:noise:19x13x7:" + t, "--brick", "8,8,4", "--ghost", "1"])
    conv("ramp-odd", ["synth:ramp:37x29x23:u16", "--brick", "16,16,8", "--ghost", "2", "--layout", "morton"])
    conv("slice", ["synth:sphere:33x17x1:u8", "--brick", "16"])
    conv("voxel", ["synth:ramp:1x1x1:f32", "--brick", "4"])
    rng = np.random.default_rng(5)
    rgb = rng.integers(0, 60000, size=(5, 9, 11, 3), dtype=np.uint16)  # z, y, x, c
    rgb.tofile(os.path.join(work, "rgb.raw"))
    conv("rgb", [os.path.join(work, "rgb.raw"), "--dims", "11,9,5", "--type", "u16", "--components", "3",
                 "--brick", "4", "--spacing", "0.3,0.3,1.2"])
    big = np.arange(6 * 5 * 4, dtype=np.int64).reshape(4, 5, 6) * (2**40) - 2**45
    big.tofile(os.path.join(work, "big.raw"))
    conv("i64-wide", [os.path.join(work, "big.raw"), "--dims", "6,5,4", "--type", "i64", "--brick", "4"])
    nan = rng.standard_normal((6, 7, 8)).astype("<f8")
    nan[0, 0, :3] = [np.nan, np.inf, -np.inf]
    nan.tofile(os.path.join(work, "nan.raw"))
    conv("f64-specials", [os.path.join(work, "nan.raw"), "--dims", "8,7,6", "--type", "f64", "--brick", "4"])
    mri = "/usr/share/mricron/templates/ch2.nii.gz"
    if os.path.exists(mri):
        conv("ch2", [mri, "--brick", "64", "--codec", "zstd"])
    else:
        ok(False, "the real MRI %s is missing (scripts/setup.sh installs mricron-data)" % mri)
    return fx


def cli_contract(serve, export, fx, work):
    for tool in (serve, export):
        r = run([tool, "--help"])
        ok(r.returncode == 0 and b"Exit codes" in r.stdout, "%s --help" % tool)
        r = run([tool, "--version"])
        ok(r.returncode == 0 and b"brickfmt" in r.stdout, "%s --version" % tool)
    ok(run([serve]).returncode == 2, "brick-serve without paths is a usage error")
    ok(run([serve, os.path.join(work, "nothing")]).returncode == 3, "brick-serve on a missing path: I/O error")
    target = os.path.join(work, "exists")
    os.makedirs(target)
    open(os.path.join(target, "keep"), "w").write("keep")
    r = run([export, fx[0], "--to", "precomputed", target, "-q"])
    ok(r.returncode == 2 and os.listdir(target) == ["keep"], "export refuses an existing directory")
    r = run([export, fx[0], "--to", "ome-zarr", target, "-q", "--force"])
    ok(r.returncode == 0 and os.path.exists(os.path.join(target, ".zgroup")) and
       not os.path.exists(os.path.join(target, "keep")), "export --force replaces it")
    r = run([export, fx[0], "--to", "precomputed", os.path.join(work, "tiny"), "--memory", "1k", "-q"])
    ok(r.returncode == 6, "export within 1 KiB: memory budget too small (%d)" % r.returncode)
    leftovers = [n for n in os.listdir(work) if ".tmp-" in n]
    ok(not os.path.exists(os.path.join(work, "tiny")) and not leftovers, "no partial tree left: %s" % leftovers)
    damaged = os.path.join(work, "damaged.brick")
    data = bytearray(open(fx[-1], "rb").read())
    data[-20] ^= 0xFF  # a payload byte of the last brick on disk
    open(damaged, "wb").write(bytes(data))
    r = run([export, damaged, "--to", "precomputed", os.path.join(work, "dmg"), "-q"])
    ok(r.returncode == 4 and not os.path.exists(os.path.join(work, "dmg")), "damaged input: exit 4, no tree")


def main():
    ap = argparse.ArgumentParser()
    for t in ("convert", "inspect", "serve", "export"):
        ap.add_argument("--" + t, required=True)
    a = ap.parse_args()
    work = tempfile.mkdtemp(prefix="brick-serve-readers-")
    server = None
    try:
        fx = make_fixtures(a.convert, work)
        server = subprocess.Popen([a.serve, os.path.join(work, "data"), "--port", "0", "--json", "--threads", "2"],
                                  stdout=subprocess.PIPE, stderr=subprocess.PIPE)
        index = json.loads(server.stdout.readline())
        base = index["url"].rstrip("/")
        client = Http(base)
        for path in fx:
            name = os.path.basename(path)[:-6]
            desc, levels = levels_of(a.inspect, path, work)

            def http_fetch(key, name=name):
                status, headers, body = client.get("/%s/precomputed/%s" % (name, key), {"Accept-Encoding": "gzip"})
                if status == 404:
                    return None
                if headers.get("content-encoding") == "gzip":
                    body = gzip.decompress(body)
                return body

            check_precomputed(name, desc, levels, http_fetch, "http")
            store = zarr.storage.FSStore(base + "/" + name + "/zarr", mode="r")
            check_zarr(name, desc, levels, zarr.open_group(store, mode="r"), "zarr over http")

            out = os.path.join(work, "out-" + name)
            variants = [("unsharded", [], False),
                        ("sharded-identity", ["--sharded"], True),
                        ("sharded-murmur", ["--sharded", "--hash", "murmurhash3_x86_128", "--minishard-bits", "2",
                                            "--shard-bits", "1", "--compress", "none"], True)]
            for label, extra, sharded in variants:
                r = run([a.export, path, "--to", "precomputed", out, "-q", "--force", "--threads", "2"] + extra)
                ok(r.returncode == 0, "%s export %s: %s" % (name, label, r.stderr.decode()[-300:]))

                def disk_fetch(key, out=out):
                    p = os.path.join(out, key)
                    return open(p, "rb").read() if os.path.exists(p) else None

                check_precomputed(name, desc, levels, disk_fetch, label, sharded)
            r = run([a.export, path, "--to", "ome-zarr", out, "-q", "--force"])
            ok(r.returncode == 0, "%s export ome-zarr" % name)
            check_zarr(name, desc, levels, zarr.open_group(out, mode="r"), "zarr export")
            shutil.rmtree(out)
        status, _, body = client.get("/_brick-serve/stats")
        stats = json.loads(body)
        ok(status == 200 and stats["status"]["5xx"] == 0, "no server errors: %s" % stats["status"])
        cli_contract(a.serve, a.export, fx, work)
    finally:
        if server:
            server.terminate()
            try:
                rc = server.wait(timeout=10)
                ok(rc == 0, "brick-serve exits 0 on SIGTERM (%s)" % rc)
            except subprocess.TimeoutExpired:
                server.kill()
                ok(False, "brick-serve did not stop on SIGTERM")
        shutil.rmtree(work, ignore_errors=True)
    print("%d passed, %d failed" % (passed, failed))
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
