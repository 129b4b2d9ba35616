"""Shared fixtures: the tools built beside the module, and small volumes."""

import json
import os
import shutil
import subprocess

import numpy as np
import pytest

import brickfmt

DTYPES = ["uint8", "int8", "uint16", "int16", "uint32", "int32", "uint64", "int64", "float32", "float64"]


def tool(name):
    """A tool of the build tree (ctest passes BRICK_INSPECT / BRICK_CONVERT), else from PATH."""
    path = os.environ.get("BRICK_" + name.upper()) or shutil.which("brick-" + name)
    if not path:
        raise RuntimeError(f"brick-{name} not found: set BRICK_{name.upper()} (ctest does)")
    return path


def inspect(*args):
    return subprocess.run([tool("inspect"), *args], check=True, capture_output=True, text=True).stdout


def inspect_json(path, *args):
    return json.loads(inspect(path, "--json", *args))


def extract_level(f, k, tmp_path):
    """Level k as brick-inspect --extract-level writes it (raw, x fastest), as a numpy (z, y, x[, c]) array."""
    out = tmp_path / f"level{k}.raw"
    inspect(f.path, "--extract-level", str(k), "-o", str(out), "-q")
    return np.fromfile(out, dtype=f.dtype).reshape(f.level(k).shape)


def sample_volume(shape, dtype, seed=0):
    """Values over the dtype's whole range, with smooth parts (that compress) and noise."""
    rng = np.random.default_rng(seed)
    dt = np.dtype(dtype)
    if dt.kind == "f":
        a = rng.normal(0, 100, size=shape).astype(dt)
        a.flat[::97] = np.finfo(dt).max
        a.flat[5::101] = -np.finfo(dt).max
        a.flat[7::89] = np.finfo(dt).tiny / 4  # subnormal
        a.flat[11::131] = np.inf
        a.flat[13::137] = -np.inf
        a.flat[17::139] = np.nan
        return a
    info = np.iinfo(dt)
    a = rng.integers(info.min, info.max, size=shape, dtype=dt, endpoint=True)
    z = np.arange(shape[0]).reshape((-1,) + (1,) * (len(shape) - 1))
    smooth = (z * 3 % 50).astype(dt)
    a[: shape[0] // 2] = np.broadcast_to(smooth, a.shape)[: shape[0] // 2]
    a.flat[::53] = info.max
    a.flat[3::59] = info.min
    return a


@pytest.fixture
def make_file(tmp_path):
    """make_file(array, **convert options) -> an open brickfmt.File of that array."""
    opened = []

    def make(array, name="v.brick", **kw):
        path = tmp_path / name
        brickfmt.convert(array, path, **kw)
        f = brickfmt.open(path)
        opened.append(f)
        return f

    yield make
    for f in opened:
        f.close()
