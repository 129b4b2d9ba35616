"""Dask and numpy protocols: to_dask() with one chunk per brick, np.asarray,
dask.array.from_array on a level directly, lazy and parallel reads."""

import dask
import dask.array as da
import numpy as np

import brickfmt
from conftest import sample_volume


def test_to_dask(make_file):
    src = sample_volume((50, 40, 70), "int32")
    f = make_file(src, brick=(16, 16, 32))
    d = f.level(0).to_dask()
    assert d.shape == src.shape and d.dtype == src.dtype
    assert d.chunks == ((16, 16, 16, 2), (16, 16, 8), (32, 32, 6))
    assert np.array_equal(d.compute(), src)
    assert int(d[10:45, ::3, 7].sum().compute()) == int(src[10:45, ::3, 7].astype(np.int64).sum())
    lv1 = f.level(1).to_dask()
    assert np.array_equal(lv1.compute(scheduler="threads"), np.asarray(f.level(1)))
    # The same graph name for the same file and level (dask reuses what it computed).
    assert f.level(0).to_dask().name == d.name and lv1.name != d.name


def test_numpy_protocol_and_from_array(make_file):
    src = sample_volume((20, 24, 28, 3), "uint8")
    f = make_file(src, brick=8)
    lv = f.level(0)
    assert lv.shape == src.shape and lv.ndim == 4 and lv.dtype == np.uint8 and len(lv) == 20
    assert lv.size == src.size and lv.nbytes == src.nbytes
    assert np.array_equal(np.asarray(lv), src) and np.array_equal(np.asarray(f), src)
    assert np.asarray(lv, dtype=np.float32).dtype == np.float32
    d = da.from_array(lv, chunks=(8, 8, 8, 3))
    assert np.array_equal(d.compute(), src)
    with dask.config.set(scheduler="synchronous"):
        assert np.array_equal(lv.to_dask()[..., 2].compute(), src[..., 2])


def test_files_and_levels_pickle_by_path(make_file):
    import pickle

    src = sample_volume((12, 10, 14), "float32")
    f = make_file(src, brick=8)
    lv = pickle.loads(pickle.dumps(f.level(1)))
    assert lv.file is not f and lv.file.path == f.path and lv.index == 1
    assert np.array_equal(lv[...], f.level(1)[...], equal_nan=True)
    g = pickle.loads(pickle.dumps(f))
    assert np.array_equal(g[...], src, equal_nan=True)
