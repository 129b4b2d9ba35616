// The native part of the `brickfmt` package (python/brickfmt/ is the rest).
#include <pybind11/pybind11.h>

#include "brickfmt/codec.hpp"
#include "brickfmt/format.hpp"
#include "brickfmt/version.hpp"
#include "py_convert.hpp"
#include "py_errors.hpp"
#include "py_reader.hpp"
#include "py_series.hpp"

PYBIND11_MODULE(_brickfmt, m) {
  m.doc() = "brickfmt's native layer: the C++ library's Reader, RebrickedView and build_file";
  brickpy::register_errors(m);
  brickpy::register_reader(m);
  brickpy::register_rebricked_view(m);
  brickpy::register_convert(m);
  brickpy::register_series(m);
  m.attr("library_version") = brickfmt::library_version();
  pybind11::list codecs;  // name by record codec ID, for brick records
  for (unsigned id = 0;; ++id) {
    brickfmt::CodecId c;
    if (id > 255 || !brickfmt::codec_id_from_u8(static_cast<std::uint8_t>(id), &c)) break;
    codecs.append(brickfmt::codec_name(c));
  }
  m.attr("_codec_names") = codecs;
  m.attr("format_version") = pybind11::make_tuple(brickfmt::kFormatVersionMajor, brickfmt::kFormatVersionMinor);
}
