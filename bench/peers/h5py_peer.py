#!/usr/bin/python3
"""Peer: h5py. Writes level 0 and the mean pyramid (pyramid.py) as datasets
/level0 ... /levelN of one HDF5 file, chunked 64^3 with an HDF5 filter plugin,
streaming z-slabs of whole chunk rows (every chunk is written once, complete).

  --filter lz4         HDF5 LZ4 plugin (filter 32004, hdf5-filter-plugin), default block size
  --filter blosc-lz4   Blosc plugin (32001): lz4, clevel 5, byte shuffle
  --filter blosc-zstd  Blosc plugin (32001): zstd, clevel 1, byte shuffle
  --filter none --contiguous   no chunks, no filter: the input of h5repack
Needs HDF5_PLUGIN_PATH to point at the plugins (run.sh sets it)."""
import argparse

import h5py

import pyramid

FILTERS = {
    "lz4": dict(compression=32004, compression_opts=(0,)),
    "blosc-lz4": dict(compression=32001, compression_opts=(0, 0, 0, 0, 5, 1, 1)),
    "blosc-zstd": dict(compression=32001, compression_opts=(0, 0, 0, 0, 1, 1, 5)),
    "none": {},
}

p = argparse.ArgumentParser(description=__doc__)
p.add_argument("--filter", choices=FILTERS, default="lz4")
p.add_argument("--contiguous", action="store_true")
a, levels, dtype = pyramid.parse(p)
with h5py.File(a.out, "w", libver="latest") as f:
    ds = []
    for k, shape in enumerate(pyramid.level_shapes(levels)):
        kw = {} if a.contiguous else dict(chunks=tuple(min(pyramid.CHUNK, n) for n in shape), **FILTERS[a.filter])
        d = f.create_dataset(f"level{k}", shape=shape, dtype=dtype, **kw)
        d.attrs["factors_xyz"] = levels[k][1]
        ds.append(d)
    for k, z0, v in pyramid.stream(a.raw, levels, dtype):
        ds[k][z0:z0 + v.shape[0]] = v
pyramid.report(a.out, {"levels": len(levels), "bytes": pyramid.tree_bytes(a.out)})
