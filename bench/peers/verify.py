#!/usr/bin/python3
"""Checks a peer's output against brickfmt: every level of the peer (HDF5 file
with datasets level<k>, netCDF-4 file with variables level<k>, or zarr group
with arrays <k>) must equal the raw level brick-inspect --extract-level k
wrote (REF_PREFIX<k>.raw), voxel for voxel (floats: within 1 ulp of float32).
Prints 'ok' or what differs; exit status 1 on a difference."""
import argparse
import os
import sys

import numpy as np

import pyramid

p = argparse.ArgumentParser(description=__doc__)
p.add_argument("peer")
p.add_argument("ref_prefix")
p.add_argument("--levels", required=True)
p.add_argument("--type", required=True)
a = p.parse_args()
levels = pyramid.load_levels(a.levels)
dtype = pyramid.dtype_of(a.type)
if os.path.isdir(a.peer):
    import zarr
    g = zarr.open_group(a.peer, mode="r")
    get = lambda k: g[str(k)]
else:
    import h5py
    f = h5py.File(a.peer, "r")
    get = lambda k: f[f"level{k}"]
bad = []
for k, shape in enumerate(pyramid.level_shapes(levels)):
    d = get(k)
    if tuple(d.shape) != shape:
        bad.append(f"level {k}: shape {d.shape} != {shape}")
        continue
    ref = np.memmap(f"{a.ref_prefix}{k}.raw", dtype=dtype, mode="r", shape=shape)
    for z0 in range(0, shape[0], pyramid.CHUNK):
        x, y = d[z0:z0 + pyramid.CHUNK], ref[z0:z0 + pyramid.CHUNK]
        same = np.array_equal(x, y) if dtype.kind != "f" else np.allclose(x, y, rtol=2 ** -23, atol=0, equal_nan=True)
        if not same:
            n = int(np.count_nonzero(x != y))
            bad.append(f"level {k}: {n} voxels differ in z {z0}..{z0 + x.shape[0] - 1}")
            break
print("ok" if not bad else "; ".join(bad))
sys.exit(1 if bad else 0)
