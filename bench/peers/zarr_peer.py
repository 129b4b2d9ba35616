#!/usr/bin/python3
"""Peer: zarr (v2, DirectoryStore) + numcodecs. One group, arrays 0 ... N
(level 0 and the mean pyramid from pyramid.py), chunks 64^3, with an OME-NGFF
style 'multiscales' attribute; streaming z-slabs of whole chunk rows.

  --codec blosc-lz4    numcodecs.Blosc(lz4, clevel 5, SHUFFLE), blosc threads = cores
  --codec blosc-zstd   numcodecs.Blosc(zstd, clevel 1, SHUFFLE), blosc threads = cores
  --codec lz4          numcodecs.LZ4(acceleration 1), no shuffle"""
import argparse
import os
import shutil

import numcodecs
import zarr
from numcodecs import blosc

import pyramid

CODECS = {
    "blosc-lz4": lambda: numcodecs.Blosc(cname="lz4", clevel=5, shuffle=numcodecs.Blosc.SHUFFLE),
    "blosc-zstd": lambda: numcodecs.Blosc(cname="zstd", clevel=1, shuffle=numcodecs.Blosc.SHUFFLE),
    "lz4": lambda: numcodecs.LZ4(acceleration=1),
}

p = argparse.ArgumentParser(description=__doc__)
p.add_argument("--codec", choices=CODECS, default="blosc-lz4")
a, levels, dtype = pyramid.parse(p)
blosc.set_nthreads(os.cpu_count())
blosc.use_threads = True
shutil.rmtree(a.out, ignore_errors=True)
g = zarr.open_group(zarr.DirectoryStore(a.out), mode="w")
arrs = []
for k, shape in enumerate(pyramid.level_shapes(levels)):
    arrs.append(g.create_dataset(str(k), shape=shape, dtype=dtype, compressor=CODECS[a.codec](),
                                 chunks=tuple(min(pyramid.CHUNK, n) for n in shape),
                                 write_empty_chunks=True))
cum, datasets = [1, 1, 1], []
for k, (_, f) in enumerate(levels):
    cum = [c * x for c, x in zip(cum, f)] if k else cum
    datasets.append({"path": str(k), "coordinateTransformations": [
        {"type": "scale", "scale": [cum[2], cum[1], cum[0]]}]})
g.attrs["multiscales"] = [{"version": "0.4", "axes": [{"name": n, "type": "space"} for n in "zyx"],
                           "datasets": datasets, "type": "mean"}]
for k, z0, v in pyramid.stream(a.raw, levels, dtype):
    arrs[k][z0:z0 + v.shape[0]] = v
pyramid.report(a.out, {"levels": len(levels), "bytes": pyramid.tree_bytes(a.out)})
