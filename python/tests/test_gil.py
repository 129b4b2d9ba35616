"""Reading and converting release the GIL: a second Python thread keeps
counting at a good part of its free-running rate during a long read (or
conversion) in the first. Had the native call held the GIL, the counter could
only have run around its start and end (a switch interval, 5 ms, each)."""

import threading
import time

import numpy as np

import brickfmt


class Counter(threading.Thread):
    """Counts as fast as pure Python can while `running`."""

    def __init__(self):
        super().__init__(daemon=True)
        self.n = 0
        self.running = True

    def run(self):
        while self.running:
            self.n += 1


def rates_around(work):
    """(free-running counts/s with the main thread asleep, counts/s while `work()` ran, its seconds)."""
    c = Counter()
    c.start()
    try:
        time.sleep(0.1)
        n0, t0 = c.n, time.perf_counter()
        time.sleep(0.3)
        free = (c.n - n0) / (time.perf_counter() - t0)
        n1, t1 = c.n, time.perf_counter()
        work()
        seconds = time.perf_counter() - t1
        during = (c.n - n1) / seconds
    finally:
        c.running = False
        c.join()
    return free, during, seconds


def repeated(work, at_least=0.4):
    """work() again and again until `at_least` seconds have passed: one call may be short on a
    fast machine. Each call is still one long native call, and between calls the GIL is
    taken for a moment only, so a held GIL would still show."""
    def run():
        t = time.perf_counter()
        while time.perf_counter() - t < at_least:
            work()
    return run


def ramp_with_noise(shape):
    """Smooth with some noise: compresses, but not to nothing (so decoding takes time)."""
    z, y, x = np.indices(shape, dtype=np.uint16)
    return z * 7 + y * 3 + x + np.random.default_rng(0).integers(0, 16, size=shape, dtype=np.uint16)


def test_read_releases_the_gil(tmp_path):
    # bzip2 decodes at a few tens of MB/s: reading 4 MiB on one thread is a long native call.
    src = ramp_with_noise((64, 128, 256))
    brickfmt.convert(src, tmp_path / "g.brick", brick=32, codec="bzip2:1")
    with brickfmt.open(tmp_path / "g.brick", threads=1) as f:
        free, during, seconds = rates_around(repeated(lambda: f[...]))
    assert seconds > 0.15, "the read was too short to tell"
    assert during > 0.25 * free, (free, during, seconds)


def test_convert_releases_the_gil(tmp_path):
    src = ramp_with_noise((256, 256, 256))  # 32 MiB, lz4 on one thread
    free, during, seconds = rates_around(
        repeated(lambda: brickfmt.convert(src, tmp_path / "c.brick", brick=32, codec="lz4", threads=1)))
    assert seconds > 0.15, "the conversion was too short to tell"
    assert during > 0.25 * free, (free, during, seconds)
