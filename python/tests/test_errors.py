"""Every library error code is its own exception class, derived from
brickfmt.Error, raised from damaged files and bad requests with the library's
message (which names the brick and byte offset)."""

import os

import numpy as np
import pytest

import brickfmt
from conftest import sample_volume

CLASSES = {
    "InvalidArgumentError": (1, ValueError),
    "IoError": (2, OSError),
    "CorruptError": (3, None),
    "UnsupportedError": (4, None),
    "OutOfMemoryError": (5, MemoryError),
    "CancelledError": (6, None),
    "InternalError": (7, None),
}


def test_hierarchy():
    assert issubclass(brickfmt.Error, Exception)
    for name, (code, builtin) in CLASSES.items():
        cls = getattr(brickfmt, name)
        assert issubclass(cls, brickfmt.Error) and cls.code == code and cls.__module__ == "brickfmt"
        if builtin:
            assert issubclass(cls, builtin)
    assert len({getattr(brickfmt, n) for n in CLASSES}) == len(CLASSES)


@pytest.fixture
def good(tmp_path):
    src = sample_volume((20, 20, 20), "uint16")
    src[:9] = 3  # constant bricks in z row 0 (ghosts included)
    path = tmp_path / "good.brick"
    brickfmt.convert(src, path, brick=8, codec="zstd:1")
    return path, src


def damaged(path, tmp_path, name, edit):
    b = bytearray(path.read_bytes())
    edit(b)
    out = tmp_path / name
    out.write_bytes(bytes(b))
    return out


def test_damaged_files(good, tmp_path):
    path, src = good
    with pytest.raises(brickfmt.IoError, match="missing.brick"):
        brickfmt.open(tmp_path / "missing.brick")
    with pytest.raises(brickfmt.IoError):
        brickfmt.open(tmp_path)  # a directory
    with pytest.raises(brickfmt.CorruptError, match="magic"):
        brickfmt.open(damaged(path, tmp_path, "magic.brick", lambda b: b.__setitem__(0, ord("X"))))
    with pytest.raises(brickfmt.CorruptError):
        brickfmt.open(damaged(path, tmp_path, "short.brick", lambda b: b.__delitem__(slice(len(b) - 100, None))))
    with pytest.raises(brickfmt.CorruptError, match="superblock checksum"):
        brickfmt.open(damaged(path, tmp_path, "sb.brick", lambda b: b.__setitem__(20, b[20] ^ 1)))
    with pytest.raises(brickfmt.UnsupportedError, match="unsupported version 2"):
        brickfmt.open(damaged(path, tmp_path, "v2.brick", lambda b: b.__setitem__(8, 2)))
    # A payload byte of one brick: opening works, reading that brick names it and its offset.
    f = brickfmt.open(path)
    rec = next(r for r in f.bricks(0) if not r["constant"])
    pos = (int(rec["z"]), int(rec["y"]), int(rec["x"]))
    at = int(rec["offset"]) + int(rec["stored_bytes"]) // 2
    bad = brickfmt.open(damaged(path, tmp_path, "payload.brick", lambda b: b.__setitem__(at, b[at] ^ 0x10)))
    z, y, x = (p * 8 for p in pos)
    with pytest.raises(brickfmt.CorruptError) as e:
        bad[z:z + 8, y:y + 8, x:x + 8]
    msg = str(e.value)
    assert f"level 0 brick ({pos[2]},{pos[1]},{pos[0]})" in msg and f"offset {int(rec['offset'])}" in msg
    with pytest.raises(brickfmt.CorruptError):
        bad.brick(0, pos)
    with pytest.raises(brickfmt.CorruptError):
        np.asarray(bad)
    v = bad.verify()
    assert not v.ok and len(v.problems) == 1 and "checksum" in v.problems[0]
    assert np.array_equal(bad[0:8], src[0:8])  # the other bricks still read
    f.close()
    bad.close()


def test_errors_from_requests(good, tmp_path):
    path, src = good
    out = tmp_path / "o.brick"
    with pytest.raises(brickfmt.InvalidArgumentError, match="ghost"):
        brickfmt.convert(src, out, ghost=9)
    with pytest.raises(brickfmt.OutOfMemoryError, match="MiB"):
        brickfmt.convert(np.zeros((8, 1024, 1024), np.uint8), out, memory=1 << 20)
    with pytest.raises(brickfmt.CancelledError):
        brickfmt.convert(src, out, progress=lambda p: False)
    with pytest.raises(brickfmt.IoError):
        brickfmt.convert(src, tmp_path / "no" / "such" / "dir.brick")
    with pytest.raises(brickfmt.InvalidArgumentError):
        brickfmt.RebrickedView(brickfmt.open(path), inner=16)  # larger than the stored 8
    assert not out.exists()
    assert sorted(os.listdir(tmp_path)) == ["good.brick"]
