"""What a level of a file (or of a rebricked view) looks like to numpy and dask.

Axes are numpy's C order: (z, y, x) for one component, (z, y, x, c) for more.
The file stores voxels x fastest, then y, then z, components interleaved, so
voxel (x, y, z) of the file is ``level[z, y, x]`` here, and every per-axis tuple
in this package (shape, spacing, origin, factors, brick_grid, brick_shape,
brick positions) is in (z, y, x) order too.
"""

import collections

import numpy as np

from . import _indexing


def zyx(t):
    """A library (x, y, z) tuple in numpy's (z, y, x) order (and back: the same flip)."""
    return tuple(t[::-1])


class ArrayLevel:
    """One level as an array: numpy slicing, ``np.asarray``, ``to_dask``.

    Subclasses provide ``_reader`` (with ``read_box(level, lo, count, step, threads)``
    in (x, y, z) order), ``index`` (the level number), ``_geometry`` (its dict),
    ``_threads``, ``dtype``, ``components`` and ``brick_shape``.
    """

    @property
    def shape(self):
        s = zyx(self._geometry["dims"])
        return s + (self.components,) if self.components > 1 else s

    @property
    def ndim(self):
        return len(self.shape)

    @property
    def size(self):
        return int(np.prod(self.shape, dtype=np.uint64))

    @property
    def nbytes(self):
        return self.size * self.dtype.itemsize

    @property
    def spacing(self):
        return zyx(self._geometry["spacing"])

    @property
    def origin(self):
        return zyx(self._geometry["origin"])

    @property
    def factors(self):
        return zyx(self._geometry["factors"])

    @property
    def brick_grid(self):
        return zyx(self._geometry["brick_grid"])

    def __len__(self):
        return self.shape[0]

    def _read_box(self, lo, count, step):
        return self._reader.read_box(self.index, zyx(lo), zyx(count), zyx(step), self._threads)

    def __getitem__(self, key):
        return _indexing.read(key, self.shape, self.dtype, self._read_box)

    def __array__(self, dtype=None, copy=None):
        a = self[...]
        return a if dtype is None else a.astype(dtype, copy=False)

    def to_dask(self):
        """This level as a dask array with one chunk per brick (the brick's inner
        size; edge chunks are smaller), read lazily, in parallel, on demand."""
        import dask.array as da

        chunks = self.brick_shape + ((self.components,) if self.components > 1 else ())
        return da.from_array(self, chunks=chunks, name=self._dask_name(), lock=False, fancy=False,
                             meta=np.empty((0,) * self.ndim, dtype=self.dtype))

    def _dask_name(self):
        import dask.base

        return "brickfmt-" + dask.base.tokenize(*self.__dask_tokenize__())

    def brick(self, pos, ghosts=True):
        """Brick `pos` ((z, y, x) in the brick grid) of this level, with its ghost shell or without."""
        return self._reader.read_brick(self.index, zyx(_position(pos, self.brick_grid)), bool(ghosts))


class Pyramid:
    """What a file and a rebricked view share: a tuple `levels` of ArrayLevels,
    level 0 standing for the whole (shape, slicing, np.asarray)."""

    @property
    def shape(self):
        return self.levels[0].shape

    @property
    def ndim(self):
        return self.levels[0].ndim

    def level(self, k):
        return self.levels[k]

    def __getitem__(self, key):
        return self.levels[0][key]

    def __array__(self, dtype=None, copy=None):
        return self.levels[0].__array__(dtype)

    def __len__(self):
        return self.shape[0]

    def brick(self, k, pos, ghosts=True):
        """Brick `pos` ((z, y, x) in level k's brick grid) with its ghost shell, or only its inner box."""
        return self.levels[k].brick(pos, ghosts)


def _position(pos, grid):
    pos = tuple(int(p) for p in pos)
    if len(pos) != 3:
        raise IndexError(f"a brick position is (z, y, x), got {pos!r}")
    out = []
    for p, n, name in zip(pos, grid, "zyx"):
        if not -n <= p < n:
            raise IndexError(f"brick index {p} is out of bounds along {name} for a grid of {n}")
        out.append(p + n if p < 0 else p)
    return tuple(out)


Progressive = collections.namedtuple("Progressive", "level box data")
Progressive.__doc__ = """One step of read_progressive: the level, the box read from it (slices in
that level's voxels, (z, y, x)) and its voxels at that level's own resolution."""


def progressive(levels, key, level_from, level_to):
    """The box `key` (a level-0 index without steps) at each level from
    `level_from` down to `level_to`, coarsest first, each at its own resolution."""
    n = len(levels)
    level_from = n - 1 if level_from is None else level_from
    level_to = 0 if level_to is None else level_to
    level_from = level_from + n if level_from < 0 else level_from
    level_to = level_to + n if level_to < 0 else level_to
    if not (0 <= level_to <= level_from < n):
        raise IndexError(f"levels {level_from}..{level_to} are not a coarse-to-fine range of the {n} levels")
    base = levels[0]
    sel = _indexing.select(key, base.shape)
    if any(s != 1 for s in sel.step) or any(sel.flip):
        raise ValueError("read_progressive reads boxes: slices without steps")
    for k in range(level_from, level_to - 1, -1):
        lv = levels[k]
        f = lv.factors
        lo = tuple(a // b for a, b in zip(sel.lo, f))
        hi = tuple(min(-(-(a + c) // b), n_) if c else a // b for a, c, b, n_ in zip(sel.lo, sel.count, f, lv.shape))
        box = tuple(slice(a, b) for a, b in zip(lo, hi))
        count = tuple(b - a for a, b in zip(lo, hi))
        if 0 in count:
            data = np.empty(count + lv.shape[3:], dtype=lv.dtype)
        else:
            data = lv._read_box(lo, count, (1, 1, 1))
        yield Progressive(k, box, data[sel.post])
