// brickfmt.convert()'s native part for in-memory sources: _convert_array, _convert_object.
#pragma once

#include <pybind11/pybind11.h>

namespace brickpy {

void register_convert(pybind11::module_& m);

}  // namespace brickpy
