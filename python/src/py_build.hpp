// What the conversions share: convert()'s keywords as BuildOptions, the volume
// description of an in-memory source, and build_file run with the GIL released,
// Ctrl-C and the progress callback looked at from the building thread.
#pragma once

#include <pybind11/pybind11.h>

#include <string>

#include "brickfmt/builder.hpp"
#include "py_sources.hpp"

namespace brickpy {

// The keywords of convert() (normalised by the Python layer: brick as (x, y, z),
// sizes in bytes) as BuildOptions — the one place that knows BuildOptions' fields.
// Errors: InvalidArgumentError for a codec, shuffle, layout or filter it does not know.
brickfmt::BuildOptions build_options(const pybind11::dict& options);

// dims, dtype, components, spacing, origin, metadata (library order) as a VolumeDesc.
brickfmt::VolumeDesc volume_desc(const pybind11::dict& desc);

// build_file without the GIL; raises what a source or the callback raised (Ctrl-C:
// KeyboardInterrupt), else the library's error; returns the report as a dict.
pybind11::dict run_build(brickfmt::SlabSource& source, brickfmt::BuildOptions options, const std::string& output,
                         pybind11::object progress, PendingError& pending);

}  // namespace brickpy
