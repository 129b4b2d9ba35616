#!/usr/bin/python3
"""Peer step: netCDF4-python writes level 0 and the mean pyramid (pyramid.py)
as variables level0 ... levelN, each on its own dimensions (z<k>, y<k>, x<k>),
contiguous and uncompressed, in a netCDF-4 file, streaming z-slabs. nccopy
then rechunks it to 64^3 and deflates it (run.sh)."""
import argparse

import netCDF4

import pyramid

p = argparse.ArgumentParser(description=__doc__)
a, levels, dtype = pyramid.parse(p)
with netCDF4.Dataset(a.out, "w", format="NETCDF4") as nc:
    vs = []
    for k, shape in enumerate(pyramid.level_shapes(levels)):
        names = (f"z{k}", f"y{k}", f"x{k}")
        for n, e in zip(names, shape):
            nc.createDimension(n, e)
        v = nc.createVariable(f"level{k}", dtype, names, contiguous=True)
        v.set_auto_maskandscale(False)
        vs.append(v)
    for k, z0, v in pyramid.stream(a.raw, levels, dtype):
        vs[k][z0:z0 + v.shape[0]] = v
pyramid.report(a.out, {"levels": len(levels), "bytes": pyramid.tree_bytes(a.out)})
