"""Time series (spec/SERIES.md): a manifest written by brick-capture around an unmodified
Python program, read with brickfmt.open_series, every step equal to the raw dump it came from."""

import json
import os
import shutil
import subprocess
import sys

import numpy as np
import pytest

import brickfmt

DIMS = (24, 20, 18)  # x, y, z
STEPS = (0, 5, 10, 15)  # numbered by the dump names: not contiguous


def _writer_program(directory):
    # What a simulation does: one raw float32 dump per step, plain writes, nothing of brickfmt.
    return f"""
import numpy as np
for k in {STEPS}:
    z, y, x = np.meshgrid(*(np.arange(n, dtype=np.float32) for n in {DIMS[::-1]}), indexing="ij")
    field = np.sin(0.3 * x + 0.1 * k) * np.cos(0.2 * y) + 0.01 * z * k
    with open(r"{directory}/heat_%04d.raw" % k, "wb") as f:
        f.write(field.astype(np.float32).tobytes())
"""


def _capture_tool():
    # Not BRICK_CAPTURE: that is the interposer's own configuration variable.
    path = os.environ.get("BRICK_CAPTURE_TOOL") or shutil.which("brick-capture")
    if not path:
        raise RuntimeError("brick-capture not found: set BRICK_CAPTURE_TOOL (ctest does)")
    return path


@pytest.fixture(scope="module")
def captured(tmp_path_factory):
    d = tmp_path_factory.mktemp("series")
    spec = f"pattern={d}/heat_*.raw;dims={DIMS[0]},{DIMS[1]},{DIMS[2]};type=f32;brick=8;codec=lz4"
    subprocess.run([_capture_tool(), "--capture", spec, "--", sys.executable, "-c", _writer_program(d)], check=True,
                   capture_output=True, text=True)
    return d


def _dump(d, k):
    return np.fromfile(d / f"heat_{k:04d}.raw", dtype=np.float32).reshape(DIMS[::-1])


def test_every_step_equals_its_dump(captured):
    s = brickfmt.open_series(captured / "heat.series.json")
    assert len(s) == len(STEPS)
    assert [st.step for st in s.steps] == list(STEPS)
    assert s.times == tuple(float(k) for k in STEPS)  # the capture records the step index as the time
    assert s.shape == DIMS[::-1] and s.dtype == np.float32 and s.components == 1
    assert s.writer.startswith("brick-capture")
    for st, f in zip(s.steps, s):
        assert f.path == st.path and os.path.getsize(st.path) == st.bytes
        np.testing.assert_array_equal(f[...], _dump(captured, st.step))
    np.testing.assert_array_equal(s.step(10)[3:9, ::2, -5:], _dump(captured, 10)[3:9, ::2, -5:])
    np.testing.assert_array_equal(s[-1].level(1)[...], s.step(15).level(1)[...])
    assert s.verify() == []
    assert "4 steps (0..15, 4 listed" in repr(s)


def test_steps_are_found_by_number_and_position(captured):
    s = brickfmt.open_series(captured / "heat.series.json")
    with pytest.raises(KeyError, match="no step 3"):
        s.step(3)
    with pytest.raises(IndexError):
        s[4]
    with pytest.raises(IndexError):
        s[-5]
    with pytest.raises(TypeError):
        s["0"]
    assert s[0].path == s.step(0).path and s[-4].path == s[0].path
    assert s[np.int64(1)].path == s.step(np.int32(5)).path
    with pytest.raises(TypeError):
        s.step(2.7)
    with pytest.raises(TypeError):
        s.step("5")


def test_open_names_open_series_for_a_manifest(captured):
    with pytest.raises(brickfmt.InvalidArgumentError, match="open_series"):
        brickfmt.open(captured / "heat.series.json")


def test_damage_is_reported(captured, tmp_path):
    manifest = json.loads((captured / "heat.series.json").read_text())
    # A step file replaced after the manifest was written: verify names it, the others pass.
    for st in manifest["steps"]:
        st["file"] = str(captured / st["file"])
    copy = tmp_path / "copy.series.json"
    target = tmp_path / "step5.brick"
    target.write_bytes((captured / "heat_0000.brick").read_bytes())
    manifest["steps"][1]["file"] = str(target)
    copy.write_text(json.dumps(manifest))
    problems = brickfmt.open_series(copy).verify()
    assert [k for k, _ in problems] == [5] and "step5.brick" in problems[0][1]
    # The library's checks, not a second reader's: each of these is refused with the field named.
    for field, value, error, words in [("format", "other", brickfmt.CorruptError, "format"),
                                       ("version", [2, 0], brickfmt.UnsupportedError, "version"),
                                       ("steps", [{"step": 1}, {"step": 0}], brickfmt.CorruptError, "step")]:
        bad = dict(manifest, **{field: value})
        copy.write_text(json.dumps(bad))
        with pytest.raises(error, match=words):
            brickfmt.open_series(copy)
    with pytest.raises(brickfmt.IoError):
        brickfmt.open_series(tmp_path / "missing.series.json")
