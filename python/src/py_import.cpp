// The `brickfmt._importers` module: convert(path) through brick-convert's
// importers (open_volume) and its privacy filter. A module of its own, loaded on
// the first convert(path), so that `import brickfmt` does not load HDF5, netCDF,
// OpenImageIO and GDCM (about 120 MB and a second of start-up).
#include <pybind11/stl.h>

#include "metadata_privacy.hpp"
#include "py_build.hpp"
#include "py_dtype.hpp"
#include "py_errors.hpp"
#include "volume_input.hpp"

namespace py = pybind11;
using brickfmt::Vec3d;
using brickfmt::Vec3u;

namespace brickpy {
namespace {

brickconv::ImportOptions import_options(const py::dict& o) {
  brickconv::ImportOptions io;
  if (!o["dims"].is_none()) io.dims = o["dims"].cast<Vec3u>();
  if (!o["dtype"].is_none()) {
    bool swapped = false;
    io.type = voxel_type_of(o["dtype"].cast<py::dtype>(), &swapped);
    if (!io.type) throw StatusError(brickfmt::unsupported("this dtype is not a voxel type of the format"));
    if (swapped) io.big_endian = true;
  }
  if (!o["components"].is_none()) io.components = o["components"].cast<std::uint32_t>();
  if (!o["big_endian"].is_none()) io.big_endian = o["big_endian"].cast<bool>();
  if (!o["offset"].is_none()) io.offset = o["offset"].cast<std::uint64_t>();
  if (!o["spacing"].is_none()) io.spacing = o["spacing"].cast<Vec3d>();
  io.threads = o["threads"].cast<std::uint32_t>();
  if (!o["variable"].is_none()) io.variable = o["variable"].cast<std::string>();
  if (!o["dataset"].is_none()) io.dataset = o["dataset"].cast<std::string>();
  if (!o["time"].is_none()) io.time_index = o["time"].cast<std::uint64_t>();
  io.rescale = o["rescale"].cast<bool>();
  io.more_inputs = o["more_inputs"].cast<std::vector<std::string>>();
  io.series = o["series"].cast<std::string>();
  return io;
}

py::dict convert_path(const std::string& path, const std::string& output, const std::string& format,
                      const py::dict& import, const py::dict& options, bool keep_phi, py::object progress) {
  const brickconv::ImportOptions io = import_options(import);
  brickfmt::BuildOptions opt = build_options(options);
  brickfmt::Result<std::unique_ptr<brickconv::VolumeInput>> input = brickfmt::internal_error("not opened");
  {
    py::gil_scoped_release nogil;
    input = brickconv::open_volume(path, format, io);
  }
  std::unique_ptr<brickconv::VolumeInput> importer = take(std::move(input));
  brickconv::PrivacyFilteredSource filtered(*importer);
  if (!keep_phi && filtered.withheld() > 0) {
    brickfmt::set_metadata(
        opt.extra_metadata, "withheld_metadata",
        std::to_string(filtered.withheld()) +
            " source field(s) that may identify a patient (convert with keep_phi=True to keep them)");
  }
  brickfmt::SlabSource& source = keep_phi ? static_cast<brickfmt::SlabSource&>(*importer) : filtered;
  PendingError pending;
  py::dict d = run_build(source, std::move(opt), output, std::move(progress), pending);
  d["format"] = std::string(importer->format_name());
  d["warnings"] = importer->warnings();
  d["withheld_metadata"] = keep_phi ? 0 : filtered.withheld();
  return d;
}

}  // namespace
}  // namespace brickpy

PYBIND11_MODULE(_importers, m) {
  m.doc() = "brickfmt.convert(path): brick-convert's importers";
  brickpy::use_errors_of(py::module_::import("brickfmt._brickfmt"));
  m.def("_convert_path", &brickpy::convert_path, py::arg("path"), py::arg("output"), py::arg("format"),
        py::arg("import"), py::arg("options"), py::arg("keep_phi"), py::arg("progress"));
}
