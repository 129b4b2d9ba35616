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

}  // namespace brickconv
