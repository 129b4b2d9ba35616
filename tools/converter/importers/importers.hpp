// The importers' entry points, collected by the registry
// (importer_registry.cpp), which lists each with its name and what it takes:
//   raw        headerless bytes described by --dims/--type (...); never probed;
//   nrrd       "NRRD000N" magic; .nrrd (attached data) and .nhdr (detached);
//   metaimage  .mha (data inside) and .mhd (data beside), key = value header;
//   nifti      NIfTI-1 and NIfTI-2: .nii, .nii.gz, .hdr/.img pairs;
//   synthetic  "synth:NAME:XxYxZ[:TYPE]" (mandelbulb, sphere, ramp, noise, ct);
//   netcdf     classic, 64-bit offset, CDF5, netCDF-4 through NetCDF-C: one 3-D
//              variable (--variable), or one step (--time) of a 4-D one;
//   hdf5       one 3-D integer or float dataset (--dataset /group/name), any
//              byte order, contiguous or chunked (and filtered);
//   imagestack 2-D images through OpenImageIO, one per slice: a directory, a
//              glob pattern, a list of files (ImportOptions::more_inputs), or
//              the pages of one multi-page TIFF;
//   dicom      DICOM through GDCM: a directory (searched recursively), one
//              file, or a list of files and directories holding one or more
//              series; --series picks one (default: the largest); slices
//              ordered by Image Position (Patient) along the slice normal.
// Each open() validates the whole header before it allocates anything sized
// by it, and returns an error value, never throws; each reads through `files`.
#pragma once

#include "volume_input.hpp"

namespace brickconv {

ProbeFunction probe_raw, probe_nrrd, probe_metaimage, probe_nifti, probe_synthetic, probe_netcdf, probe_hdf5,
    probe_imagestack, probe_dicom;
OpenFunction open_raw, open_nrrd, open_metaimage, open_nifti, open_synthetic, open_netcdf, open_hdf5, open_imagestack,
    open_dicom;

}  // namespace brickconv
