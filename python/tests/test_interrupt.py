"""Ctrl-C during a conversion: KeyboardInterrupt in Python, and no file left
(neither the output nor its temporary)."""

import os
import signal
import subprocess
import sys
import textwrap
import time

CHILD = textwrap.dedent("""
    import sys
    import numpy as np
    import brickfmt
    out = sys.argv[1]
    src = np.random.default_rng(0).integers(0, 4000, size=(512, 512, 512), dtype=np.uint16)  # 256 MiB
    def progress(p):
        if p["slices_done"] >= 8:
            print("converting", flush=True)
    try:
        brickfmt.convert(src, out, codec="zstd:9", threads=1, progress=progress)
    except KeyboardInterrupt:
        print("interrupted", flush=True)
        sys.exit(3)
    print("finished", flush=True)
""")


def test_ctrl_c_cancels_and_leaves_no_file(tmp_path):
    out = tmp_path / "out.brick"
    p = subprocess.Popen([sys.executable, "-c", CHILD, str(out)], stdout=subprocess.PIPE, text=True)
    try:
        assert p.stdout.readline().strip() == "converting"
        p.send_signal(signal.SIGINT)
        t0 = time.monotonic()
        lines = p.stdout.read().split()
        rc = p.wait(timeout=60)
    finally:
        if p.poll() is None:
            p.kill()
    assert rc == 3 and lines[-1] == "interrupted", (rc, lines)
    assert time.monotonic() - t0 < 30
    assert os.listdir(tmp_path) == []
