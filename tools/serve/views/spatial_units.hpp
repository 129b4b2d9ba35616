// The length unit of a file's spacing and origin (metadata key
// `spatial_units`, spec/FORMAT.md §12), as the web formats name it:
// nanometres for Neuroglancer's `resolution`, a UDUNITS-2 name for OME-NGFF.
#pragma once

#include <optional>
#include <string>

#include "brickfmt/types.hpp"

namespace brickserve {

struct SpatialUnit {
  double nanometres = 1e6;  // one unit of the file's spacing, in nm
  std::string ome_name;     // "millimeter", ...; empty when unknown
  bool known = false;       // false: absent or unrecognised; millimetres assumed for nm
  std::string as_stored;    // the metadata value ("" when absent)
};

SpatialUnit spatial_unit_of(const brickfmt::Metadata& metadata);

}  // namespace brickserve
