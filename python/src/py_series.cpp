#include "py_series.hpp"

#include <pybind11/stl.h>

#include <cstdio>

#include "brickfmt/series.hpp"
#include "py_errors.hpp"
#include "py_reader.hpp"

namespace py = pybind11;

namespace brickpy {

namespace {

// The manifest as plain values; the (z, y, x) views and the step objects are made in
// python/brickfmt/_series.py. Every check is the library's (read_series_manifest), so
// Python accepts exactly the manifests brick-inspect and brick-view accept.
py::dict read_series(const std::string& path) {
  const brickfmt::SeriesManifest m = take(brickfmt::read_series_manifest(path));
  py::dict d;
  d["version"] = py::make_tuple(m.version_major, m.version_minor);
  d["writer"] = m.writer;
  d["pattern"] = m.pattern;
  d["settings"] = m.settings;
  put_volume_geometry(d, m.volume);
  py::list steps;
  for (const brickfmt::SeriesStep& s : m.steps) {
    char xxh3[17];
    std::snprintf(xxh3, sizeof xxh3, "%016llx", static_cast<unsigned long long>(s.file_xxh3));
    steps.append(py::make_tuple(s.step, s.time, brickfmt::series_step_path(m, s), s.file_bytes, std::string(xxh3)));
  }
  d["steps"] = steps;
  return d;
}

// (step, problem or None) for every step: its file's size and XXH3-64 against the manifest.
py::list verify_series(const std::string& path) {
  const brickfmt::SeriesManifest m = take(brickfmt::read_series_manifest(path));
  std::vector<std::pair<std::int64_t, std::string>> problems;
  {
    py::gil_scoped_release unlocked;  // hashes whole files
    for (const brickfmt::SeriesStep& s : m.steps) {
      const brickfmt::Status st = brickfmt::verify_series_step(m, s);
      problems.emplace_back(s.step, st.is_ok() ? std::string() : st.message());
    }
  }
  py::list out;
  for (const auto& [step, message] : problems)
    out.append(py::make_tuple(step, message.empty() ? py::object(py::none()) : py::object(py::str(message))));
  return out;
}

}  // namespace

void register_series(py::module_& m) {
  m.def("_read_series", &read_series, py::arg("path"));
  m.def("_verify_series", &verify_series, py::arg("path"));
  m.def("_is_series_manifest", &brickfmt::is_series_manifest, py::arg("path"));
}

}  // namespace brickpy
