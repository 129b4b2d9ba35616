"""Slicing any level equals numpy slicing of the source (level 0) and of
brick-inspect --extract-level (every level), for every dtype, 1-4 components,
random boxes (1-voxel, across brick borders, at the volume edge), steps,
negative indices, integer indices and the numpy errors."""

import numpy as np
import pytest

import brickfmt
from conftest import DTYPES, extract_level, inspect_json, sample_volume


def bits(a):
    """The array's bytes as unsigned integers: exact comparison, NaN payloads and -0.0 included."""
    a = np.asarray(a)
    return a.view(f"u{a.dtype.itemsize}") if a.dtype.kind == "f" else a


def assert_same(got, want):
    assert isinstance(got, np.ndarray) == isinstance(want, np.ndarray), (type(got), type(want))
    got, want = np.asarray(got), np.asarray(want)
    assert got.shape == want.shape
    assert got.dtype == want.dtype
    np.testing.assert_array_equal(bits(got), bits(want))


def random_key(rng, shape):
    """A random basic index over (z, y, x[, c]): slices with steps (both signs), open ends,
    negative bounds, integers (positive and negative), sometimes an Ellipsis or None."""
    key = []
    for n in shape:
        r = rng.random()
        if r < 0.15:
            i = int(rng.integers(-n, n))
            key.append(i)
        elif r < 0.25:
            key.append(slice(None))
        else:
            a, b = sorted(int(v) for v in rng.integers(0, n + 1, size=2))
            if rng.random() < 0.3:
                a -= n  # negative start
            step = int(rng.choice([1, 1, 1, 2, 3, 7, -1, -2, -5]))
            if step < 0:
                a, b = b - 1, (a - 1 if a > 0 else None)
            if rng.random() < 0.2:
                a = None
            key.append(slice(a, b, step))
    if rng.random() < 0.1:
        key.insert(int(rng.integers(0, len(key) + 1)), None)
    if rng.random() < 0.1 and not any(k is None for k in key):
        cut = int(rng.integers(0, len(key)))
        key = key[:cut] + [Ellipsis]
    return tuple(key)


def border_keys(shape, brick):
    """Boxes a voxel either side of brick borders, 1-voxel boxes and the far edge."""
    z, y, x = shape[:3]
    bz, by, bx = brick
    return [
        (slice(bz - 1, bz + 1), slice(by - 1, by + 1), slice(bx - 1, bx + 1)),
        (slice(0, 1), slice(0, 1), slice(0, 1)),
        (z - 1, y - 1, x - 1),
        (slice(z - 1, None), slice(y - 2, None), slice(x - 3, None)),
        (slice(None, None, bz), slice(None, None, by), slice(None, None, bx)),
        (-1, slice(None), -1),
        (Ellipsis, slice(bx - 1, bx + 2)),
        (slice(None, None, -1),),
        (slice(5, 5), slice(None), x // 2),  # empty
    ]


@pytest.mark.parametrize("dtype", DTYPES)
def test_every_dtype_every_level(dtype, make_file, tmp_path):
    shape = (29, 23, 37)
    src = sample_volume(shape, dtype, seed=DTYPES.index(dtype))
    f = make_file(src, brick=(8, 8, 8), ghost=1, codec="zstd:1")
    assert f.shape == shape and f.dtype == np.dtype(dtype) and f.components == 1
    rng = np.random.default_rng(1)
    for k, lv in enumerate(f.levels):
        ref = extract_level(f, k, tmp_path)
        if k == 0:
            assert_same(ref, src)
        assert_same(np.asarray(lv), ref)
        keys = border_keys(lv.shape, f.brick_shape) + [random_key(rng, lv.shape) for _ in range(40 if k == 0 else 10)]
        for key in keys:
            assert_same(lv[key], ref[key])
    assert_same(f[3:20:4, -5:, 7], src[3:20:4, -5:, 7])


@pytest.mark.parametrize("components,dtype", [(2, "uint8"), (3, "int16"), (4, "float32"), (2, "float64"),
                                              (3, "uint64")])
def test_components(components, dtype, make_file, tmp_path):
    shape = (17, 13, 19, components)
    src = sample_volume(shape, dtype, seed=components)
    f = make_file(src, brick=(4, 8, 8), ghost=2, codec="lz4")
    assert f.shape == shape and f.components == components and f.ndim == 4
    rng = np.random.default_rng(components)
    for k, lv in enumerate(f.levels):
        ref = extract_level(f, k, tmp_path)
        if k == 0:
            assert_same(ref, src)
        for key in border_keys(lv.shape, (4, 8, 8)) + [random_key(rng, lv.shape) for _ in range(25)]:
            assert_same(lv[key], ref[key])
        assert_same(lv[..., 1], ref[..., 1])
        assert_same(lv[1:3, ..., ::-1], ref[1:3, ..., ::-1])
        mid = lv.shape[1] // 2
        assert_same(lv[:, mid, :, -1], ref[:, mid, :, -1])


def test_one_voxel_and_one_slice_volumes(make_file):
    one = np.array([[[42]]], dtype=np.int32)
    f = make_file(one, name="one.brick")
    assert f.shape == (1, 1, 1) and len(f.levels) == 1
    assert f[0, 0, 0] == 42 and f[...].shape == (1, 1, 1)
    assert_same(f[-1, :, ::-1], one[-1, :, ::-1])
    plane = sample_volume((1, 31, 17), "uint16")
    g = make_file(plane, name="plane.brick", brick=8)
    assert g.levels[-1].shape[0] == 1  # an axis of extent 1 is never halved
    assert_same(g[0], plane[0])
    assert_same(g[:, ::3, 16], plane[:, ::3, 16])


def test_numpy_errors(make_file):
    src = sample_volume((9, 10, 11), "uint16")
    f = make_file(src, brick=4)
    bad = [(9,), (0, -11), (0, 0, 11), (0, 0, 0, 0), (1.5,), ("a",), (slice(0, 2.5),), (slice(None, None, 0),),
           (Ellipsis, Ellipsis), (slice("a", None),), (0, 0, -12)]
    for key in bad:
        with pytest.raises(Exception) as theirs:
            src[key]
        with pytest.raises(theirs.type):
            f[key]
    # Advanced indexing (integer and boolean arrays): numpy has it, brickfmt says no with an IndexError.
    for key in [([1, 2],), (np.array([True] * 9),), (slice(None), np.arange(3)), (True,)]:
        with pytest.raises(IndexError, match="arrays are not"):
            f[key]
    assert f[np.int64(2), np.uint8(3), -1] == src[2, 3, -1]


def test_description(make_file):
    src = sample_volume((20, 30, 40), "int16")
    f = make_file(src, brick=(8, 16, 16), ghost=2, codec="zstd:3", spacing=(2.0, 0.5, 0.5), origin=(10, -1, 3),
                  metadata={"modality": "CT", "units": "HU"}, layout="morton", filter="max")
    assert f.shape == (20, 30, 40) and f.dtype == np.int16 and f.ndim == 3 and len(f) == 20
    assert f.spacing == (2.0, 0.5, 0.5) and f.origin == (10.0, -1.0, 3.0)
    assert f.brick_shape == (8, 16, 16) and f.ghost == 2 and f.codec == "zstd:3"
    assert f.layout == "morton" and f.filter == "max" and f.lossy is None
    assert f.metadata["modality"] == "CT" and f.metadata["units"] == "HU"
    assert f.metadata["converter"].startswith("brickfmt-python ")
    info = inspect_json(f.path)
    assert len(f.levels) == len(info["levels"])
    for lv, want in zip(f.levels, info["levels"]):
        assert lv.shape == tuple(want["dims"][::-1])
        assert lv.factors == tuple(want["factors"][::-1])
        assert lv.spacing == pytest.approx(tuple(want["spacing"][::-1]))
        assert lv.origin == pytest.approx(tuple(want["origin"][::-1]))
        assert lv.brick_grid == tuple(-(-n // b) for n, b in zip(lv.shape, f.brick_shape))
    # z is the coarse axis here (spacing 2 against 0.5): the schedule halves y and x first.
    assert f.levels[1].factors == (1, 2, 2)
    assert "20×30×40" in repr(f) and "int16" in repr(f) and "zstd:3" in repr(f)
    with brickfmt.open(f.path) as g:
        assert g[0, 0, 0] == src[0, 0, 0]
    assert g.closed and "closed" in repr(g)
    with pytest.raises(ValueError):
        g[0, 0, 0]


def test_lossy_bound(make_file):
    src = sample_volume((16, 16, 16), "float32")
    src = np.nan_to_num(src, posinf=0, neginf=0, nan=0).clip(-1e3, 1e3)
    f = make_file(src, codec="zfp:accuracy=0.01", brick=8)
    assert f.lossy is not None and f.lossy.method == "zfp-accuracy"
    assert 0 < f.lossy.max_abs_error <= 0.01
    assert np.max(np.abs(f[...] - src)) <= f.lossy.max_abs_error
    # Every voxel reads the same through any box (each from the brick that owns it).
    whole = f[...]
    assert_same(f[7:9, 7:9, 7:9], whole[7:9, 7:9, 7:9])


def test_bricks_histogram_verify(make_file, tmp_path):
    src = sample_volume((20, 18, 22, 2), "uint16")
    src[:9] = 7  # constant bricks (z row 0, ghosts included)
    f = make_file(src, brick=8, ghost=1)
    recs = f.bricks(0)
    info = inspect_json(f.path, "--bricks")
    want = [b for b in info if b["level"] == 0]
    assert len(recs) == len(want) == 3 * 3 * 3
    for r in recs:
        w = next(b for b in want if (b["x"], b["y"], b["z"]) == (r["x"], r["y"], r["z"]))
        assert r["offset"] == w["offset"] and r["stored_bytes"] == w["stored_bytes"]
        assert r["constant"] == w["constant"]
        assert r["codec"] == w["codec"]
    # min/max over the stored box with ghosts, per component.
    for r in recs:
        b = f.brick(0, (int(r["z"]), int(r["y"]), int(r["x"])))
        assert tuple(r["min"]) == tuple(b.reshape(-1, 2).min(axis=0))
        assert tuple(r["max"]) == tuple(b.reshape(-1, 2).max(axis=0))
    assert recs["constant"][0] and not recs["constant"][-1]
    # A brick with ghosts equals brick-inspect --extract-brick.
    out = tmp_path / "b.raw"
    from conftest import inspect
    inspect(f.path, "--extract-brick", "0,1,2,0", "-o", str(out), "-q")  # level, x, y, z
    b = f.brick(0, (0, 2, 1))
    assert b.shape == (10, 4, 10, 2)  # inner 8×2×8 plus the ghost shell (clamped copies outside the volume)
    np.testing.assert_array_equal(np.fromfile(out, dtype=np.uint16).reshape(b.shape), b)
    inner = f.brick(0, (0, 2, 1), ghosts=False)
    np.testing.assert_array_equal(inner, src[0:8, 16:18, 8:16])
    with pytest.raises(IndexError):
        f.brick(0, (3, 0, 0))
    h = f.histogram(0, component=1)
    assert int(h.counts.sum()) == 20 * 18 * 22 and h.nan_count == 0
    values, counts = np.unique(src[..., 1], return_counts=True)
    got = {int(lo): int(c) for lo, c in zip(h.lo, h.counts) if c}
    assert got == dict(zip(values.tolist(), counts.tolist()))
    with pytest.raises(IndexError):
        f.histogram(0, component=2)
    v = f.verify()
    assert v.ok and v.bricks == sum(int(np.prod(lv.brick_grid)) for lv in f.levels) and not v.problems


def test_read_progressive(make_file):
    src = sample_volume((40, 36, 44), "uint8")
    f = make_file(src, brick=8)
    steps = list(f.read_progressive(np.s_[10:30, 5:20, 30:44]))
    assert [s.level for s in steps] == list(range(len(f.levels) - 1, -1, -1))
    for s in steps:
        lv = f.level(s.level)
        assert_same(s.data, lv[s.box])
        fz, fy, fx = lv.factors
        # The coarse box is the footprint of the level-0 box, rounded outwards.
        assert s.box[0] == slice(10 // fz, min(-(-30 // fz), lv.shape[0]))
        assert s.box[2] == slice(30 // fx, min(-(-44 // fx), lv.shape[2]))
    assert_same(steps[-1].data, src[10:30, 5:20, 30:44])
    two = list(f.read_progressive(np.s_[3, :, 1:5], level_from=2, level_to=1))
    assert [s.level for s in two] == [2, 1] and two[0].data.ndim == 2
    with pytest.raises(ValueError):
        list(f.read_progressive(np.s_[::2]))
    with pytest.raises(IndexError):
        list(f.read_progressive(level_from=0, level_to=1))
