"""brickfmt: multiresolution bricked volume files (.brick) from Python.

    import brickfmt
    f = brickfmt.open("ct.brick")          # f.shape (z, y, x), f.dtype, f.levels, f.spacing, ...
    roi = f.level(1)[100:164, 0:256, ::2]   # a numpy array, decoded in parallel without the GIL
    brickfmt.convert(array, "out.brick", codec="zstd:1")   # a numpy array, zarr/h5py object or a path
    s = brickfmt.open_series("heat.series.json")   # a time series: s[i], s.step(k), s.times

Arrays are numpy's C order, axes (z, y, x) or (z, y, x, c): the file's voxel
(x, y, z) is ``level[z, y, x]``; every per-axis tuple here is (z, y, x).
Errors are brickfmt.Error subclasses, one per library error code.
"""

from ._brickfmt import (CancelledError, CorruptError, Error, InternalError, InvalidArgumentError, IoError,
                        OutOfMemoryError, UnsupportedError, format_version, library_version)
from ._arrays import Progressive
from ._convert import ConvertReport, convert
from ._file import File, Histogram, Level, LossyInfo, VerifyResult, open
from ._rebrick import RebrickedView, Record
from ._series import Series, Step, open_series
from ._sizes import parse_size

__version__ = library_version

__all__ = [
    "CancelledError", "ConvertReport", "CorruptError", "Error", "File", "Histogram", "InternalError",
    "InvalidArgumentError", "IoError", "Level", "LossyInfo", "OutOfMemoryError", "Progressive", "RebrickedView",
    "Record", "Series", "Step", "UnsupportedError", "VerifyResult", "convert", "format_version", "library_version",
    "open", "open_series", "parse_size",
]
