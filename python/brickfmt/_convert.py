"""brickfmt.convert(): a path (any input brick-convert reads), a numpy array or
an array-like object (zarr, h5py, dask, ...) to one .brick file, in one pass
with bounded memory."""

import dataclasses
import os
import warnings

import numpy as np

from . import _brickfmt
from . import _sizes
from ._arrays import zyx


@dataclasses.dataclass(frozen=True)
class ConvertReport:
    """What convert() wrote: sizes in bytes, `ratio` = level-0 bytes / file bytes."""
    output: str
    input_bytes: int
    file_bytes: int
    payload_bytes: int
    levels: int
    bricks: int
    constant_bricks: int
    seconds: float
    memory_budget: int
    working_bytes: int
    staged_in_memory: int
    spilled_bytes: int
    format: str = None
    warnings: tuple = ()
    withheld_metadata: int = 0

    @property
    def ratio(self):
        return self.input_bytes / self.file_bytes if self.file_bytes else 0.0

    def __str__(self):
        return (f"wrote {self.output}: {self.file_bytes} bytes (ratio {self.ratio:.2f}), {self.levels} levels, "
                f"{self.bricks} bricks ({self.constant_bricks} constant), {self.seconds:.2f} s")


def _vec3(value, name, kind=int):
    if isinstance(value, (int, float, np.integer, np.floating)):
        return (kind(value),) * 3
    t = tuple(kind(v) for v in value)
    if len(t) != 3:
        raise ValueError(f"{name} is one number or three (z, y, x), got {value!r}")
    return t


def _sub_brick_stats(spec, brick, ghost, lossy):
    """brick-convert's --sub-brick-stats rule: "auto" stores 32³ tables when the
    bricks are larger (not for lossy files); "none"; or a list of sizes / (size, ghost)."""
    if spec is None or spec == "none":
        return []
    if spec == "auto":
        if lossy or all(b <= 32 for b in brick):
            return []
        return [(zyx(tuple(min(32, b) for b in brick)), ghost)]
    out = []
    for item in spec:
        size, g = (item, ghost) if isinstance(item, int) else item
        out.append((zyx(_vec3(size, "a sub-brick size")), int(g)))
    return out


def _options(brick, ghost, codec, shuffle, quantize, layout, seed, filter, memory, threads, fsync,
             sub_brick_stats, settings_name):
    """convert()'s keywords, normalised for the native layer (library (x, y, z) order, bytes)."""
    brick = _vec3(brick, "brick")
    lossy = str(codec).startswith("zfp") or bool(quantize)
    settings = (f"brick={','.join(map(str, zyx(brick)))} ghost={ghost} codec={codec} shuffle={shuffle} "
                f"layout={layout} filter={filter}" + (f" quantize={quantize}" if quantize else ""))
    return {
        "brick": zyx(brick), "ghost": int(ghost), "codec": str(codec), "shuffle": str(shuffle),
        "quantize": int(quantize or 0), "layout": str(layout), "seed": int(seed), "filter": str(filter),
        "memory": 0 if memory is None else _sizes.parse_size(memory), "threads": int(threads or 0),
        "fsync": bool(fsync),
        "metadata": [("converter", f"{settings_name} {_brickfmt.library_version}"), ("converter_settings", settings)],
        "sub_brick_stats": _sub_brick_stats(sub_brick_stats, brick, int(ghost), lossy),
    }


def _volume(shape, dtype, spacing, origin, metadata, source_name):
    shape = tuple(int(n) for n in shape)
    if len(shape) not in (3, 4):
        raise _brickfmt.InvalidArgumentError(
            f"a volume is 3-D (z, y, x) or 4-D (z, y, x, components); this source has shape {shape}")
    components = shape[3] if len(shape) == 4 else 1
    if not 1 <= components <= 4:
        raise _brickfmt.InvalidArgumentError(f"1 to 4 components (the last axis), got {components}")
    dtype = np.dtype(dtype)
    if dtype.kind not in "uif" or dtype.itemsize not in (1, 2, 4, 8) or (dtype.kind == "f" and dtype.itemsize < 4):
        raise _brickfmt.UnsupportedError(
            f"dtype {dtype} is not a voxel type of the format (uint8..uint64, int8..int64, float32, float64)")
    meta = [("source", source_name)] + [(str(k), str(v)) for k, v in (metadata or {}).items()]
    return {"dims": zyx(shape[:3]), "dtype": dtype, "components": components,
            "spacing": zyx(_vec3(1.0 if spacing is None else spacing, "spacing", float)),
            "origin": zyx(_vec3(0.0 if origin is None else origin, "origin", float)), "metadata": meta}


def _block_slices(source, plane_bytes, budget):
    """Slices to ask an array-like for at once: its chunks' z extent when it has
    chunks (so each chunk is decoded once), else about 8 MiB, at most budget/8."""
    chunks = getattr(source, "chunks", None)
    z = None
    if isinstance(chunks, tuple) and chunks:
        z = chunks[0]
        if isinstance(z, tuple):  # dask: the sizes of the chunks along z
            z = max(z) if z else None
    if not isinstance(z, (int, np.integer)) or z < 1:
        z = max(1, (8 << 20) // max(plane_bytes, 1))
    return int(max(1, min(z, (budget // 8) // max(plane_bytes, 1))))


def _is_shared_mapping(a):
    # np.memmap views that share the mapping keep its mode; copies and results of
    # arithmetic have mode None. 'c' (copy-on-write) pages may hold private changes.
    return isinstance(a, np.memmap) and getattr(a, "mode", None) in ("r", "r+", "w+")


def convert(source, output, *, brick=64, ghost=1, codec="lz4", shuffle="auto", quantize=None, layout="hilbert",
            seed=0, filter="mean", memory=None, threads=None, spacing=None, origin=None, metadata=None,
            sub_brick_stats="auto", progress=None, fsync=False,
            format=None, dims=None, dtype=None, components=None, byte_order=None, offset=None, variable=None,
            dataset=None, time=None, series=None, rescale=False, more_inputs=(), keep_phi=False):
    """Converts `source` into the .brick file `output` (written to a temporary
    name beside it and renamed into place when complete: an error or Ctrl-C
    leaves no file) and returns a ConvertReport.

    `source` is
      - a path: anything brick-convert reads (format detected, or `format=`);
        raw input needs `dims` (z, y, x) and `dtype`, and may take `components`,
        `byte_order` ('little'/'big'), `offset` (header bytes); `variable`, `time`
        (netCDF), `dataset` (HDF5), `series` (DICOM), `rescale`, `more_inputs`
        (more files of an image stack or DICOM collection), `spacing` overrides the
        header's; what may identify a patient is withheld unless `keep_phi`;
      - a numpy array (np.memmap included) of shape (z, y, x) or (z, y, x, c),
        c = 1..4, of any dtype the format has and any strides and byte order:
        read in place, one slice at a time, never copied whole;
      - any object with `shape`, `dtype` and `__getitem__` (a zarr array, an h5py
        dataset, a dask array): read in blocks of whole slices (its chunks' z extent).

    Settings are brick-convert's: `brick` (one size or (z, y, x)), `ghost` (0..4),
    `codec` ("none", "lz4", "lz4hc:L", "zstd:L", "bzip2:L", "zfp:accuracy=E"),
    `shuffle` ("auto", "on", "off"), `quantize` (8 or 16, float data), `layout`
    ("scanline", "morton", "hilbert", "random" with `seed`), `filter` ("mean",
    "median", "min", "max", "mode", "nearest"), `memory` (bytes or "512MiB": the
    conversion's peak resident memory stays within it; default min(2 GiB, RAM/4)),
    `threads` (default: all cores), `spacing` and `origin` ((z, y, x) or one
    number), `metadata` (a dict of text), `sub_brick_stats` ("auto", "none", or
    sizes), `fsync`.

    `progress(p)` is called with a dict (slices_done, slices_total,
    input_bytes_done, input_bytes_total, stored_bytes, assembling) at most ten
    times a second and at the end; returning False cancels (CancelledError).
    Ctrl-C raises KeyboardInterrupt and leaves no file.
    """
    output = os.fspath(output)
    budget_default = memory is None
    if isinstance(source, (str, bytes, os.PathLike)):
        opts = _options(brick, ghost, codec, shuffle, quantize, layout, seed, filter, memory, threads, fsync,
                        sub_brick_stats, "brickfmt-python")
        if byte_order not in (None, "little", "big"):
            raise ValueError(f"byte_order is 'little' or 'big', got {byte_order!r}")
        imp = {"dims": None if dims is None else zyx(_vec3(dims, "dims")),
               "dtype": None if dtype is None else np.dtype(dtype), "components": components,
               "big_endian": None if byte_order is None else byte_order == "big", "offset": offset,
               "spacing": None if spacing is None else zyx(_vec3(spacing, "spacing", float)),
               "threads": int(threads or 0), "variable": variable, "dataset": dataset, "time": time,
               "rescale": bool(rescale), "more_inputs": [os.fspath(p) for p in more_inputs],
               "series": "" if series is None else str(series)}
        from . import _importers  # HDF5, netCDF, OpenImageIO, GDCM: loaded only for paths

        r = _importers._convert_path(os.fsdecode(source), output, format or "", imp, opts, bool(keep_phi), progress)
        for w in r["warnings"]:
            warnings.warn(f"{os.fsdecode(source)}: {w}", stacklevel=2)
        r["warnings"] = tuple(r["warnings"])
        return ConvertReport(output=output, **r)

    path_only = dict(format=format, dims=dims, dtype=dtype, components=components, byte_order=byte_order,
                     offset=offset, variable=variable, dataset=dataset, time=time, series=series)
    given = [k for k, v in path_only.items() if v is not None] + (["rescale"] if rescale else []) + \
        (["more_inputs"] if more_inputs else []) + (["keep_phi"] if keep_phi else [])
    if given:
        raise TypeError(f"convert(): {', '.join(given)} only apply when the source is a path")
    if not all(hasattr(source, a) for a in ("shape", "dtype", "__getitem__")):
        raise TypeError("convert() reads a path, a numpy array, or an object with shape, dtype and __getitem__ "
                        f"(zarr, h5py, dask); got {type(source).__name__}")
    opts = _options(brick, ghost, codec, shuffle, quantize, layout, seed, filter, memory, threads, fsync,
                    sub_brick_stats, "brickfmt-python")
    kind = type(source)
    desc = _volume(source.shape, source.dtype, spacing, origin, metadata, f"{kind.__module__}.{kind.__qualname__}")
    if isinstance(source, np.ndarray):
        r = _brickfmt._convert_array(source, output, desc, opts, _is_shared_mapping(source), progress)
    else:
        budget = _brickfmt._default_memory_budget() if budget_default else opts["memory"]
        plane = int(np.prod(source.shape[1:], dtype=np.uint64)) * np.dtype(source.dtype).itemsize
        block = _block_slices(source, plane, budget)
        # The block, and a converted copy of it when the source's dtype or order differs.
        reserve = 2 * block * plane
        r = _brickfmt._convert_object(source, output, desc, opts, block, reserve, progress)
    return ConvertReport(output=output, **r)
