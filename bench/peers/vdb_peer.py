#!/usr/bin/python3
"""Peer step: pyopenvdb (python3-openvdb) turns the dense raw volume into an
OpenVDB FloatGrid named 'density' (fog volume, background 0) and writes it to a
.vdb file; vdb_lod then builds the mip levels (run.sh). OpenVDB's Python
binding only has FloatGrid/BoolGrid/Vec3SGrid, so integer voxels become
float32. Voxels equal to the background (0) become inactive (sparse); the
copy is slab by slab (copyFromArray at an ijk offset), but the grid itself is
in memory. Voxel (x, y, z) of the raw file is VDB voxel (i, j, k) = (z, y, x)
-- a transposition that changes nothing for a mip pyramid."""
import argparse

import numpy as np
import pyopenvdb as vdb

import pyramid

p = argparse.ArgumentParser(description=__doc__)
a, levels, dtype = pyramid.parse(p)
shape = pyramid.level_shapes(levels)[0]
grid = vdb.FloatGrid(0.0)
grid.name = "density"
grid.gridClass = vdb.GridClass.FOG_VOLUME
for z0, slab in pyramid.read_slabs(a.raw, shape, dtype):
    grid.copyFromArray(slab.astype(np.float32), ijk=(z0, 0, 0), tolerance=0)
vdb.write(a.out, grids=[grid])
pyramid.report(a.out, {"active_voxels": grid.activeVoxelCount(), "leaf_nodes": grid.leafCount(),
                       "bytes": pyramid.tree_bytes(a.out)})
