"""brickfmt.RebrickedView: a file's levels served as smaller bricks (the runtime rebricker)."""

import collections

from . import _arrays
from . import _brickfmt
from . import _sizes
from ._arrays import zyx

Record = collections.namedtuple("Record", "min max exact")
Record.__doc__ = """A small brick's per-component min and max (over its stored box, ghosts
included; NaNs ignored); `exact`: what a native conversion at that size records (else a
conservative bound from the stored bricks)."""


class ViewLevel(_arrays.ArrayLevel):
    """Level `index` of a rebricked view: sliced exactly like the file's level (the
    voxels are the same), read through the view's small bricks and its cache."""

    def __init__(self, view, index):
        self.view = view
        self.index = index
        self._geometry = view._view.level(index)
        self._reader = view._view

    @property
    def _threads(self):
        return self.view.file._threads

    @property
    def dtype(self):
        return self.view.file.dtype

    @property
    def components(self):
        return self.view.file.components

    @property
    def brick_shape(self):
        return self.view.brick_shape

    def __dask_tokenize__(self):
        return (self.view.file._identity(), self.view.brick_shape, self.view.ghost, self.index)

    def __repr__(self):
        return f"<brickfmt rebricked level {self.index}: {'×'.join(map(str, self.shape))} {self.dtype}>"


class RebrickedView(_arrays.Pyramid):
    """`file`'s levels as if converted with `inner`-sized bricks ((z, y, x) or one
    size, each at most the stored size) and `ghost` voxels, generated on request
    from a cache of decoded stored bricks (`cache_bytes`, e.g. "256MiB";
    `policy` "frame-aware" or "lru"). Equal, voxel for voxel and brick for
    brick, to a native conversion at that size."""

    def __init__(self, file, inner=(32, 32, 32), ghost=1, cache_bytes="256MiB", policy="frame-aware"):
        self.file = file
        inner = (inner,) * 3 if isinstance(inner, int) else tuple(int(i) for i in inner)
        self._view = _brickfmt._RebrickedView(file._open_reader(), zyx(inner), int(ghost),
                                              _sizes.parse_size(cache_bytes), policy)
        self.brick_shape = inner
        self.ghost = int(ghost)
        self.levels = tuple(ViewLevel(self, k) for k in range(len(file.levels)))

    @property
    def dtype(self):
        return self.file.dtype

    def record(self, k, pos):
        """Small brick `pos`'s min/max without decoding anything (see Record)."""
        lv = self.levels[k]
        return Record(*self._view.record(lv.index, zyx(_arrays._position(pos, lv.brick_grid))))

    def exact_record(self, k, pos):
        """Small brick `pos`'s exact min/max, by generating it."""
        lv = self.levels[k]
        return Record(*self._view.exact_record(lv.index, zyx(_arrays._position(pos, lv.brick_grid))))

    def counters(self):
        """The cache's hits, misses, bytes read and decoded, evictions, resident bytes and bricks."""
        return self._view.counters()

    def end_frame(self):
        """A frame boundary for the frame-aware cache policy."""
        self._view.end_frame()

    def __repr__(self):
        return (f"<brickfmt.RebrickedView of {self.file.path!r}: bricks {'×'.join(map(str, self.brick_shape))} "
                f"ghost {self.ghost} from stored {'×'.join(map(str, self.file.brick_shape))}>")
