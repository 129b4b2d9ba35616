#!/usr/bin/env python3
"""The raw inputs the golden .brick files were converted from, by formula: the
references their level-0 contents are checked against (tests/unit/golden_test.cpp)
come from here, never from a reader. Little-endian, x fastest, components interleaved.
    python3 tests/golden/inputs/make_inputs.py [DIR]     writes the .raw files into DIR
Each value range is small on purpose: level histograms span min..max bins, so a
narrow range keeps every golden file a few KB."""
import math
import struct
import sys
from pathlib import Path

NAN = struct.unpack('<f', b'\x00\x00\xc0\x7f')[0]


def u16(x, y, z):  # 23x17x11, 0..250
    return (x * 7 + y * 13 + z * 29 + (x * y) % 5) % 251


def i16(x, y, z):  # 19x13x7, -100..100; the x < 4 columns constant
    return -40 if x < 4 else (x * 11 + y * 5 - z * 17) % 201 - 100


def f32(x, y, z):  # 17x11x9, [1, 2) and quiet NaNs on one line of voxels
    if y == 3 and z == 4 and x % 3 == 0:
        return NAN
    return 1.0 + ((x * 37 + y * 11 + z * 5) % 97) / 128.0 + x / 4096.0


def f64(x, y, z):  # 17x11x9, [1, 2) in steps of 2^-20
    return 1.0 + ((x * 131 + y * 71 + z * 29) % 1000) / 1048576.0 + math.ldexp(z, -30)


def i64(x, y, z):  # 15x9x8, -60..60
    return (x * 3 - y * 7 + z * 11) % 121 - 60


def rgb(x, y, z, c):  # 13x9x5, 3 components
    return (x * (c + 3) + y * 17 + z * 41 + c * 60) % 256


VOLUMES = {
    'u16_23x17x11.raw': ((23, 17, 11), '<H', u16),
    'i16_19x13x7.raw': ((19, 13, 7), '<h', i16),
    'f32_17x11x9.raw': ((17, 11, 9), '<f', f32),
    'f64_17x11x9.raw': ((17, 11, 9), '<d', f64),
    'i64_15x9x8.raw': ((15, 9, 8), '<q', i64),
}


def write_all(out):
    out.mkdir(parents=True, exist_ok=True)
    for name, ((nx, ny, nz), fmt, f) in VOLUMES.items():
        data = b''.join(struct.pack(fmt, f(x, y, z)) for z in range(nz) for y in range(ny) for x in range(nx))
        (out / name).write_bytes(data)
    data = bytes(rgb(x, y, z, c) for z in range(5) for y in range(9) for x in range(13) for c in range(3))
    (out / 'rgb8_13x9x5.raw').write_bytes(data)
    (out / 'tiny_u8_3x2x1.raw').write_bytes(bytes([1, 2, 3, 4, 5, 6]))  # spec §15


if __name__ == '__main__':
    write_all(Path(sys.argv[1] if len(sys.argv) > 1 else Path(__file__).parent))
