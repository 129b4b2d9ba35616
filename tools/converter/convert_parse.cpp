// brick-convert's command line: CLI11 options into Args (the text as given), then Args
// into a ConvertCommand (parsed values, one clear message for a bad one).
#include <CLI/CLI.hpp>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "cli_common.hpp"
#include "cli_parse.hpp"
#include "convert_command.hpp"

namespace brickconv {
namespace {

using namespace brickcli;

struct Args {
  std::vector<std::string> inputs;  // one file, or an image stack's slices
  std::string input, output, format;
  std::string variable, dataset;
  std::int64_t time = -1;
  bool rescale = false;
  std::string series;  // DICOM: Series Instance UID or N in the listing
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

int usage_error(const std::string& m) { return report_failure("brick-convert", brickfmt::invalid_argument(m)); }

// Sets up every option of the command line on `app`, bound to `a`.
void add_options(CLI::App& app, Args& a) {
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
}

// --sub-brick-stats: none, auto (unset: the library's rule), or size[:ghost],...
std::optional<std::string> parse_sub_brick_stats(const Args& a, brickfmt::BuildOptions* opt) {
  if (a.sub_brick_stats == "auto") return std::nullopt;
  opt->sub_brick_stats.emplace();
  if (a.sub_brick_stats == "none") return std::nullopt;
  std::string list = a.sub_brick_stats + ",";
  for (std::size_t start = 0, comma; (comma = list.find(',', start)) != std::string::npos; start = comma + 1) {
    const std::string item = list.substr(start, comma - start);
    const std::size_t colon = item.find(':');
    const std::string size = item.substr(0, colon);
    const std::string ghost = colon == std::string::npos ? "" : item.substr(colon + 1);
    auto n = parse_size(size);
    auto g = ghost.empty() ? std::optional<std::uint64_t>(opt->ghost) : parse_size(ghost);
    if (size.empty() || !n || *n == 0 || !g || size.find_first_not_of("0123456789") != std::string::npos ||
        ghost.find_first_not_of("0123456789") != std::string::npos) {
      return "--sub-brick-stats wants none, auto or sizes like 16,32 or 16:2, got '" + a.sub_brick_stats + "'";
    }
    opt->sub_brick_stats->push_back({{*n, *n, *n}, static_cast<std::uint32_t>(*g)});
  }
  return std::nullopt;
}

// The input side: what the importers need to know. A message for a bad value.
std::optional<std::string> parse_import(const Args& a, ImportOptions* io) {
  io->more_inputs.assign(a.inputs.begin() + 1, a.inputs.end());
  if (!a.variable.empty()) io->variable = a.variable;
  if (!a.dataset.empty()) io->dataset = a.dataset;
  if (a.time >= 0) io->time_index = static_cast<std::uint64_t>(a.time);
  io->rescale = a.rescale;
  io->series = a.series;
  if (!a.dims.empty()) {
    io->dims = parse_vec3u(a.dims, false);
    if (!io->dims) return "--dims must be X,Y,Z, got '" + a.dims + "'";
  }
  if (!a.type.empty()) {
    io->type = brickfmt::parse_voxel_type(a.type);
    if (!io->type) return "unknown --type '" + a.type + "'";
  }
  if (a.components != 0) io->components = a.components;
  io->threads = a.threads;
  if (!a.endian.empty()) {
    if (a.endian != "little" && a.endian != "big") return std::string("--endian must be little or big");
    io->big_endian = a.endian == "big";
  }
  if (a.offset_set) io->offset = a.offset;
  if (!a.spacing.empty()) {
    io->spacing = parse_vec3d(a.spacing, true);
    if (!io->spacing) return "--spacing must be X,Y,Z, got '" + a.spacing + "'";
  }
  return std::nullopt;
}

// The build side. --codec's own message is the library's (it lists the accepted forms).
std::variant<brickfmt::BuildOptions, brickfmt::Status> parse_build(const Args& a) {
  auto usage = [](std::string m) { return brickfmt::invalid_argument(std::move(m)); };
  brickfmt::BuildOptions opt;
  auto brick = parse_vec3u(a.brick, true);
  if (!brick) return usage("--brick must be N or X,Y,Z, got '" + a.brick + "'");
  opt.brick_inner = *brick;
  opt.ghost = a.ghost;
  auto codec = brickfmt::parse_codec_spec(a.codec);
  if (!codec) return codec.status();
  auto shuffle = brickfmt::parse_shuffle_mode(a.shuffle);
  if (!shuffle) return usage("--shuffle must be auto, on or off");
  opt.chain = brickfmt::make_codec_chain(*codec, *shuffle, a.quantize);
  auto layout = brickfmt::parse_layout(a.layout);
  if (!layout) return usage("--layout must be scanline, morton, hilbert or random");
  opt.layout = *layout;
  opt.layout_seed = a.seed;
  auto downsample = brickfmt::parse_downsample_filter(a.filter);
  if (!downsample) return usage("--filter must be mean, median, min, max, mode or nearest");
  opt.downsample = *downsample;
  if (!a.memory.empty()) {
    auto m = parse_size(a.memory);
    if (!m || *m == 0) return usage("--memory must be a size like 512MiB or 2GiB, got '" + a.memory + "'");
    opt.memory_budget = *m;
  }
  opt.threads = a.threads;
  opt.fsync = a.fsync;
  if (auto bad = parse_sub_brick_stats(a, &opt)) return usage(*bad);
  return opt;
}

}  // namespace

std::variant<ConvertCommand, int> parse_convert_command(int argc, char** argv) {
  Args a;
  CLI::App app{
      "brick-convert: convert a volume (raw, NRRD, MetaImage, NIfTI, netCDF, HDF5, DICOM, image stacks,\n"
      "synthetic) into a bricked, compressed multiresolution .brick file, in one pass over the input\n"
      "with bounded memory."};
  add_options(app, a);
  if (auto stop = parse_command_line(app, argc, argv)) return *stop;

  ConvertCommand c;
  c.input = a.inputs.front();
  c.output = a.output;
  c.format = a.format;
  c.keep_phi = a.keep_phi;
  c.quiet = a.quiet;
  c.json = a.json;
  if (auto bad = parse_import(a, &c.import)) return usage_error(*bad);
  auto build = parse_build(a);
  if (const auto* bad = std::get_if<brickfmt::Status>(&build)) return report_failure("brick-convert", *bad);
  c.build = std::get<brickfmt::BuildOptions>(std::move(build));
  c.settings = "brick=" + a.brick + " ghost=" + std::to_string(a.ghost) +
               " codec=" + brickfmt::to_string(c.build.chain.codec) + " shuffle=" + a.shuffle + " layout=" + a.layout +
               " filter=" + a.filter + (a.quantize ? " quantize=" + std::to_string(a.quantize) : "");
  return c;
}

}  // namespace brickconv
