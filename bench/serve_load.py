#!/usr/bin/python3
"""Load test of brick-serve against `python3 -m http.server` serving the static
export of the same volume (the baseline). N client processes fetch random
precomputed chunks (level 0 and up, a fixed seed, the same sequence for every
server) over keep-alive connections, a fixed number of requests each; the
table gives requests/s, p50/p99 latency, bytes/s and the server's peak RSS.

  bench/serve_load.py --bin build --clients 8 --requests 300 [--input synth:ct:256x256x256:i16]

Loopback only; bounded by --requests. The machine is shared: the table records
the load average before and after; rerun on a quiet machine for final numbers."""

import argparse
import http.client
import json
import multiprocessing
import os
import random
import re
import shutil
import subprocess
import sys
import tempfile
import time


def client(args):
    host, port, prefix, paths, gzip_ok = args
    conn = http.client.HTTPConnection(host, port, timeout=60)
    lat, nbytes, errors = [], 0, 0
    headers = {"Accept-Encoding": "gzip"} if gzip_ok else {}
    for p in paths:
        t0 = time.perf_counter()
        for attempt in range(3):
            try:
                conn.request("GET", prefix + p, headers=headers)
                r = conn.getresponse()
                body = r.read()
                if r.status != 200:
                    errors += 1
                nbytes += len(body)
                if r.getheader("Connection", "").lower() == "close" or r.version == 10:
                    conn.close()
                break
            except (http.client.HTTPException, ConnectionError, OSError):
                conn.close()
                conn = http.client.HTTPConnection(host, port, timeout=60)
        else:
            errors += 1
        lat.append(time.perf_counter() - t0)
    return lat, nbytes, errors


def rss_kib(pid):
    out = {}
    with open("/proc/%d/status" % pid) as f:
        for line in f:
            if line.startswith(("VmHWM:", "VmRSS:")):
                out[line.split(":")[0]] = int(line.split()[1])
    return out


def percentile(v, q):
    v = sorted(v)
    return v[min(len(v) - 1, int(round(q * (len(v) - 1))))]


def run_load(name, host, port, prefix, sequences, gzip_ok, pid):
    with multiprocessing.Pool(len(sequences)) as pool:
        t0 = time.perf_counter()
        results = pool.map(client, [(host, port, prefix, s, gzip_ok) for s in sequences])
        wall = time.perf_counter() - t0
    lat = [x for r in results for x in r[0]]
    nbytes = sum(r[1] for r in results)
    errors = sum(r[2] for r in results)
    mem = rss_kib(pid)
    return {"server": name, "requests": len(lat), "errors": errors, "seconds": wall, "rps": len(lat) / wall,
            "p50_ms": 1000 * percentile(lat, 0.5), "p99_ms": 1000 * percentile(lat, 0.99),
            "MiB_per_s": nbytes / wall / 2**20, "peak_rss_MiB": mem.get("VmHWM", 0) / 1024,
            "rss_MiB": mem.get("VmRSS", 0) / 1024}


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--bin", default="build", help="the build directory (tools/*/brick-*)")
    ap.add_argument("--input", default="synth:ct:256x256x256:i16")
    ap.add_argument("--brick", default="32")
    ap.add_argument("--clients", type=int, default=8)
    ap.add_argument("--requests", type=int, default=300, help="per client")
    ap.add_argument("--threads", type=int, default=0, help="brick-serve --threads (0: its default)")
    ap.add_argument("--out", help="also write the Markdown table here")
    a = ap.parse_args()
    tool = lambda n, d: os.path.join(a.bin, "tools", d, n)  # noqa: E731
    work = tempfile.mkdtemp(prefix="brick-serve-load-")
    procs = []
    try:
        brick = os.path.join(work, "vol.brick")
        subprocess.run([tool("brick-convert", "converter"), a.input, "-o", brick, "--brick", a.brick, "-q"], check=True)
        export = os.path.join(work, "static", "vol")
        os.makedirs(os.path.dirname(export))
        subprocess.run([tool("brick-export", "export"), brick, "--to", "precomputed", export, "-q"], check=True)
        info = json.load(open(os.path.join(export, "info")))
        chunks = [s["key"] + "/" + n for s in info["scales"] for n in os.listdir(os.path.join(export, s["key"]))]
        rng = random.Random(42)
        sequences = [[rng.choice(chunks) for _ in range(a.requests)] for _ in range(a.clients)]
        load_before = os.getloadavg()

        cmd = [tool("brick-serve", "serve"), brick, "--port", "0", "--json", "--quiet",
               "--max-connections", str(4 * a.clients + 16)]
        if a.threads:
            cmd += ["--threads", str(a.threads)]
        serve = subprocess.Popen(cmd, stdout=subprocess.PIPE)
        procs.append(serve)
        url = json.loads(serve.stdout.readline())["url"]
        port = int(re.search(r":(\d+)/", url).group(1))
        rows = [run_load("brick-serve (virtual, identity)", "127.0.0.1", port, "/vol/precomputed/", sequences, False,
                         serve.pid),
                run_load("brick-serve (virtual, gzip)", "127.0.0.1", port, "/vol/precomputed/", sequences, True,
                         serve.pid)]
        conn = http.client.HTTPConnection("127.0.0.1", port)
        conn.request("GET", "/_brick-serve/stats")
        stats = json.loads(conn.getresponse().read())
        serve.terminate()
        serve.wait(timeout=10)

        py = subprocess.Popen([sys.executable, "-u", "-m", "http.server", "0", "--bind", "127.0.0.1", "--directory",
                               os.path.join(work, "static")], stdout=subprocess.PIPE, stderr=subprocess.DEVNULL)
        procs.append(py)
        line = py.stdout.readline().decode()
        port = int(re.search(r"port (\d+)", line).group(1))
        rows.append(run_load("python3 -m http.server (static export)", "127.0.0.1", port, "/vol/", sequences, False,
                             py.pid))
        py.terminate()
        py.wait(timeout=10)
        load_after = os.getloadavg()

        d = stats["datasets"][0]
        lines = ["| server | requests | errors | req/s | p50 ms | p99 ms | MiB/s | peak RSS MiB |",
                 "| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: |"]
        for r in rows:
            lines.append("| %s | %d | %d | %.0f | %.2f | %.2f | %.1f | %.1f |" % (
                r["server"], r["requests"], r["errors"], r["rps"], r["p50_ms"], r["p99_ms"], r["MiB_per_s"],
                r["peak_rss_MiB"]))
        lines.append("")
        lines.append("%s, bricks %s, %d chunks in %d scales; %d clients x %d requests; %d cores; load average "
                     "%.2f before, %.2f after (1 min)" % (a.input, a.brick, len(chunks), len(info["scales"]),
                                                          a.clients, a.requests, os.cpu_count(), load_before[0],
                                                          load_after[0]))
        lines.append("brick-serve: %d chunk requests, %d bricks decoded (one request per brick per chunk; %.1f "
                     "requests per decoded brick), cache hits %d" % (
                         stats["chunk_requests"], d["bricks_decoded"],
                         stats["chunk_requests"] / max(1, d["bricks_decoded"]), d["cache_hits"]))
        text = "\n".join(lines)
        print(text)
        if a.out:
            open(a.out, "w").write(text + "\n")
    finally:
        for p in procs:
            if p.poll() is None:
                p.kill()
        shutil.rmtree(work, ignore_errors=True)


if __name__ == "__main__":
    main()
