// DICOM series through GDCM. open_dicom reads every file's header (never its
// pixels), groups the files by Series Instance UID, picks one series, checks it
// is one volume (same pixel layout, one orientation, distinct positions), and
// orders its slices by Image Position (Patient) along the slice normal; the
// slices are then read by dicom_input.cpp. Third-party exceptions stop there.
//
// A CT or MR with a slice left out is not the patient's anatomy: a series
// that a file the importer could not read may belong to, or whose positions
// show whole slices missing, is an error unless ImportOptions::
// allow_missing_slices (brick-convert --allow-missing-slices) says to convert
// what there is. Unevenly spaced slices that leave none out stay a warning
// (the data are all there; spacing is recorded as the median step).
#include <algorithm>
#include <cstring>
#include <memory>

#include "dicom_input.hpp"
#include "dicom_series.hpp"
#include "importer_common.hpp"
#include "importers.hpp"

namespace brickconv {
namespace {

using brickfmt::Status;
using brickfmt::VoxelType;
using namespace detail;

constexpr const char* kDicomDirClass = "1.2.840.10008.1.3.10";
constexpr const char* kAllowHint = "; give --allow-missing-slices to convert the series without it";

// The pixel layout the importer reads, or why not.
Status check_pixel_format(const DicomObject& o, VoxelType& type) {
  const std::string where = "'" + o.path + "': ";
  if (o.bits_allocated != 8 && o.bits_allocated != 16 && o.bits_allocated != 32)
    return brickfmt::unsupported(where + "Bits Allocated " + std::to_string(o.bits_allocated) +
                                 "; only 8, 16 and 32 are supported");
  if (o.bits_stored < 1 || o.bits_stored > o.bits_allocated || o.high_bit + 1 < o.bits_stored ||
      o.high_bit >= o.bits_allocated)
    return brickfmt::corrupt(where + "Bits Stored " + std::to_string(o.bits_stored) + " and High Bit " +
                             std::to_string(o.high_bit) + " do not fit in Bits Allocated " +
                             std::to_string(o.bits_allocated));
  if (o.samples != 1 && o.samples != 3)
    return brickfmt::unsupported(where + "Samples per Pixel " + std::to_string(o.samples) + "; 1 or 3 are supported");
  static constexpr std::string_view kMono[] = {"MONOCHROME1", "MONOCHROME2", "PALETTE COLOR"};
  const bool mono_ok = std::find(std::begin(kMono), std::end(kMono), o.photometric) != std::end(kMono);
  const bool colour_ok = o.photometric == "RGB" || (!o.native && o.photometric.starts_with("YBR_"));
  if (o.samples == 1 ? !mono_ok : !colour_ok)
    return brickfmt::unsupported(where + "Photometric Interpretation '" + o.photometric + "' with " +
                                 std::to_string(o.samples) +
                                 " sample(s) per pixel is not supported (MONOCHROME1/2, "
                                 "PALETTE COLOR, RGB are; convert with: gdcmconv --raw)");
  if (!o.decodable)
    return brickfmt::unsupported(where + "transfer syntax " + o.transfer_syntax + " (" + o.transfer_syntax_name +
                                 ") is not one GDCM decodes here");
  const bool wide = o.bits_allocated == 32;
  type = o.bits_allocated == 8 ? (o.is_signed ? VoxelType::kI8 : VoxelType::kU8)
         : wide                ? (o.is_signed ? VoxelType::kI32 : VoxelType::kU32)
                               : (o.is_signed ? VoxelType::kI16 : VoxelType::kU16);
  return Status::ok();
}

bool has_dicom_magic(const InputFiles& files, const std::string& path) {
  auto source = files.open(path);
  if (!source) return false;
  auto head = read_head(**source, 132);
  return head && head->size() == 132 && head->compare(128, 4, "DICM") == 0;
}

// The series, listed, for the messages that offer another one.
std::string list_series(const std::vector<DicomSeries>& series) {
  std::string list;
  for (std::size_t i = 0; i < series.size(); ++i) list += "\n  " + describe_series(series[i], i);
  return list;
}

// The series chosen, and how it was chosen.
struct Selection {
  std::vector<DicomSeries> series;
  std::size_t chosen = 0;
  std::string text;  // "2 of 3 (--series)"
  const DicomSeries& series_chosen() const { return series[chosen]; }
  // A refusal of the chosen series, naming the others there are.
  Status refuse(const Status& st) const {
    if (series.size() < 2) return st;
    return Status(st.code(), st.message() + "; converting series " + describe_series(series[chosen], chosen) + " of " +
                                 std::to_string(series.size()) +
                                 " (choose another with --series UID|N):" + list_series(series));
  }
};

brickfmt::Result<Selection> select(const std::vector<DicomObject>& objects, const ImportOptions& options,
                                   const std::string& where, std::vector<std::string>& warnings) {
  Selection sel;
  sel.series = group_series(objects);
  BRICKFMT_ASSIGN_OR_RETURN(sel.chosen, select_series(sel.series, options.series, where));
  sel.text = std::to_string(sel.chosen + 1) + " of " + std::to_string(sel.series.size());
  if (sel.series.size() > 1) {
    sel.text += options.series.empty() ? " (the largest; choose another with --series)" : " (--series)";
    warnings.push_back("the input holds " + std::to_string(sel.series.size()) + " series; converting " +
                       describe_series(sel.series_chosen(), sel.chosen) +
                       (options.series.empty() ? ", the largest" : "") +
                       " (choose with --series UID|N):" + list_series(sel.series));
  }
  return sel;
}

// Damaged files that are (or may be) slices of the chosen series: an error
// unless missing slices are allowed; others (another series, a DICOMDIR) are
// skipped with a warning, as are these when allowed.
Status account_for_damaged(const std::vector<DamagedFile>& damaged, const DicomSeries& s, bool allow,
                           std::vector<std::string>& warnings) {
  std::vector<std::string> skipped, refused;
  for (const DamagedFile& d : damaged) {
    const bool other = d.identity.media_storage_sop_class == kDicomDirClass ||
                       (!d.identity.series_uid.empty() && d.identity.series_uid != s.uid);
    if (other || allow) {
      skipped.push_back(d.why);
    } else {
      // d.why names the file too; say it once.
      const std::string named = "'" + d.path + "': ";
      const std::string why = d.why.starts_with(named) ? d.why.substr(named.size()) : d.why;
      refused.push_back("'" + d.path + "' " +
                        (d.identity.series_uid.empty() ? "(its series cannot be told)" : "(of this series)") + ": " +
                        why);
    }
  }
  if (!refused.empty()) {
    std::string list;
    for (std::size_t i = 0; i < refused.size() && i < 8; ++i) list += (i ? "; " : "") + refused[i];
    if (refused.size() > 8) list += "; and " + std::to_string(refused.size() - 8) + " more";
    return brickfmt::corrupt(std::to_string(refused.size()) + " file(s) that may hold slices of series " +
                             (s.uid.empty() ? std::string("(no UID)") : s.uid) + " cannot be read: " + list +
                             kAllowHint);
  }
  for (std::size_t i = 0; i < skipped.size() && i < 8; ++i)
    warnings.push_back("skipped a damaged or unsupported file: " + skipped[i]);
  if (skipped.size() > 8)
    warnings.push_back("skipped " + std::to_string(skipped.size() - 8) + " more damaged or unsupported files");
  return Status::ok();
}

// Every object of the series has a pixel layout the importer reads, the same
// as the others'; with missing slices allowed, objects whose pixel data cannot
// be read (truncated, ...) are left out with a warning instead of refused.
Status check_series(const std::string& where, const std::vector<DicomObject>& objects, DicomSeries& s, bool allow,
                    VoxelType& stored, std::vector<std::string>& warnings) {
  if (allow) {
    std::vector<std::size_t> kept;
    for (std::size_t i : s.objects) {
      if (objects[i].defect.empty()) {
        kept.push_back(i);
        continue;
      }
      warnings.push_back("skipped '" + objects[i].path + "' (--allow-missing-slices): " + objects[i].defect);
      s.frames -= objects[i].frames;
    }
    if (kept.empty()) return brickfmt::corrupt("no file of series " + s.uid + " has readable pixel data");
    s.objects = std::move(kept);
  }
  for (std::size_t i : s.objects) BRICKFMT_RETURN_IF_ERROR(check_pixel_format(objects[i], stored));
  BRICKFMT_RETURN_IF_ERROR(check_series_consistency(objects, s));
  if (s.frames > brickfmt::kMaxAxisExtent)
    return brickfmt::unsupported(where + std::to_string(s.frames) + " slices exceed the limit " +
                                 std::to_string(brickfmt::kMaxAxisExtent));
  return Status::ok();
}

// The slices in position order; whole slices missing between them are an
// error unless allowed.
brickfmt::Result<SliceStack> stack_slices(const std::vector<DicomObject>& objects, const DicomSeries& s, bool allow) {
  BRICKFMT_ASSIGN_OR_RETURN(SliceStack stack, order_slices(objects, s));
  if (stack.missing_slices > 0 && !allow)
    return brickfmt::corrupt("series " + (s.uid.empty() ? std::string("(no UID)") : s.uid) +
                             ": its slice positions show about " + std::to_string(stack.missing_slices) +
                             " missing slice(s): " + stack.gaps +
                             "; give --allow-missing-slices to convert it anyway (stored with even spacing, so "
                             "positions beyond a gap are off)");
  return stack;
}

// Stored x slope + intercept, per slice, planned over the whole stack.
brickfmt::Result<RescalePlan> plan_series_rescale(const std::vector<DicomObject>& objects, const DicomObject& first,
                                                  const SliceStack& stack, VoxelType stored, bool requested,
                                                  std::vector<double>& slopes, std::vector<double>& intercepts,
                                                  std::vector<std::string>& warnings) {
  for (const SliceRef& r : stack.slices) {
    slopes.push_back(objects[r.object].slopes[r.frame]);
    intercepts.push_back(objects[r.object].intercepts[r.frame]);
  }
  BRICKFMT_ASSIGN_OR_RETURN(RescalePlan plan, plan_rescale(stored, first.bits_stored, slopes, intercepts,
                                                           requested && first.samples == 1, "'" + first.path + "': "));
  if (plan.varies && first.samples == 1)
    warnings.push_back(
        "Rescale Slope/Intercept differ between slices, so physical values are stored (as with "
        "--rescale): " +
        plan.note);
  return plan;
}

// What the series is: its first slice's attributes, the grid, and the value rescale.
void record_series(const std::string& path, const Selection& sel, const std::vector<DicomObject>& objects,
                   const SliceStack& stack, VoxelType stored, const RescalePlan& plan,
                   const std::vector<double>& slopes, const std::vector<double>& intercepts, brickfmt::VolumeDesc& desc,
                   std::vector<std::string>& warnings) {
  const DicomSeries& s = sel.series_chosen();
  const std::string& selection = sel.text;
  const DicomObject& first = objects[s.objects.front()];
  auto& md = desc.metadata;
  auto set = [&](const std::string& k, std::string v) { brickfmt::set_metadata(md, k, std::move(v)); };
  set("source_format", "dicom");
  std::string named = path;  // a directory's name, without the trailing '/'
  while (named.size() > 1 && named.back() == '/') named.pop_back();
  set("source_file", base_name(named));
  const DicomObject& z0 = objects[stack.slices.front().object];  // the first slice's object speaks for the series
  for (const auto& kv : z0.attributes) set(kv.first, kv.second);
  set("dicom.transfer_syntax", z0.transfer_syntax_name);
  set("dicom.series_selected", selection);
  set("dicom.slices", std::to_string(stack.slices.size()));
  set("dicom.files", std::to_string(s.objects.size()));
  if (stored != VoxelType::kU8 && stored != VoxelType::kI8)
    set("original_byte_order", z0.native ? (z0.big_endian ? "big" : "little") : "little");
  set("spatial_units", "mm");
  set("space", "LPS");
  if (stack.has_orientation) set("direction", format_direction(stack.axes));
  set("slice_spacing_source", stack.spacing_source);
  if (!stack.gaps.empty()) set("slice_spacing_warning", stack.gaps);
  const double slope0 = slopes.front(), intercept0 = intercepts.front();
  set("dicom.RescaleSlope", format_double(slope0));
  set("dicom.RescaleIntercept", format_double(intercept0));
  if (!z0.rescale_type.empty()) set("dicom.RescaleType", z0.rescale_type);
  std::string units = z0.rescale_type;
  if (units.empty() || units == "US") units = z0.modality == "CT" ? "HU" : "";
  if (z0.modality == "RTDOSE") {
    const std::string* du = brickfmt::find_metadata(z0.attributes, "dicom.DoseUnits");
    units = du ? (*du == "GY" ? "Gy" : *du) : units;
  }
  if (plan.apply) {
    set("rescale_applied", "stored x slope + intercept, per slice" +
                               std::string(plan.varies ? " (they differ between slices)" : "") + "; stored as " +
                               plan.note);
    if (!units.empty()) set("units", units);
  } else if (first.samples == 1 && !(slope0 == 1 && intercept0 == 0)) {
    set("rescale_slope", format_double(slope0));
    set("rescale_intercept", format_double(intercept0));
    if (!units.empty()) set("units", units);
  }
  if (first.photometric == "PALETTE COLOR")
    warnings.push_back("'" + first.path +
                       "': PALETTE COLOR: the palette indices are stored; the palette is not applied");
  if (z0.lossy) {
    set("lossy_compression", "yes: the source pixel data were compressed lossily (" + z0.transfer_syntax_name + ")");
    warnings.push_back("the source pixel data were compressed lossily (" + z0.transfer_syntax_name +
                       "): the values are the decoded ones, not the original acquisition's");
  }
}

}  // namespace

bool probe_dicom(const InputFiles& files, const std::string& path, std::span<const std::byte> head) {
  if (files.kind(path) == EntryKind::kDirectory) {
    // A few files are enough to tell a DICOM directory (DICOMDIR sits at the top).
    auto listed = files.list(path, /*recursive=*/true, 63);
    if (!listed) return false;
    for (const std::string& p : *listed) {
      if (ends_with_ci(p, ".dcm") || ends_with_ci(p, ".dicom") || has_dicom_magic(files, p)) return true;
    }
    return false;
  }
  if (head.empty()) return false;  // a plain file is probed by its head
  if (head.size() >= 132 && std::memcmp(head.data() + 128, "DICM", 4) == 0) return true;
  return ends_with_ci(path, ".dcm") || ends_with_ci(path, ".dicom");
}

OpenResult open_dicom(const FilesPtr& files, const std::string& path, const ImportOptions& options) {
  const std::string where = "DICOM input '" + path + "': ";
  BRICKFMT_ASSIGN_OR_RETURN(std::vector<InputFile> inputs, collect_files(*files, path, options));
  if (inputs.empty()) return brickfmt::corrupt(where + "no files found");
  BRICKFMT_ASSIGN_OR_RETURN(ScannedFiles scan, scan_files(*files, inputs));
  if (scan.objects.empty())
    return brickfmt::corrupt(where + "no DICOM image files among " + std::to_string(inputs.size()) + " file(s) (" +
                             std::to_string(scan.not_dicom) + " not DICOM, " + std::to_string(scan.no_pixels) +
                             " DICOM without pixel data, " + std::to_string(scan.damaged.size()) + " malformed" +
                             (scan.damaged.empty() ? std::string() : ": " + scan.damaged.front().why) + ")");
  std::vector<std::string> series_warnings;
  BRICKFMT_ASSIGN_OR_RETURN(Selection sel, select(scan.objects, options, where, series_warnings));
  DicomSeries& s = sel.series[sel.chosen];
  const bool allow = options.allow_missing_slices;
  std::vector<std::string> warnings;
  if (Status st = account_for_damaged(scan.damaged, s, allow, warnings); !st) return sel.refuse(st);
  if (scan.not_dicom + scan.no_pixels > 0)
    warnings.push_back("skipped " + std::to_string(scan.not_dicom + scan.no_pixels) + " of " +
                       std::to_string(inputs.size()) + " files: " + std::to_string(scan.not_dicom) + " not DICOM, " +
                       std::to_string(scan.no_pixels) + " DICOM without pixel data (e.g. '" + scan.skipped_example +
                       "')");
  warnings.insert(warnings.end(), series_warnings.begin(), series_warnings.end());

  VoxelType stored = VoxelType::kU8;
  if (Status st = check_series(where, scan.objects, s, allow, stored, warnings); !st) return sel.refuse(st);
  auto ordered = stack_slices(scan.objects, s, allow);
  if (!ordered) return sel.refuse(ordered.status());
  SliceStack stack = std::move(*ordered);
  for (std::size_t i : s.objects)
    warnings.insert(warnings.end(), scan.objects[i].notes.begin(), scan.objects[i].notes.end());
  warnings.insert(warnings.end(), stack.warnings.begin(), stack.warnings.end());
  const DicomObject& first = scan.objects[s.objects.front()];
  std::vector<double> slopes, intercepts;
  BRICKFMT_ASSIGN_OR_RETURN(RescalePlan plan, plan_series_rescale(scan.objects, first, stack, stored, options.rescale,
                                                                  slopes, intercepts, warnings));

  brickfmt::VolumeDesc desc;
  desc.dims = {first.columns, first.rows, stack.slices.size()};
  desc.type = plan.apply ? plan.out_type : stored;
  desc.components = first.samples;
  desc.spacing = stack.spacing;
  desc.origin = stack.origin;
  BRICKFMT_RETURN_IF_ERROR(check_volume_size(path, desc.dims, desc.voxel_bytes()));
  record_series(path, sel, scan.objects, stack, stored, plan, slopes, intercepts, desc, warnings);
  if (inputs.size() == 1 && first.frames == 1 && options.more_inputs.empty())
    warnings.push_back("'" + path + "' is a single slice; to convert its whole series, give its directory");
  sanitize_geometry(desc);
  BRICKFMT_RETURN_IF_ERROR(apply_header_options(path, options, desc));
  return make_dicom_input(files, std::move(desc), std::move(scan.objects), std::move(stack.slices), stored, plan,
                          std::move(warnings));
}

}  // namespace brickconv
