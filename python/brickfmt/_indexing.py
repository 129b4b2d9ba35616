"""numpy basic indexing over a box reader.

A key (integers, slices with any step, ``...``, ``None``) is turned into one
strided box per spatial axis, read in one call, and the result is shaped with
a second, cheap numpy index: integers drop their axis, negative steps flip it,
``None`` inserts one, and the component axis (the fourth, when there is one)
is indexed by numpy itself. Errors are numpy's: IndexError for an index out of
range, too many indices or an index type that is not supported, TypeError for
slice bounds that are not integers, ValueError for a slice step of zero.

Advanced (integer-array and boolean) indexing is not supported: it raises
IndexError; read the box and index the numpy array instead.
"""

import operator

import numpy as np

_VALID = ("only integers, slices (`:`), ellipsis (`...`) and numpy.newaxis (`None`) are valid indices "
          "for a brickfmt level; integer or boolean arrays are not (read a box, then index the numpy array)")


def _is_integer(k):
    if isinstance(k, (bool, np.bool_)):
        return False
    try:
        operator.index(k)
    except TypeError:
        return False
    return True


def _expand(key, ndim):
    """The key as a list of ndim axis entries plus None entries, in order."""
    if not isinstance(key, tuple):
        key = (key,)
    ellipses = sum(1 for k in key if k is Ellipsis)
    if ellipses > 1:
        raise IndexError("an index can only have a single ellipsis ('...')")
    for k in key:
        if k is None or k is Ellipsis or isinstance(k, slice) or _is_integer(k):
            continue
        raise IndexError(_VALID)
    used = sum(1 for k in key if k is not None and k is not Ellipsis)
    if used > ndim:
        raise IndexError(f"too many indices for array: array is {ndim}-dimensional, but {used} were indexed")
    out = []
    for k in key:
        if k is Ellipsis:
            out.extend([slice(None)] * (ndim - used))
        else:
            out.append(k)
    if not ellipses:
        out.extend([slice(None)] * (ndim - used))
    return out


class Selection:
    """What a key selects: per spatial axis (z, y, x) the first voxel, count and
    positive step to read, and the numpy index that shapes what was read."""

    __slots__ = ("lo", "count", "step", "flip", "post")

    def __init__(self, lo, count, step, flip, post):
        self.lo, self.count, self.step, self.flip, self.post = lo, count, step, flip, post

    @property
    def empty(self):
        return 0 in self.count


def select(key, shape):
    """The Selection of `key` over an array of `shape` ((z, y, x) or (z, y, x, c))."""
    ndim = len(shape)
    lo, count, step, flip, post = [], [], [], [], []
    axis = 0
    for k in _expand(key, ndim):
        if k is None:
            post.append(None)
            continue
        n = shape[axis]
        if axis >= 3:  # the component axis: numpy indexes what was read
            if _is_integer(k):
                i = operator.index(k)
                if not -n <= i < n:
                    raise IndexError(f"index {i} is out of bounds for axis {axis} with size {n}")
            post.append(k)
            axis += 1
            continue
        if isinstance(k, slice):
            start, stop, st = k.indices(n)  # TypeError / ValueError exactly as numpy's
            c = len(range(start, stop, st))
            if st > 0:
                lo.append(start if c else 0)
                step.append(st)
                flip.append(False)
                post.append(slice(None))
            else:
                lo.append(start + (c - 1) * st if c else 0)
                step.append(-st)
                flip.append(True)
                post.append(slice(None, None, -1))
            count.append(c)
        else:
            i = operator.index(k)
            if not -n <= i < n:
                raise IndexError(f"index {i} is out of bounds for axis {axis} with size {n}")
            lo.append(i + n if i < 0 else i)
            count.append(1)
            step.append(1)
            flip.append(False)
            post.append(0)
        axis += 1
    return Selection(tuple(lo), tuple(count), tuple(step), tuple(flip), tuple(post))


def read(key, shape, dtype, read_box):
    """numpy's `array[key]` for an array of `shape` and `dtype` whose boxes
    `read_box(lo, count, step)` (each (z, y, x)) reads as a C-order array."""
    sel = select(key, shape)
    if sel.empty:
        data = np.empty(sel.count + tuple(shape[3:]), dtype=dtype)
    else:
        data = read_box(sel.lo, sel.count, sel.step)
    return data[sel.post]
