"""brickfmt.open(): a .brick file as numpy-sliceable levels."""

import collections
import os

import numpy as np

from . import _arrays
from . import _brickfmt
from ._arrays import zyx

LossyInfo = collections.namedtuple(
    "LossyInfo", "method bits nominal_bound max_abs_error lossy_bricks level_max_abs_error")
LossyInfo.__doc__ = """How a lossy file was coded: `max_abs_error` is the largest |decoded − lossless|
of any voxel in the file (measured at conversion: a true bound); per level in `level_max_abs_error`."""

Histogram = collections.namedtuple("Histogram", "counts lo hi nan_count first_bin")
Histogram.__doc__ = """A level's histogram of one component: counts[i] voxels (ghosts excluded) have
values in [lo[i], hi[i]] (exact values for 8- and 16-bit types); NaNs are counted apart."""

VerifyResult = collections.namedtuple("VerifyResult", "ok bricks checked_bytes problems")

_CODECS = dict(enumerate(_brickfmt._codec_names))


def _text(b):
    return b.decode("utf-8", "replace")


def _mib(n):
    return f"{n / 2**20:.1f} MiB" if n < 2**30 else f"{n / 2**30:.2f} GiB"


class Level(_arrays.ArrayLevel):
    """Level `index` of a file: ``shape``, ``dtype``, ``spacing``, ``origin``,
    ``factors`` (level-0 voxels per voxel of this level), ``brick_grid``,
    ``brick_shape``; slice it like a numpy array, or ``np.asarray`` / ``to_dask`` it."""

    def __init__(self, file, index):
        self.file = file
        self.index = index
        self._geometry = file._description["levels"][index]

    @property
    def _reader(self):
        return self.file._open_reader()

    @property
    def _threads(self):
        return self.file._threads

    @property
    def dtype(self):
        return self.file.dtype

    @property
    def components(self):
        return self.file.components

    @property
    def brick_shape(self):
        return self.file.brick_shape

    def bricks(self):
        return self.file.bricks(self.index)

    def __dask_tokenize__(self):
        return (self.file._identity(), self.index)

    def __reduce__(self):
        return (_level_of, (self.file, self.index))

    def __repr__(self):
        shape = "×".join(map(str, self.shape))
        return (f"<brickfmt level {self.index} of {os.path.basename(self.file.path)!r}: {shape} {self.dtype}, "
                f"factors {self.factors}, {self.brick_grid[0] * self.brick_grid[1] * self.brick_grid[2]} bricks>")


def _level_of(file, index):
    return file.level(index)


class File(_arrays.Pyramid):
    """An open .brick file. ``f[...]`` slices level 0; ``f.level(k)[...]`` (or
    ``f.levels[k]``) any level. Use as a context manager, or call ``close()``."""

    def __init__(self, path, threads=None):
        self.path = os.fspath(path)
        self._threads = 0 if threads is None else int(threads)
        self._reader = _brickfmt._Reader.open(self.path)
        self._description = d = self._reader.description()
        self.levels = tuple(Level(self, k) for k in range(len(d["levels"])))

    # ---- the description -------------------------------------------------------
    def _open_reader(self):
        if self._reader is None:
            raise ValueError(f"I/O operation on a closed brickfmt file ({self.path})")
        return self._reader

    @property
    def dtype(self):
        return self._description["dtype"]

    @property
    def components(self):
        return self._description["components"]

    @property
    def spacing(self):
        return zyx(self._description["spacing"])

    @property
    def origin(self):
        return zyx(self._description["origin"])

    @property
    def metadata(self):
        return {_text(k): _text(v) for k, v in self._description["metadata"]}

    @property
    def lossy(self):
        lossy = self._description["lossy"]
        return None if lossy is None else LossyInfo(**lossy)

    @property
    def brick_shape(self):
        """The inner size of the stored bricks, (z, y, x); edge bricks are smaller."""
        return zyx(self._description["brick_inner"])

    @property
    def ghost(self):
        return self._description["ghost"]

    @property
    def codec(self):
        return self._description["codec"]

    @property
    def layout(self):
        return self._description["layout"]

    @property
    def filter(self):
        return self._description["filter"]

    @property
    def version(self):
        return self._description["version"]

    @property
    def file_bytes(self):
        return self._description["file_bytes"]

    @property
    def sub_brick_stats(self):
        """The small-brick shapes whose min/max the file stores: ((z, y, x), ghost) each."""
        return tuple((zyx(inner), g) for inner, g in self._description["sub_brick_stats"])

    # ---- voxels (slicing, np.asarray, brick(): _arrays.Pyramid) ---------------
    def bricks(self, k):
        """Level k's brick records as a numpy structured array in scanline order of
        the brick grid (x fastest): z, y, x (the position), offset, stored_bytes,
        codec, codec_level, filters, constant, min, max (per component, in the
        voxel's own type, over the stored box with ghosts; NaNs ignored), checksum (XXH3-64)."""
        lv = self.levels[k]
        cols = self._open_reader().brick_columns(lv.index)
        c = self.components
        vox = (self.dtype, (c,)) if c > 1 else (self.dtype,)
        dt = np.dtype([("z", "u8"), ("y", "u8"), ("x", "u8"), ("offset", "u8"), ("stored_bytes", "u8"),
                       ("codec", "U8"), ("codec_level", "i1"), ("filters", "u1"), ("constant", "?"),
                       ("min",) + vox, ("max",) + vox, ("checksum", "u8")])
        gz, gy, gx = lv.brick_grid
        out = np.zeros(gz * gy * gx, dtype=dt)
        z, y, x = np.indices((gz, gy, gx)).reshape(3, -1)
        out["z"], out["y"], out["x"] = z, y, x
        for name in ("offset", "stored_bytes", "codec_level", "filters", "checksum"):
            out[name] = cols[name]
        out["codec"] = [_CODECS[i] for i in cols["codec"]]
        out["constant"] = (cols["flags"] & 1) != 0
        out["min"] = cols["min"] if c > 1 else cols["min"][:, 0]
        out["max"] = cols["max"] if c > 1 else cols["max"][:, 0]
        return out

    def histogram(self, k, component=0):
        """Level k's histogram of one component (see Histogram)."""
        h = self._open_reader().histogram(self.levels[k].index, component)
        return Histogram(h["counts"], h["lo"], h["hi"], h["nan_count"], h["first_bin"])

    def verify(self, threads=None):
        """Decodes every brick of every level and checks every checksum; the index was
        checked when the file was opened. Returns VerifyResult(ok, bricks, checked_bytes, problems)."""
        v = self._open_reader().verify(0 if threads is None else int(threads))
        return VerifyResult(not v["problems"], v["bricks"], v["checked_bytes"], list(v["problems"]))

    def read_progressive(self, box=Ellipsis, level_from=None, level_to=None):
        """Yields Progressive(level, box, data) for the level-0 box `box` (an index
        like ``np.s_[z0:z1, y0:y1, x0:x1]``, without steps) at each level from
        `level_from` (default: the coarsest) down to `level_to` (default: 0), coarsest
        first. Each `data` has its own level's resolution: the level's voxels that
        cover the box (the coarse box is the footprint, rounded outwards), not upsampled."""
        self._open_reader()
        return _arrays.progressive(self.levels, box, level_from, level_to)

    # ---- life ------------------------------------------------------------------
    def close(self):
        self._reader = None

    @property
    def closed(self):
        return self._reader is None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def __reduce__(self):
        return (File, (self.path, self._threads or None))

    def _identity(self):
        st = os.stat(self.path)
        return (os.path.abspath(self.path), st.st_size, st.st_mtime_ns)

    def __repr__(self):
        shape = "×".join(map(str, self.shape))
        state = "closed " if self.closed else ""
        lossy = self.lossy
        codec = self.codec + (f", lossy ≤ {lossy.max_abs_error:g}" if lossy else "")
        raw = self.levels[0].nbytes
        return (f"<{state}brickfmt.File {self.path!r}: {shape} (z×y×x{'×c' if self.components > 1 else ''}) "
                f"{self.dtype}, {len(self.levels)} levels, bricks {'×'.join(map(str, self.brick_shape))} "
                f"ghost {self.ghost}, {codec}, {_mib(self.file_bytes)} "
                f"(ratio {raw / self.file_bytes:.2f} to level 0)>")


def open(path, threads=None):  # noqa: A001 - the package's entry point, like h5py.File / zarr.open
    """Opens a .brick file: validates the superblock, the index and every bound.
    `threads`: how many threads a read may decode bricks on (default: all cores).
    Raises IoError, CorruptError (naming the byte offset) or UnsupportedError; a
    series manifest (spec/SERIES.md) raises InvalidArgumentError naming open_series."""
    if _brickfmt._is_series_manifest(os.fspath(path)):
        raise _brickfmt.InvalidArgumentError(
            f"'{os.fspath(path)}' is a series manifest, not a .brick file: brickfmt.open_series() opens it")
    return File(path, threads)
