#include "py_build.hpp"

#include <pybind11/stl.h>

#include <chrono>

#include "py_dtype.hpp"
#include "py_errors.hpp"

namespace py = pybind11;
using brickfmt::Vec3d;
using brickfmt::Vec3u;

namespace brickpy {

brickfmt::BuildOptions build_options(const py::dict& o) {
  brickfmt::BuildOptions opt;
  opt.brick_inner = o["brick"].cast<Vec3u>();
  opt.ghost = o["ghost"].cast<std::uint32_t>();
  const auto shuffle = o["shuffle"].cast<std::string>();
  const auto shuffle_mode = brickfmt::parse_shuffle_mode(shuffle);
  if (!shuffle_mode)
    throw StatusError(brickfmt::invalid_argument("shuffle must be 'auto', 'on' or 'off', got '" + shuffle + "'"));
  opt.chain = brickfmt::make_codec_chain(take(brickfmt::parse_codec_spec(o["codec"].cast<std::string>())),
                                         *shuffle_mode, o["quantize"].cast<std::uint32_t>());
  const auto layout = o["layout"].cast<std::string>();
  const auto parsed_layout = brickfmt::parse_layout(layout);
  if (!parsed_layout) {
    throw StatusError(
        brickfmt::invalid_argument("layout must be scanline, morton, hilbert or random, got '" + layout + "'"));
  }
  opt.layout = *parsed_layout;
  opt.layout_seed = o["seed"].cast<std::uint64_t>();
  const auto filter = o["filter"].cast<std::string>();
  const auto parsed_filter = brickfmt::parse_downsample_filter(filter);
  if (!parsed_filter) {
    throw StatusError(
        brickfmt::invalid_argument("filter must be mean, median, min, max, mode or nearest, got '" + filter + "'"));
  }
  opt.downsample = *parsed_filter;
  opt.memory_budget = o["memory"].cast<std::uint64_t>();
  opt.threads = o["threads"].cast<unsigned>();
  opt.fsync = o["fsync"].cast<bool>();
  for (const auto& [key, value] : o["metadata"].cast<std::vector<std::pair<std::string, std::string>>>())
    brickfmt::set_metadata(opt.extra_metadata, key, value);
  opt.sub_brick_stats.emplace();  // _convert.py's list, its "auto" rule included
  for (const auto& [inner, ghost] : o["sub_brick_stats"].cast<std::vector<std::pair<Vec3u, std::uint32_t>>>())
    opt.sub_brick_stats->push_back({inner, ghost});
  return opt;
}

brickfmt::VolumeDesc volume_desc(const py::dict& d) {
  brickfmt::VolumeDesc v;
  v.dims = d["dims"].cast<Vec3u>();
  bool swapped = false;
  const auto type = voxel_type_of(d["dtype"].cast<py::dtype>(), &swapped);
  if (!type) throw StatusError(brickfmt::unsupported("this dtype is not a voxel type of the format"));
  v.type = *type;
  v.components = d["components"].cast<std::uint32_t>();
  v.spacing = d["spacing"].cast<Vec3d>();
  v.origin = d["origin"].cast<Vec3d>();
  for (const auto& [key, value] : d["metadata"].cast<std::vector<std::pair<std::string, std::string>>>())
    brickfmt::set_metadata(v.metadata, key, value);
  return v;
}

namespace {

// The progress callback the builder calls after every slice: at most every 0.1 s
// (and always at the end) it takes the GIL, runs Python's signal handlers (Ctrl-C
// raises KeyboardInterrupt there) and the user's callback (False cancels).
// It holds the callback without owning it (copies of it touch no reference count).
struct ProgressRelay {
  py::handle callback;
  PendingError* pending;
  std::chrono::steady_clock::time_point last{};

  bool operator()(const brickfmt::BuildProgress& p) {
    const auto now = std::chrono::steady_clock::now();
    const bool final = p.assembling || p.slices_done == p.slices_total;
    if (!final && now - last < std::chrono::milliseconds(100)) return true;
    last = now;
    py::gil_scoped_acquire gil;
    if (PyErr_CheckSignals() != 0) {
      pending->error = py::error_already_set();
      return false;
    }
    if (callback.is_none()) return true;
    try {
      py::dict d;
      d["slices_done"] = p.slices_done;
      d["slices_total"] = p.slices_total;
      d["input_bytes_done"] = p.input_bytes_done;
      d["input_bytes_total"] = p.input_bytes_total;
      d["stored_bytes"] = p.stored_bytes;
      d["assembling"] = p.assembling;
      py::object r = callback(d);
      return r.is_none() || py::bool_(r);
    } catch (py::error_already_set& e) {
      pending->error = std::move(e);
      return false;
    }
  }
};

}  // namespace

py::dict run_build(brickfmt::SlabSource& source, brickfmt::BuildOptions opt, const std::string& output,
                   py::object progress, PendingError& pending) {
  opt.progress = ProgressRelay{progress, &pending};  // `progress` outlives the build
  brickfmt::Result<brickfmt::BuildReport> r = brickfmt::internal_error("not built");
  {
    py::gil_scoped_release nogil;
    r = brickfmt::build_file(source, opt, output);
  }
  pending.raise_if_set();  // Ctrl-C, or an exception from the source or the callback
  const brickfmt::BuildReport rep = take(std::move(r));
  py::dict d;
  d["input_bytes"] = rep.input_bytes;
  d["payload_bytes"] = rep.payload_bytes;
  d["file_bytes"] = rep.file_bytes;
  d["bricks"] = rep.bricks;
  d["constant_bricks"] = rep.constant_bricks;
  d["levels"] = rep.description.levels.size();
  d["working_bytes"] = rep.working_bytes;
  d["staged_in_memory"] = rep.staged_in_memory;
  d["spilled_bytes"] = rep.spilled_bytes;
  d["seconds"] = rep.seconds;
  d["memory_budget"] = opt.memory_budget ? opt.memory_budget : brickfmt::default_memory_budget();
  return d;
}

}  // namespace brickpy
