// The importers' entry points, one pair per format, collected by the registry
// (importer_registry.cpp). Each open() validates the whole header before it
// allocates anything sized by it, and returns an error value, never throws.
#pragma once

#include <memory>
#include <span>
#include <string>

#include "brickfmt/status.hpp"
#include "volume_input.hpp"

namespace brickconv {

using OpenResult = brickfmt::Result<std::unique_ptr<VolumeInput>>;

// Headerless bytes described by --dims/--type (…); never recognised by probing.
bool probe_raw(const std::string& path, std::span<const std::byte> head);
OpenResult open_raw(const std::string& path, const ImportOptions& options);

// NRRD: "NRRD000N" magic; .nrrd (attached data) and .nhdr (detached).
bool probe_nrrd(const std::string& path, std::span<const std::byte> head);
OpenResult open_nrrd(const std::string& path, const ImportOptions& options);

// MetaImage: .mha (data inside) and .mhd (data beside), key = value header.
bool probe_metaimage(const std::string& path, std::span<const std::byte> head);
OpenResult open_metaimage(const std::string& path, const ImportOptions& options);

// NIfTI-1 and NIfTI-2: .nii, .nii.gz, .hdr/.img pairs.
bool probe_nifti(const std::string& path, std::span<const std::byte> head);
OpenResult open_nifti(const std::string& path, const ImportOptions& options);

// Generated volumes: "synth:NAME:XxYxZ[:TYPE]" (mandelbulb, sphere, ramp, noise, ct).
bool probe_synthetic(const std::string& path, std::span<const std::byte> head);
OpenResult open_synthetic(const std::string& path, const ImportOptions& options);

// NetCDF (classic, 64-bit offset, CDF5, netCDF-4) through NetCDF-C: one 3-D
// variable (--variable), or one step (--time) of a 4-D one.
bool probe_netcdf(const std::string& path, std::span<const std::byte> head);
OpenResult open_netcdf(const std::string& path, const ImportOptions& options);

// HDF5: one 3-D integer or float dataset (--dataset /group/name), any byte order,
// contiguous or chunked (and filtered).
bool probe_hdf5(const std::string& path, std::span<const std::byte> head);
OpenResult open_hdf5(const std::string& path, const ImportOptions& options);

// 2-D images through OpenImageIO, one per slice: a directory, a glob pattern, a
// list of files (ImportOptions::more_inputs), or the pages of one multi-page TIFF.
// probe_imagestack also recognises directories and glob patterns (empty head).
bool probe_imagestack(const std::string& path, std::span<const std::byte> head);
OpenResult open_imagestack(const std::string& path, const ImportOptions& options);

// DICOM through GDCM: a directory (searched recursively), one file, or a list
// of files and directories (ImportOptions::more_inputs) holding one or more
// series; --series picks one (default: the largest). Slices are ordered by
// Image Position (Patient) along the slice normal. probe_dicom also recognises
// directories holding DICOM files (empty head).
bool probe_dicom(const std::string& path, std::span<const std::byte> head);
OpenResult open_dicom(const std::string& path, const ImportOptions& options);

}  // namespace brickconv
