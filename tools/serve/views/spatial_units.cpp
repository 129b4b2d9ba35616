#include "spatial_units.hpp"

namespace brickserve {

SpatialUnit spatial_unit_of(const brickfmt::Metadata& metadata) {
  SpatialUnit u;
  const std::string* v = brickfmt::find_metadata(metadata, "spatial_units");
  if (!v) return u;
  u.as_stored = *v;
  struct Known {
    const char* names[5];
    double nm;
    const char* ome;
  };
  static const Known kKnown[] = {
      {{"m", "meter", "meters", "metre", "metres"}, 1e9, "meter"},
      {{"mm", "millimeter", "millimeters", "millimetre", "millimetres"}, 1e6, "millimeter"},
      {{"um", "micrometer", "micrometers", "micron", "microns"}, 1e3, "micrometer"},
      {{"\xc2\xb5m", "micrometre", "micrometres", "", ""}, 1e3, "micrometer"},
      {{"nm", "nanometer", "nanometers", "nanometre", "nanometres"}, 1.0, "nanometer"},
      {{"cm", "centimeter", "centimeters", "centimetre", "centimetres"}, 1e7, "centimeter"},
  };
  for (const Known& k : kKnown) {
    for (const char* n : k.names) {
      if (*n && *v == n) {
        u.nanometres = k.nm;
        u.ome_name = k.ome;
        u.known = true;
        return u;
      }
    }
  }
  return u;
}

}  // namespace brickserve
