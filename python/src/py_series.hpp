// Series manifests (spec/SERIES.md) through the library's reader: python/brickfmt/_series.py.
#pragma once

#include <pybind11/pybind11.h>

namespace brickpy {

void register_series(pybind11::module_& m);

}  // namespace brickpy
