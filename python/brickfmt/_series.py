"""brickfmt.open_series(): a time series of .brick files — one file per step and the
JSON manifest that lists them (spec/SERIES.md), as the streaming writer and
brick-capture write it."""

import collections
import operator
import os

from . import _brickfmt
from ._arrays import zyx
from ._file import File

Step = collections.namedtuple("Step", "step time path bytes xxh3")
Step.__doc__ = """One step of a series: its index (as the simulation numbered it, not
necessarily contiguous), the simulation time, the resolved path of its .brick file,
and the size and XXH3-64 the manifest recorded for that file."""


class Series:
    """An open series manifest. ``len(s)`` steps; ``s[i]`` opens the i-th listed step
    (negative indices count from the end) and ``s.step(k)`` the step numbered k, each
    as a brickfmt.File; iterating yields every step's File in order. Every step has
    the same ``shape`` (z, y, x), ``dtype``, ``components``, ``spacing`` and ``origin``.
    The manifest is read once, when the series is opened; a step file is opened (and
    its index validated) when it is asked for."""

    def __init__(self, path, threads=None):
        self.path = os.fspath(path)
        self._threads = threads
        d = _brickfmt._read_series(self.path)
        self.version = d["version"]
        self.writer = d["writer"]
        self.pattern = d["pattern"]
        self.settings = d["settings"]
        self.shape = zyx(d["dims"])
        self.dtype = d["dtype"]
        self.components = d["components"]
        self.spacing = zyx(d["spacing"])
        self.origin = zyx(d["origin"])
        self.steps = tuple(Step(*s) for s in d["steps"])
        self._by_index = {s.step: s for s in self.steps}

    @property
    def times(self):
        """The simulation time of every step, in order."""
        return tuple(s.time for s in self.steps)

    def __len__(self):
        return len(self.steps)

    def _open(self, s):
        return File(s.path, self._threads)

    def __getitem__(self, i):
        try:
            i = operator.index(i)
        except TypeError:
            raise TypeError(f"series indices must be integers, not {type(i).__name__} (s.step(k) finds step k)") from None
        if not -len(self.steps) <= i < len(self.steps):
            raise IndexError(f"series index {i} out of range for {len(self.steps)} steps")
        return self._open(self.steps[i])

    def step(self, k):
        """The File of the step numbered k (as in the manifest's `step`); KeyError if the
        series has no such step (it was never written, or its capture failed)."""
        s = self._by_index.get(operator.index(k))
        if s is None:
            raise KeyError(f"{self.path}: no step {k} (steps {self._range_text()})")
        return self._open(s)

    def __iter__(self):
        for s in self.steps:
            yield self._open(s)

    def verify(self):
        """Checks every step's file against the manifest (size and XXH3-64 of its bytes);
        returns a list of (step, problem) for the steps that differ or are missing —
        empty when all match. Use File.verify() to decode a step's bricks."""
        return [(k, p) for k, p in _brickfmt._verify_series(self.path) if p is not None]

    def _range_text(self):
        if not self.steps:
            return "none"
        return f"{self.steps[0].step}..{self.steps[-1].step}, {len(self.steps)} listed"

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        pass

    def __reduce__(self):
        return (Series, (self.path, self._threads))

    def __repr__(self):
        shape = "×".join(map(str, self.shape))
        times = f", t {self.steps[0].time:g}..{self.steps[-1].time:g}" if self.steps else ""
        return (f"<brickfmt.Series {self.path!r}: {len(self.steps)} steps ({self._range_text()}{times}), "
                f"{shape} (z×y×x{'×c' if self.components > 1 else ''}) {self.dtype}, written by {self.writer}>")


def open_series(path, threads=None):
    """Opens a series manifest (spec/SERIES.md): checks its format, version and every
    field. `threads` is passed to each step's File. Raises IoError, CorruptError
    (naming the field) or UnsupportedError (another major version)."""
    return Series(path, threads)
