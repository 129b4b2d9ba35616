"""Reading and converting release the GIL: a second Python thread makes
progress while a long read (or conversion) runs in the first."""

import threading
import time

import numpy as np

import brickfmt
from conftest import sample_volume


class Counter(threading.Thread):
    """Counts as fast as pure Python can while `running`."""

    def __init__(self):
        super().__init__(daemon=True)
        self.n = 0
        self.running = True

    def run(self):
        while self.running:
            self.n += 1


def progress_during(work, repeats=3):
    """Counter increments that happened while `work()` was running, per call."""
    c = Counter()
    c.start()
    time.sleep(0.05)
    made = []
    for _ in range(repeats):
        before = c.n
        t0 = time.perf_counter()
        work()
        made.append((c.n - before, time.perf_counter() - t0))
    c.running = False
    c.join()
    return made


def test_read_releases_the_gil(tmp_path):
    src = sample_volume((128, 256, 256), "uint16")  # 16 MiB, 64 bricks of 32³
    brickfmt.convert(src, tmp_path / "g.brick", brick=32, codec="zstd:3")
    with brickfmt.open(tmp_path / "g.brick") as f:
        made = progress_during(lambda: f[...])
        # The read is one native call: had it held the GIL, the counter could only have
        # moved at its start and end (a few switch intervals, ~5 ms each).
        for increments, seconds in made:
            assert increments > 1000, made
        assert np.array_equal(f[...], src)


def test_convert_releases_the_gil(tmp_path):
    src = sample_volume((96, 256, 256), "uint16")
    made = progress_during(lambda: brickfmt.convert(src, tmp_path / "c.brick", brick=32, codec="zstd:3"), repeats=1)
    assert made[0][0] > 1000, made
