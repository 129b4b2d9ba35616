"""brickfmt.convert(): numpy arrays of every dtype (any strides, byte order,
components) round-trip exactly; array-likes (zarr, h5py, dask, a memmap, a
plain object) and paths (through brick-convert's importers) give the same file
contents as the array; progress, cancellation and errors."""

import os
import subprocess

import numpy as np
import pytest

import brickfmt
from conftest import DTYPES, sample_volume, tool


def levels_of(path):
    with brickfmt.open(path) as f:
        return [np.asarray(lv) for lv in f.levels]


def same_bits(a, b):
    a, b = np.asarray(a), np.asarray(b)
    if a.dtype.kind == "f":
        a, b = a.view(f"u{a.dtype.itemsize}"), b.view(f"u{b.dtype.itemsize}")
    return a.shape == b.shape and np.array_equal(a, b)


@pytest.mark.parametrize("dtype", DTYPES)
def test_every_dtype_round_trips_exactly(dtype, tmp_path):
    src = sample_volume((13, 21, 18), dtype, seed=3)
    if np.dtype(dtype).kind == "i":
        src.flat[:4] = [np.iinfo(dtype).min, np.iinfo(dtype).max, -1, 0]
    r = brickfmt.convert(src, tmp_path / "a.brick", brick=8, ghost=1, codec="zstd:1")
    assert isinstance(r, brickfmt.ConvertReport)
    assert r.input_bytes == src.nbytes and r.file_bytes == os.path.getsize(tmp_path / "a.brick")
    assert r.ratio == pytest.approx(src.nbytes / r.file_bytes) and r.seconds > 0 and r.levels >= 2
    with brickfmt.open(tmp_path / "a.brick") as f:
        assert f.dtype == src.dtype
        assert same_bits(f[...], src)


def test_strided_swapped_and_component_arrays(tmp_path):
    base = sample_volume((24, 20, 30, 3), "uint16", seed=5)
    want = levels_of(_conv(base, tmp_path / "c.brick"))
    # Fortran order, a transposed view, steps, a negative stride: the same voxels, the same file.
    cases = {
        "fortran": np.asfortranarray(base),
        "swapped": base.astype(">u2"),
        "steps": np.repeat(base, 2, axis=2)[:, :, ::2],
        "transposed": np.ascontiguousarray(base.transpose(2, 1, 0, 3)).transpose(2, 1, 0, 3),
        "flipped": np.ascontiguousarray(base[::-1])[::-1],
        "component_view": np.ascontiguousarray(np.moveaxis(base, 3, 0)).transpose(1, 2, 3, 0),
    }
    for name, arr in cases.items():
        assert np.array_equal(arr, base)
        got = levels_of(_conv(arr, tmp_path / f"{name}.brick"))
        assert all(same_bits(a, b) for a, b in zip(got, want)), name
    one = levels_of(_conv(base[..., :1], tmp_path / "c1.brick"))  # (z, y, x, 1): one component
    assert one[0].shape == (24, 20, 30)


def _conv(src, path, **kw):
    kw.setdefault("brick", 8)
    brickfmt.convert(src, path, **kw)
    return path


class ArrayLike:
    """The minimum convert() needs: shape, dtype, __getitem__ (records what it was asked)."""

    def __init__(self, a):
        self.a = a
        self.shape = a.shape
        self.dtype = a.dtype
        self.asked = []

    def __getitem__(self, key):
        self.asked.append(key)
        return self.a[key].copy()


def test_array_likes(tmp_path):
    import dask.array as da
    import h5py
    import zarr

    src = sample_volume((40, 33, 27), "int16", seed=9)
    want = levels_of(_conv(src, tmp_path / "np.brick"))
    z = zarr.open(str(tmp_path / "a.zarr"), mode="w", shape=src.shape, chunks=(16, 16, 16), dtype=src.dtype)
    z[...] = src
    with h5py.File(tmp_path / "a.h5", "w") as h:
        h.create_dataset("v", data=src, chunks=(8, 33, 27))
    mm = np.lib.format.open_memmap(tmp_path / "a.npy", mode="w+", dtype=src.dtype, shape=src.shape)
    mm[...] = src
    mm.flush()
    like = ArrayLike(src)
    with h5py.File(tmp_path / "a.h5", "r") as h:
        sources = {"zarr": z, "h5py": h["v"], "dask": da.from_array(src, chunks=(10, 33, 27)),
                   "memmap": np.load(tmp_path / "a.npy", mmap_mode="r"), "object": like}
        for name, s in sources.items():
            got = levels_of(_conv(s, tmp_path / f"{name}.brick"))
            assert all(same_bits(a, b) for a, b in zip(got, want)), name
    # Whole slices, in z order, a block at a time (about 8 MiB when there are no chunks).
    assert [k.start for k in like.asked] == [0] and like.asked[0].stop == 40
    with brickfmt.open(tmp_path / "zarr.brick") as f:
        assert f.metadata["source"] == "zarr.core.Array"


def test_path_sources_through_the_importers(tmp_path):
    src = sample_volume((12, 10, 14), "uint16", seed=2)
    raw = tmp_path / "v.raw"
    src.astype(">u2").tofile(raw)
    r = brickfmt.convert(raw, tmp_path / "raw.brick", dims=(12, 10, 14), dtype=">u2", spacing=(2, 1, 1), brick=8)
    assert r.format == "raw"
    with brickfmt.open(tmp_path / "raw.brick") as f:
        assert np.array_equal(f[...], src) and f.spacing == (2.0, 1.0, 1.0)
    # The same file as brick-convert writes (settings in the metadata aside).
    subprocess.run([tool("convert"), str(raw), "--dims", "14,10,12", "--type", "u16", "--endian", "big",
                    "--spacing", "1,1,2", "--brick", "8", "-q", "-o", str(tmp_path / "cli.brick")], check=True)
    assert all(same_bits(a, b) for a, b in zip(levels_of(tmp_path / "raw.brick"), levels_of(tmp_path / "cli.brick")))
    # A synthetic volume, by name (brick-convert's `synth:` importer).
    r = brickfmt.convert("synth:sphere:20x18x16:u8", tmp_path / "s.brick", brick=8)
    assert r.format == "synthetic"
    with brickfmt.open(tmp_path / "s.brick") as f:
        assert f.shape == (16, 18, 20)
    with pytest.raises(brickfmt.IoError):
        brickfmt.convert(tmp_path / "missing.nrrd", tmp_path / "m.brick")
    with pytest.raises(brickfmt.UnsupportedError, match="format not recognised"):
        brickfmt.convert(raw, tmp_path / "m.brick")  # headerless without dims
    with pytest.raises(TypeError):
        brickfmt.convert(src, tmp_path / "m.brick", dims=(1, 2, 3))  # path-only option
    assert not (tmp_path / "m.brick").exists()


def test_progress_and_cancel(tmp_path):
    src = sample_volume((64, 64, 64), "uint16")
    seen = []
    r = brickfmt.convert(src, tmp_path / "p.brick", brick=16, progress=lambda p: seen.append(dict(p)))
    assert seen and seen[-1]["assembling"] and seen[-1]["slices_done"] == 64
    assert any(p["slices_done"] == 64 and not p["assembling"] for p in seen)
    assert all(p["slices_total"] == 64 for p in seen)
    assert all(p["input_bytes_total"] == src.nbytes for p in seen if not p["assembling"])
    assert r.file_bytes > 0
    with pytest.raises(brickfmt.CancelledError):
        brickfmt.convert(src, tmp_path / "c.brick", progress=lambda p: False)
    assert os.listdir(tmp_path) == ["p.brick"]

    def boom(p):
        raise ZeroDivisionError("from the callback")
    with pytest.raises(ZeroDivisionError, match="from the callback"):
        brickfmt.convert(src, tmp_path / "c.brick", progress=boom)

    class Failing(ArrayLike):
        chunks = (16, 64, 64)  # read in blocks of 16 slices: the third block fails

        def __getitem__(self, key):
            if key.start >= 32:
                raise KeyError("the source failed")
            return super().__getitem__(key)
    with pytest.raises(KeyError, match="the source failed"):
        failing = Failing(src)
        brickfmt.convert(failing, tmp_path / "c.brick", brick=16)
    assert [(k.start, k.stop) for k in failing.asked] == [(0, 16), (16, 32)]
    assert os.listdir(tmp_path) == ["p.brick"]


def test_bad_sources_and_options(tmp_path):
    out = tmp_path / "x.brick"
    with pytest.raises(brickfmt.UnsupportedError):
        brickfmt.convert(np.zeros((4, 4, 4), np.float16), out)
    with pytest.raises(brickfmt.UnsupportedError):
        brickfmt.convert(np.zeros((4, 4, 4), bool), out)
    with pytest.raises(brickfmt.InvalidArgumentError):
        brickfmt.convert(np.zeros((4, 4), np.uint8), out)
    with pytest.raises(brickfmt.InvalidArgumentError):
        brickfmt.convert(np.zeros((4, 4, 4, 5), np.uint8), out)
    with pytest.raises(brickfmt.InvalidArgumentError):
        brickfmt.convert(np.zeros((4, 4, 4), np.uint8), out, codec="snappy")
    with pytest.raises(brickfmt.InvalidArgumentError):
        brickfmt.convert(np.zeros((4, 4, 4), np.uint8), out, brick=0)
    with pytest.raises(brickfmt.InvalidArgumentError):
        brickfmt.convert(np.zeros((4, 4, 4), np.uint8), out, codec="zfp:accuracy=0.1")  # lossy on integers
    with pytest.raises(brickfmt.OutOfMemoryError):
        brickfmt.convert(np.zeros((64, 512, 512), np.uint16), out, memory="4MiB")
    with pytest.raises(ValueError):
        brickfmt.convert(np.zeros((4, 4, 4), np.uint8), out, memory="lots")
    with pytest.raises(TypeError):
        brickfmt.convert(42, out)
    assert os.listdir(tmp_path) == []


def test_settings_reach_the_file(tmp_path):
    src = sample_volume((30, 20, 50), "float32", seed=4)
    src = np.nan_to_num(src, nan=0, posinf=0, neginf=0)
    brickfmt.convert(src, tmp_path / "s.brick", brick=(8, 16, 32), ghost=3, codec="lz4hc:9", layout="random", seed=5,
                     filter="median", spacing=0.25, origin=(1, 2, 3), threads=1, shuffle="on",
                     sub_brick_stats=[8, (4, 1)], metadata={"k": "v"})
    with brickfmt.open(tmp_path / "s.brick") as f:
        assert f.brick_shape == (8, 16, 32) and f.ghost == 3 and f.codec == "lz4hc:9"
        assert f.layout == "random" and f.filter == "median" and f.spacing == (0.25,) * 3
        assert f.origin == (1.0, 2.0, 3.0) and f.metadata["k"] == "v"
        assert set(f.sub_brick_stats) == {((8, 8, 8), 3), ((4, 4, 4), 1)}
        assert "brick=32,16,8 ghost=3 codec=lz4hc:9" in f.metadata["converter_settings"]  # x,y,z as brick-convert
        assert same_bits(f[...], src)
    brickfmt.convert(src, tmp_path / "q.brick", quantize=16, codec="zstd:1")
    with brickfmt.open(tmp_path / "q.brick") as f:
        assert f.lossy.method == "quantize" and f.lossy.bits == 16
        assert np.max(np.abs(f[...].astype(np.float64) - src)) <= f.lossy.max_abs_error
