#!/usr/bin/env python3
"""How far a build's float means are from the correctly rounded exact mean (spec §10.1).

Makes the volumes of issue 12 — float32 2x2x2 footprints holding a large +/- pair (FLT_MAX,
1e30, 2^100) beside N(0, 10) values and now and then a subnormal; float64 N(0, 1e300) with
4x4x4 blocks of +/-DBL_MAX — converts them with the given brick-convert, extracts every level
with brick-inspect, and compares each coarse voxel with the exact mean of its level-0
footprint computed here with Python's fractions (no floating-point summation anywhere), then
rounded to float32/float64 by integer arithmetic. Prints voxels, wrong voxels and the largest
error in ulps per level, then what brick-inspect --check-levels (its own implementation of the
definition) says of the same file.

  bench/exact_mean_errors.py BUILD_DIR [--scale N]
"""
import argparse
import fractions
import json
import os
import random
import struct
import subprocess
import sys
import tempfile

FLT_MAX = struct.unpack('<f', b'\xff\xff\x7f\x7f')[0]
DBL_MAX = sys.float_info.max


def round_to(q, digits, lsb_exp):
    """q (a Fraction) rounded to nearest, ties to even, with `digits` significant bits and
    the subnormal unit 2^lsb_exp; returns the exact value as a Fraction."""
    if q == 0:
        return fractions.Fraction(0)
    sign = -1 if q < 0 else 1
    a = abs(q)
    e = a.numerator.bit_length() - a.denominator.bit_length()  # 2^e <= a < 2^(e+2)
    if fractions.Fraction(2) ** e > a:
        e -= 1
    unit = max(e - digits + 1, lsb_exp)
    scaled = a / fractions.Fraction(2) ** unit
    n, rem = divmod(scaled.numerator, scaled.denominator)
    twice = 2 * rem
    if twice > scaled.denominator or (twice == scaled.denominator and n % 2 == 1):
        n += 1
    return sign * n * fractions.Fraction(2) ** unit


def key(bits, width):
    sign = 1 << (width - 1)
    return (~bits & ((1 << width) - 1)) if bits & sign else bits | sign


def volumes(scale):
    r = random.Random(12)
    # float32: 2x2x2 footprints with a large +/- pair beside N(0, 10), occasional subnormal.
    nx, ny, nz = 64, 62, 32 * scale
    v = [r.gauss(0, 10) for _ in range(nx * ny * nz)]
    for z in range(0, nz - 1, 2):
        for y in range(0, ny, 2):
            for x in range(0, nx, 2):
                cell = [((z + i // 4) * ny + y + (i // 2) % 2) * nx + x + i % 2 for i in range(8)]
                a, b = r.sample(range(8), 2)
                big = r.choice([FLT_MAX, 1e30, 2.0 ** 100])
                v[cell[a]], v[cell[b]] = big, -big
                if r.random() < 0.1:
                    c = next(i for i in range(8) if i not in (a, b))
                    v[cell[c]] = r.choice([1, -1]) * r.randrange(1, 1 << 20) * 2.0 ** -149
    yield 'float32 ± pairs beside N(0,10)', 'f32', (nx, ny, nz), [struct.unpack('<f', struct.pack('<f', x))[0] for x in v]
    # float64: N(0, 1e300) with 4x4x4 blocks of +/-DBL_MAX.
    nx, ny, nz = 48, 40, 32 * scale
    v = [r.gauss(0, 1e300) for _ in range(nx * ny * nz)]
    for z in range(0, nz, 4):
        for y in range(0, ny, 4):
            for x in range(0, nx, 4):
                if r.random() < 0.3:
                    s = r.choice([DBL_MAX, -DBL_MAX])
                    for i in range(64):
                        v[((z + i // 16) * ny + y + (i // 4) % 4) * nx + x + i % 4] = s
    yield 'float64 N(0,1e300) with ±DBL_MAX blocks', 'f64', (nx, ny, nz), v


def check(build, name, type_, dims, values, work):
    fmt, digits, lsb, width = ('f', 24, -149, 32) if type_ == 'f32' else ('d', 53, -1074, 64)
    raw = os.path.join(work, 'in.raw')
    with open(raw, 'wb') as f:
        f.write(struct.pack('<%d%s' % (len(values), fmt), *values))
    brick = os.path.join(work, 'out.brick')
    env = dict(os.environ, LD_LIBRARY_PATH=os.path.join(build, 'libbrickfmt'))
    subprocess.run([os.path.join(build, 'tools/converter/brick-convert'), raw, '--dims', ','.join(map(str, dims)),
                    '--type', type_, '--brick', '8', '-q', '-o', brick], check=True, env=env)
    inspect = os.path.join(build, 'tools/inspect/brick-inspect')
    desc = json.loads(subprocess.run([inspect, brick, '--json'], check=True, capture_output=True, env=env).stdout)
    levels = desc['levels']
    nx, ny, nz = dims
    exact = [fractions.Fraction(x) for x in values]
    print('\n%s (%dx%dx%d, %s)' % (name, nx, ny, nz, os.path.basename(build.rstrip('/'))))
    print('| level | footprint | voxels | wrong | max error (ulp) |')
    print('|---|---|---|---|---|')
    for k, lv in enumerate(levels):
        if k == 0:
            continue
        dx, dy, dz = lv['dims']
        fx, fy, fz = lv['factors']
        out = os.path.join(work, 'l.raw')
        subprocess.run([inspect, brick, '--extract-level', str(k), '-o', out, '-q'], check=True, env=env)
        with open(out, 'rb') as f:
            got = f.read()
        sums = [fractions.Fraction(0)] * (dx * dy * dz)
        counts = [0] * (dx * dy * dz)
        for z in range(nz):
            for y in range(ny):
                row = (z * ny + y) * nx
                base = ((z // fz) * dy + y // fy) * dx
                for x in range(nx):
                    sums[base + x // fx] += exact[row + x]
                    counts[base + x // fx] += 1
        wrong = worst = 0
        for i in range(dx * dy * dz):
            want = round_to(sums[i] / counts[i], digits, lsb)
            # No -0 among these values: an exact zero sum is +0, a rounded-away mean keeps its sign.
            value = float(want) if want != 0 else (-0.0 if sums[i] < 0 else 0.0)
            want_bits = struct.unpack('<I' if width == 32 else '<Q', struct.pack('<' + fmt, value))[0]
            have_bits = struct.unpack_from('<I' if width == 32 else '<Q', got, i * width // 8)[0]
            if have_bits != want_bits:
                wrong += 1
                worst = max(worst, abs(key(have_bits, width) - key(want_bits, width)))
        print('| %d | %dx%dx%d | %d | %d | %d |' % (k, fx, fy, fz, dx * dy * dz, wrong, worst))
    # brick-inspect --check-levels implements the same definition on its own: it must agree.
    chk = subprocess.run([inspect, brick, '--check-levels', '--json'], capture_output=True, env=env)
    res = json.loads(chk.stdout) if chk.stdout else {}
    print('brick-inspect --check-levels: exit %d, ok %s, %s voxels checked, %d problem line(s)' %
          (chk.returncode, res.get('ok'), res.get('voxels_checked'), len(res.get('problems', []))))


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument('build')
    p.add_argument('--scale', type=int, default=1)
    a = p.parse_args()
    with tempfile.TemporaryDirectory() as work:
        for name, type_, dims, values in volumes(a.scale):
            check(a.build, name, type_, dims, values, work)


if __name__ == '__main__':
    main()
