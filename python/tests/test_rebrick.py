"""RebrickedView: the same slicing as the file, and small bricks and records
equal to a native conversion at the small size."""

import numpy as np
import pytest

import brickfmt
from conftest import sample_volume


def test_rebricked_view_equals_native(make_file):
    src = sample_volume((40, 36, 44), "uint16", seed=8)
    big = make_file(src, name="big.brick", brick=32, ghost=1, sub_brick_stats=[(8, 2)])
    native = make_file(src, name="small.brick", brick=8, ghost=2)
    view = brickfmt.RebrickedView(big, inner=8, ghost=2, cache_bytes="16MiB", policy="lru")
    assert view.brick_shape == (8, 8, 8) and view.ghost == 2 and view.shape == src.shape
    assert "8×8×8" in repr(view)
    for k, lv in enumerate(view.levels):
        assert lv.shape == native.level(k).shape and lv.brick_grid == native.level(k).brick_grid
        assert np.array_equal(lv[...], native.level(k)[...])
        assert np.array_equal(lv[3:-2:3, ::-1, 5], native.level(k)[3:-2:3, ::-1, 5])
        recs = native.bricks(k)
        for r in recs[:: max(1, len(recs) // 20)]:
            pos = (int(r["z"]), int(r["y"]), int(r["x"]))
            assert np.array_equal(view.brick(k, pos), native.brick(k, pos))
            assert np.array_equal(view.brick(k, pos, ghosts=False), native.brick(k, pos, ghosts=False))
            rec = view.record(k, pos)
            assert rec.exact and rec.min[0] == r["min"] and rec.max[0] == r["max"]
            exact = view.exact_record(k, pos)
            assert exact.min[0] == r["min"] and exact.max[0] == r["max"]
    c = view.counters()
    assert c["misses"] > 0 and c["resident_bytes"] <= 16 << 20
    # Without a stored table for the shape, records are a conservative bound.
    loose = brickfmt.RebrickedView(big, inner=(8, 16, 16), ghost=1)
    r = loose.record(0, (1, 1, 1))
    e = loose.exact_record(0, (1, 1, 1))
    assert not r.exact and r.min[0] <= e.min[0] and r.max[0] >= e.max[0]
    assert np.array_equal(np.asarray(loose), src)
    assert np.array_equal(loose.level(0).to_dask().compute(), src)
    with pytest.raises(IndexError):
        view.brick(0, (5, 0, 0))
    with pytest.raises(brickfmt.InvalidArgumentError):
        brickfmt.RebrickedView(big, inner=8, policy="mru")
