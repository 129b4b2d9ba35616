// brickfmt.convert() from memory: a numpy array (read in place) or an
// array-like object (read in blocks of slices), in the core module.
#include <pybind11/numpy.h>
#include <pybind11/stl.h>

#include "py_build.hpp"
#include "py_convert.hpp"
#include "py_dtype.hpp"
#include "py_errors.hpp"
#include "py_sources.hpp"

namespace py = pybind11;

namespace brickpy {
namespace {

py::dict convert_array(py::array array, const std::string& output, const py::dict& desc, const py::dict& options,
                       bool drop_pages, py::object progress) {
  bool swapped = false;
  voxel_type_of(array.dtype(), &swapped);
  ArraySource source(std::move(array), volume_desc(desc), swapped, drop_pages);
  PendingError pending;
  return run_build(source, build_options(options), output, std::move(progress), pending);
}

py::dict convert_object(py::object object, const std::string& output, const py::dict& desc, const py::dict& options,
                        std::uint64_t block_slices, std::uint64_t reserve, py::object progress) {
  PendingError pending;
  brickfmt::VolumeDesc v = volume_desc(desc);
  ObjectSource source(std::move(object), v, dtype_of(v.type), block_slices, &pending);
  brickfmt::BuildOptions opt = build_options(options);
  // The blocks of slices held here come out of the same budget.
  const std::uint64_t budget = opt.memory_budget ? opt.memory_budget : brickfmt::default_memory_budget();
  if (reserve >= budget) {
    throw StatusError(brickfmt::out_of_memory("the memory budget of " + std::to_string(budget >> 20) +
                                              " MiB cannot hold the " + std::to_string(reserve >> 20) +
                                              " MiB of source blocks"));
  }
  opt.memory_budget = budget - reserve;
  py::dict d = run_build(source, std::move(opt), output, std::move(progress), pending);
  d["memory_budget"] = budget;  // the caller's, blocks included
  return d;
}

}  // namespace

void register_convert(py::module_& m) {
  m.def("_convert_array", &convert_array, py::arg("array"), py::arg("output"), py::arg("desc"), py::arg("options"),
        py::arg("drop_pages"), py::arg("progress"));
  m.def("_convert_object", &convert_object, py::arg("object"), py::arg("output"), py::arg("desc"), py::arg("options"),
        py::arg("block_slices"), py::arg("reserve"), py::arg("progress"));
  m.def("_estimate_build_memory", [](const py::dict& desc, const py::dict& options) {
    return brickfmt::estimate_build_memory(volume_desc(desc), build_options(options));
  });
  m.def("_default_memory_budget", &brickfmt::default_memory_budget);
}

}  // namespace brickpy
