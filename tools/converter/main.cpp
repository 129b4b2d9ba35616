// brick-convert: any supported volume → a verified multiresolution .brick file.
#include <malloc.h>

#include <CLI/CLI.hpp>
#include <cstdio>
#include <iostream>
#include <nlohmann/json.hpp>

#include "brickfmt/builder.hpp"
#include "brickfmt/version.hpp"
#include "cli_common.hpp"
#include "cli_parse.hpp"
#include "metadata_privacy.hpp"
#include "volume_input.hpp"

namespace {

using namespace brickcli;

struct Args {
  std::vector<std::string> inputs;  // one file, or an image stack's slices
  std::string input, output, format;
  std::string variable, dataset;
  std::int64_t time = -1;
  bool rescale = false;
  std::string series;  // DICOM: Series Instance UID or N in the listing
  bool allow_missing_slices = false;
  std::string dims, type, endian, spacing;
  std::uint32_t components = 0;
  std::uint64_t offset = 0;
  bool offset_set = false;
  std::string brick = "64", codec = "lz4", layout = "hilbert", filter = "mean", shuffle = "auto";
  std::uint32_t ghost = 1;
  std::uint64_t seed = 0;
  std::string memory;
  std::string sub_brick_stats = "auto";
  std::uint32_t quantize = 0;
  unsigned threads = 0;
  bool quiet = false, json = false, fsync = false, keep_phi = false;
};

int fail(const brickfmt::Status& s) { return report_failure("brick-convert", s); }

int usage_error(const std::string& m) { return fail(brickfmt::invalid_argument(m)); }

}  // namespace

int main(int argc, char** argv) {
  // Fixed mmap threshold: large buffers go straight back to the OS when freed,
  // so resident memory follows the budget instead of the allocator's history.
  mallopt(M_MMAP_THRESHOLD, 1 << 20);
  Args a;
  CLI::App app{
      "brick-convert: convert a volume (raw, NRRD, MetaImage, NIfTI, netCDF, HDF5, DICOM, image stacks,\n"
      "synthetic) into a bricked, compressed multiresolution .brick file, in one pass over the input\n"
      "with bounded memory."};
  app.footer(
      std::string("\nDefaults were chosen by measurement on CT-like 16-bit data (bench/): lz4 with auto byte-shuffle\n"
                  "compresses at ~1.5 GB/s and decodes at ~6 GB/s per core (zstd:1: 2.3x smaller than raw vs 1.8x,\n"
                  "at ~0.6 GB/s); 64^3 bricks with 1 ghost voxel keep ghost overhead at 10% and suit ray-guided\n"
                  "rendering (dissertation sec. 3.4).\n\n"
                  "Examples:\n"
                  "  brick-convert ct.nrrd -o ct.brick\n"
                  "  brick-convert scan.raw --dims 512,512,300 --type u16 --spacing 0.7,0.7,1.25 -o scan.brick\n"
                  "  brick-convert synth:mandelbulb:1024x1024x1024:u16 -o bulb.brick --codec zstd:1 --memory 512MiB\n"
                  "  brick-convert ocean.nc --variable temp --time 3 -o temp.brick\n"
                  "  brick-convert synth:noise:256x256x256:f32 -o noise.brick --codec zfp:accuracy=1e-3   (lossy)\n"
                  "  brick-convert sim.h5 -o sim.brick --quantize 16 --codec zstd:3                        (lossy)\n"
                  "  brick-convert cells.h5 --dataset /t0/channel1 -o cells.brick\n"
                  "  brick-convert 'slices/img_*.tif' -o stack.brick\n"
                  "  brick-convert /path/to/series/ -o ct.brick --series 2\n\n") +
      kExitCodeHelp);
  app.add_option("input", a.inputs,
                 "input file, or synth:NAME:XxYxZ[:TYPE] (mandelbulb, sphere, ramp, noise, ct); for an image\n"
                 "stack: a directory, a quoted glob ('slices/*.png') or several image files; for DICOM: a\n"
                 "directory, a file, or several files")
      ->required();
  app.add_option("-o,--output", a.output, "output .brick file (written atomically)")->required();
  app.add_option(
      "--format", a.format,
      "input format: raw, nrrd, metaimage, nifti, netcdf, hdf5, dicom, imagestack, synthetic (default: detected)");
  auto* sci = app.add_option_group("netCDF and HDF5 input");
  sci->add_option("--variable", a.variable, "netCDF variable to convert (default: the only 3-D one)");
  sci->add_option("--dataset", a.dataset, "HDF5 dataset path, e.g. /group/volume (default: the only 3-D one)");
  sci->add_option("--time", a.time, "netCDF: time step (index) of a 4-D variable")->check(CLI::NonNegativeNumber);
  sci->add_flag("--rescale", a.rescale,
                "netCDF: apply scale_factor/add_offset, storing float32/float64; DICOM: store stored x slope +\n"
                "intercept (e.g. HU) in the smallest type that holds every such value exactly (default: record them)");
  auto* dicom = app.add_option_group("DICOM input", "a directory (searched recursively), a file, or several files");
  dicom->add_option("--series", a.series,
                    "the series to convert: its Series Instance UID, or N as listed when the input holds several\n"
                    "(default: the largest; the choice is printed as a warning)");
  dicom->add_flag("--allow-missing-slices", a.allow_missing_slices,
                  "convert the series even when a file that may hold one of its slices cannot be read, or its\n"
                  "slice positions show whole slices missing (default: an error; the volume then has the slices\n"
                  "there are, evenly spaced, so positions beyond a gap are off)");
  auto* raw = app.add_option_group("raw input", "for headerless input (and overriding headers)");
  raw->add_option("--dims", a.dims, "X,Y,Z voxels");
  raw->add_option("--type", a.type, "u8 i8 u16 i16 u32 i32 u64 i64 f32 f64 (or uint16, float32, ...)");
  raw->add_option("--components", a.components, "components per voxel, 1..4 (default 1)");
  raw->add_option("--endian", a.endian, "little|big (default little)");
  raw->add_option("--offset", a.offset, "header bytes to skip (default 0)")->each([&](const std::string&) {
    a.offset_set = true;
  });
  raw->add_option("--spacing", a.spacing, "X,Y,Z voxel spacing (default 1,1,1, or the header's)");
  app.add_option("--brick", a.brick, "inner brick size: N or X,Y,Z (default 64)");
  app.add_option("--ghost", a.ghost, "ghost voxels on each side, 0..4 (default 1)");
  app.add_option(
      "--codec", a.codec,
      "none | lz4 | lz4hc[:1-12] | zstd[:1-22] | bzip2[:1-9] (default lz4), or, lossy and for float32/float64\n"
      "only, zfp:accuracy=TOL: zfp's fixed-accuracy mode, every decoded voxel within TOL of the original\n"
      "(bricks with NaN/Inf, or that zfp cannot hold within TOL, are stored exactly with lz4)");
  app.add_option(
      "--quantize", a.quantize,
      "8 | 16: lossy, float32/float64 only: each brick as 8- or 16-bit codes with its own scale and offset\n"
      "(error at most scale/2, scale = brick range / 255 or 65535), then --codec (lossless, e.g. zstd); bricks\n"
      "with NaN/Inf are stored exactly. Lossy files record their error bound (brick-inspect shows it)");
  app.add_option("--shuffle", a.shuffle,
                 "byte shuffle before the codec: auto|on|off (default auto: per brick, when it helps)");
  app.add_option("--layout", a.layout, "brick order on disk: scanline|morton|hilbert|random (default hilbert)");
  app.add_option("--seed", a.seed, "seed for --layout random (default 0)");
  app.add_option("--filter", a.filter, "downsampling: mean|median|min|max|mode|nearest (default mean, exact)");
  app.add_option(
      "--sub-brick-stats", a.sub_brick_stats,
      "store min/max of smaller bricks for rebricked views: none, auto (32^3 with this file's ghost when the\n"
      "brick is larger; none for lossy files), or a list like 16,32 or 16:2,32 (size[:ghost], ghost defaults\n"
      "to --ghost)");
  app.add_option("--memory", a.memory, "memory budget, e.g. 512MiB, 2GiB (default: min(2 GiB, RAM/4))");
  app.add_option("--threads", a.threads, "worker threads (default: all cores)");
  app.add_flag("--keep-phi", a.keep_phi,
               "keep header text that may identify a patient (names, IDs, dates, descriptions, file name)");
  app.add_flag("--fsync", a.fsync, "fsync the file before renaming it into place");
  app.add_flag("-q,--quiet", a.quiet, "no progress or summary");
  app.add_flag("--json", a.json, "print the result as one JSON object on stdout");
  app.set_version_flag("--version", version_string());
  if (auto stop = parse_command_line(app, argc, argv)) return *stop;

  brickconv::ImportOptions io;
  a.input = a.inputs.front();
  io.more_inputs.assign(a.inputs.begin() + 1, a.inputs.end());
  if (!a.variable.empty()) io.variable = a.variable;
  if (!a.dataset.empty()) io.dataset = a.dataset;
  if (a.time >= 0) io.time_index = static_cast<std::uint64_t>(a.time);
  io.rescale = a.rescale;
  io.series = a.series;
  io.allow_missing_slices = a.allow_missing_slices;
  if (!a.dims.empty()) {
    io.dims = parse_vec3u(a.dims, false);
    if (!io.dims) return usage_error("--dims must be X,Y,Z, got '" + a.dims + "'");
  }
  if (!a.type.empty()) {
    io.type = brickfmt::parse_voxel_type(a.type);
    if (!io.type) return usage_error("unknown --type '" + a.type + "'");
  }
  if (a.components != 0) io.components = a.components;
  io.threads = a.threads;
  if (!a.endian.empty()) {
    if (a.endian != "little" && a.endian != "big") return usage_error("--endian must be little or big");
    io.big_endian = a.endian == "big";
  }
  if (a.offset_set) io.offset = a.offset;
  if (!a.spacing.empty()) {
    io.spacing = parse_vec3d(a.spacing, true);
    if (!io.spacing) return usage_error("--spacing must be X,Y,Z, got '" + a.spacing + "'");
  }

  brickfmt::BuildOptions opt;
  auto brick = parse_vec3u(a.brick, true);
  if (!brick) return usage_error("--brick must be N or X,Y,Z, got '" + a.brick + "'");
  opt.brick_inner = *brick;
  opt.ghost = a.ghost;
  auto codec = brickfmt::parse_codec_spec(a.codec);
  if (!codec) return fail(codec.status());
  opt.codec = *codec;
  if (a.shuffle == "auto")
    opt.shuffle = brickfmt::ShuffleMode::kAuto;
  else if (a.shuffle == "on")
    opt.shuffle = brickfmt::ShuffleMode::kOn;
  else if (a.shuffle == "off")
    opt.shuffle = brickfmt::ShuffleMode::kOff;
  else
    return usage_error("--shuffle must be auto, on or off");
  auto layout = brickfmt::parse_layout(a.layout);
  if (!layout) return usage_error("--layout must be scanline, morton, hilbert or random");
  opt.layout = *layout;
  opt.layout_seed = a.seed;
  auto filter = brickfmt::parse_filter(a.filter);
  if (!filter) return usage_error("--filter must be mean, median, min, max, mode or nearest");
  opt.filter = *filter;
  if (!a.memory.empty()) {
    auto m = parse_size(a.memory);
    if (!m || *m == 0) return usage_error("--memory must be a size like 512MiB or 2GiB, got '" + a.memory + "'");
    opt.memory_budget = *m;
  }
  opt.threads = a.threads;
  opt.fsync = a.fsync;
  opt.quantize_bits = a.quantize;
  const bool lossy = opt.codec.id == brickfmt::CodecId::kZfp || opt.quantize_bits != 0;
  if (a.sub_brick_stats == "auto" && lossy) {
    // Sub-brick tables would describe the lossless values; lossy files have none.
  } else if (a.sub_brick_stats == "auto") {
    // Measured on 1 GiB of CT-like u16 with lz4 on one thread: one 32^3 table costs
    // ~7% CPU (0.2 s of 2.8 s user) and 0.06% of the file (16,32: ~40% CPU), and lets
    // a renderer skip empty space at 32^3 granularity without decoding.
    if (opt.brick_inner[0] > 32 || opt.brick_inner[1] > 32 || opt.brick_inner[2] > 32) {
      brickfmt::SubBrickShape s;
      for (int i = 0; i < 3; ++i) s.inner[i] = std::min<std::uint64_t>(32, opt.brick_inner[i]);
      s.ghost = opt.ghost;
      opt.sub_brick_stats.push_back(s);
    }
  } else if (a.sub_brick_stats != "none") {
    std::string list = a.sub_brick_stats + ",";
    for (std::size_t start = 0, comma; (comma = list.find(',', start)) != std::string::npos; start = comma + 1) {
      const std::string item = list.substr(start, comma - start);
      const std::size_t colon = item.find(':');
      const std::string size = item.substr(0, colon);
      const std::string ghost = colon == std::string::npos ? "" : item.substr(colon + 1);
      auto n = parse_size(size);
      auto g = ghost.empty() ? std::optional<std::uint64_t>(opt.ghost) : parse_size(ghost);
      if (size.empty() || !n || *n == 0 || !g || size.find_first_not_of("0123456789") != std::string::npos ||
          ghost.find_first_not_of("0123456789") != std::string::npos) {
        return usage_error("--sub-brick-stats wants none, auto or sizes like 16,32 or 16:2, got '" + a.sub_brick_stats +
                           "'");
      }
      opt.sub_brick_stats.push_back({{*n, *n, *n}, static_cast<std::uint32_t>(*g)});
    }
  }

  auto input = brickconv::open_volume(a.input, a.format, io);
  if (!input) return fail(input.status());
  brickconv::VolumeInput& importer = **input;
  const std::vector<std::string> warnings = importer.warnings();
  for (const auto& w : warnings) std::fprintf(stderr, "brick-convert: warning: %s\n", w.c_str());
  brickconv::PrivacyFilteredSource filtered(importer);
  brickfmt::SlabSource& src = a.keep_phi ? static_cast<brickfmt::SlabSource&>(importer) : filtered;
  const brickfmt::VolumeDesc& desc = src.describe();

  // The settings, not the command line: paths can identify a patient.
  opt.extra_metadata = {
      {"converter", std::string("brick-convert ") + brickfmt::library_version()},
      {"converter_settings", "brick=" + a.brick + " ghost=" + std::to_string(a.ghost) +
                                 " codec=" + brickfmt::to_string(opt.codec) + " shuffle=" + a.shuffle +
                                 " layout=" + a.layout + " filter=" + a.filter +
                                 (opt.quantize_bits ? " quantize=" + std::to_string(opt.quantize_bits) : "")}};
  if (!a.keep_phi && filtered.withheld() > 0) {
    opt.extra_metadata.emplace_back(
        "withheld_metadata", std::to_string(filtered.withheld()) +
                                 " source field(s) that may identify a patient (convert with --keep-phi to keep them)");
  }

  install_interrupt_handler();
  ProgressLine progress(!a.quiet && !a.json);
  opt.progress = [&](const brickfmt::BuildProgress& p) {
    if (interrupted()) return false;
    const double f = p.slices_total ? static_cast<double>(p.slices_done) / static_cast<double>(p.slices_total) : 1.0;
    progress.update(f, p.input_bytes_done,
                    p.assembling ? "writing file"
                                 : "slice " + std::to_string(p.slices_done) + "/" + std::to_string(p.slices_total));
    return true;
  };
  const std::uint64_t budget = opt.memory_budget ? opt.memory_budget : brickfmt::default_memory_budget();
  if (!a.quiet && !a.json) {
    std::fprintf(stderr, "%s: %llux%llux%llu %s x%u (%s), %s; memory budget %s (working buffers %s)\n", a.input.c_str(),
                 (unsigned long long)desc.dims[0], (unsigned long long)desc.dims[1], (unsigned long long)desc.dims[2],
                 brickfmt::voxel_type_name(desc.type), desc.components, std::string(importer.format_name()).c_str(),
                 format_bytes(brickfmt::product(desc.dims) * desc.voxel_bytes()).c_str(), format_bytes(budget).c_str(),
                 format_bytes(brickfmt::estimate_build_memory(desc, opt)).c_str());
  }
  auto report = brickfmt::build_file(src, opt, a.output);
  progress.finish();
  if (!report) {
    if (report.status().code() == brickfmt::ErrorCode::kCancelled && interrupted()) {
      std::fprintf(stderr, "brick-convert: interrupted; %s was not written\n", a.output.c_str());
      return kExitCancelled;
    }
    return fail(report.status());
  }
  const auto& r = *report;
  if (a.json) {
    nlohmann::json j;
    j["output"] = a.output;
    j["input_bytes"] = r.input_bytes;
    j["file_bytes"] = r.file_bytes;
    j["payload_bytes"] = r.payload_bytes;
    j["compression_ratio"] = r.file_bytes ? double(r.input_bytes) / double(r.file_bytes) : 0.0;
    j["levels"] = r.description.levels.size();
    j["bricks"] = r.bricks;
    j["constant_bricks"] = r.constant_bricks;
    j["seconds"] = r.seconds;
    j["input_mb_per_s"] = r.seconds > 0 ? double(r.input_bytes) / 1e6 / r.seconds : 0.0;
    j["working_bytes"] = r.working_bytes;
    j["staged_in_memory_bytes"] = r.staged_in_memory;
    j["spilled_bytes"] = r.spilled_bytes;
    j["warnings"] = warnings;
    std::cout << j.dump(2, ' ', false, nlohmann::json::error_handler_t::replace) << "\n";
  } else if (!a.quiet) {
    std::fprintf(stderr,
                 "wrote %s: %s (ratio %.2f), %zu levels, %llu bricks (%llu constant), %.2f s, %.0f MB/s; staged %s in "
                 "memory, %s spilled\n",
                 a.output.c_str(), format_bytes(r.file_bytes).c_str(),
                 r.file_bytes ? double(r.input_bytes) / double(r.file_bytes) : 0.0, r.description.levels.size(),
                 (unsigned long long)r.bricks, (unsigned long long)r.constant_bricks, r.seconds,
                 r.seconds > 0 ? double(r.input_bytes) / 1e6 / r.seconds : 0.0,
                 format_bytes(r.staged_in_memory).c_str(), format_bytes(r.spilled_bytes).c_str());
  }
  return kExitOk;
}
