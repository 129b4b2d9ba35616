// Series grouping and choice, slice order and grid, and the rescale plan of
// the DICOM importer: plain geometry and arithmetic on parsed headers (no GDCM).
#include "dicom_series.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>

#include "importer_common.hpp"

namespace brickconv::detail {

using brickfmt::Result;
using brickfmt::Status;
using brickfmt::VoxelType;

namespace {

using V3 = std::array<double, 3>;

V3 sub(const V3& a, const V3& b) { return {a[0] - b[0], a[1] - b[1], a[2] - b[2]}; }
double dot(const V3& a, const V3& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
double norm(const V3& a) { return std::sqrt(dot(a, a)); }
V3 scale(const V3& a, double s) { return {a[0] * s, a[1] * s, a[2] * s}; }
V3 cross(const V3& a, const V3& b) {
  return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}

std::string quoted_file(const DicomObject& o, std::uint64_t frame) {
  std::string s = "'" + o.path + "'";
  if (o.frames > 1) s += " frame " + std::to_string(frame + 1);
  return s;
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

}  // namespace

std::vector<DicomSeries> group_series(const std::vector<DicomObject>& objects) {
  std::map<std::string, DicomSeries> by_uid;
  for (std::size_t i = 0; i < objects.size(); ++i) {
    const DicomObject& o = objects[i];
    if (!o.has_pixel_data) continue;
    DicomSeries& s = by_uid[o.series_uid];
    if (s.objects.empty()) {
      s.uid = o.series_uid;
      s.number = o.series_number;
      s.modality = o.modality;
      s.rows = o.rows;
      s.columns = o.columns;
    }
    s.objects.push_back(i);
    s.frames += o.frames;
  }
  std::vector<DicomSeries> out;
  for (auto& kv : by_uid) out.push_back(std::move(kv.second));
  std::stable_sort(out.begin(), out.end(), [](const DicomSeries& a, const DicomSeries& b) {
    const auto ka = a.number.value_or(std::numeric_limits<std::int64_t>::max());
    const auto kb = b.number.value_or(std::numeric_limits<std::int64_t>::max());
    return ka != kb ? ka < kb : a.uid < b.uid;
  });
  return out;
}

std::string describe_series(const DicomSeries& s, std::size_t index) {
  std::string d = "#" + std::to_string(index + 1) + ": ";
  d += s.number ? "series number " + std::to_string(*s.number) : std::string("no series number");
  d += ", " + (s.modality.empty() ? std::string("no modality") : s.modality);
  d += ", " + std::to_string(s.columns) + "x" + std::to_string(s.rows) + ", " + std::to_string(s.frames) +
       (s.frames == 1 ? " slice" : " slices");
  d += ", UID " + (s.uid.empty() ? std::string("(none)") : s.uid);
  return d;
}

Result<std::size_t> select_series(const std::vector<DicomSeries>& series, const std::string& choice,
                                  const std::string& where) {
  if (choice.empty()) {
    std::size_t best = 0;
    for (std::size_t i = 1; i < series.size(); ++i) {
      if (series[i].voxels() > series[best].voxels()) best = i;
    }
    return best;
  }
  for (std::size_t i = 0; i < series.size(); ++i) {
    if (series[i].uid == choice) return i;
  }
  if (auto n = parse_uint(choice); n && choice.find('.') == std::string::npos) {
    if (*n >= 1 && *n <= series.size()) return static_cast<std::size_t>(*n - 1);
  }
  std::string list;
  for (std::size_t i = 0; i < series.size(); ++i) list += "\n  " + describe_series(series[i], i);
  return brickfmt::invalid_argument(where + "no series '" + choice +
                                    "' (give --series a Series Instance UID or N from 1 to " +
                                    std::to_string(series.size()) + "); the input holds:" + list);
}

Status check_series_consistency(const std::vector<DicomObject>& objects, const DicomSeries& s) {
  const DicomObject& a = objects[s.objects.front()];
  for (std::size_t i : s.objects) {
    const DicomObject& b = objects[i];
    if (!b.defect.empty()) return brickfmt::corrupt("'" + b.path + "': " + b.defect);
    auto differ = [&](const char* what, const std::string& va, const std::string& vb) {
      return brickfmt::corrupt("inconsistent series: '" + b.path + "' has " + what + " " + vb + " but '" + a.path +
                               "' has " + va + " (every slice of a series must match)");
    };
    if (b.rows != a.rows || b.columns != a.columns)
      return differ("Columns x Rows", std::to_string(a.columns) + "x" + std::to_string(a.rows),
                    std::to_string(b.columns) + "x" + std::to_string(b.rows));
    if (b.bits_allocated != a.bits_allocated)
      return differ("Bits Allocated", std::to_string(a.bits_allocated), std::to_string(b.bits_allocated));
    if (b.bits_stored != a.bits_stored)
      return differ("Bits Stored", std::to_string(a.bits_stored), std::to_string(b.bits_stored));
    if (b.high_bit != a.high_bit) return differ("High Bit", std::to_string(a.high_bit), std::to_string(b.high_bit));
    if (b.is_signed != a.is_signed)
      return differ("Pixel Representation", a.is_signed ? "1 (signed)" : "0 (unsigned)",
                    b.is_signed ? "1 (signed)" : "0 (unsigned)");
    if (b.samples != a.samples)
      return differ("Samples per Pixel", std::to_string(a.samples), std::to_string(b.samples));
    if (b.photometric != a.photometric) return differ("Photometric Interpretation", a.photometric, b.photometric);
    const bool spacing_differs =
        a.pixel_spacing.has_value() != b.pixel_spacing.has_value() ||
        (a.pixel_spacing && (std::fabs((*a.pixel_spacing)[0] - (*b.pixel_spacing)[0]) > 1e-4 * (*a.pixel_spacing)[0] ||
                             std::fabs((*a.pixel_spacing)[1] - (*b.pixel_spacing)[1]) > 1e-4 * (*a.pixel_spacing)[1]));
    if (spacing_differs) {
      auto fmt = [](const DicomObject& o) {
        return o.pixel_spacing ? format_doubles(*o.pixel_spacing) : std::string("none");
      };
      return differ("Pixel Spacing", fmt(a), fmt(b));
    }
  }
  return Status::ok();
}

namespace {

struct Frame {
  SliceRef ref;
  const DicomObject* obj;
};

struct Placed {
  Frame f;
  V3 pos;
  double d;  // position along the slice normal
};

// One orientation for the whole series: its row, column and normal directions.
Status series_orientation(const std::vector<Frame>& frames, SliceStack& st) {
  const DicomObject& first = *frames.front().obj;
  const auto& iop0 = first.orientations[0];
  for (const Frame& f : frames) {
    const auto& iop = f.obj->orientations[f.ref.frame];
    if (iop.has_value() != iop0.has_value())
      return brickfmt::corrupt(quoted_file(*f.obj, f.ref.frame) + (iop ? " has" : " has no") +
                               " Image Orientation (Patient) but " + quoted_file(first, 0) +
                               (iop0 ? " has" : " has no"));
    if (!iop) continue;
    for (int k = 0; k < 6; ++k) {
      if (std::fabs((*iop)[k] - (*iop0)[k]) > 1e-4)
        return brickfmt::corrupt("inconsistent series: " + quoted_file(*f.obj, f.ref.frame) +
                                 " has Image Orientation (Patient) " + format_doubles(*iop) + " but " +
                                 quoted_file(first, 0) + " has " + format_doubles(*iop0) +
                                 " (a series must have one orientation)");
    }
  }
  V3 r{1, 0, 0}, c{0, 1, 0};
  if (iop0) {
    r = {(*iop0)[0], (*iop0)[1], (*iop0)[2]};
    c = {(*iop0)[3], (*iop0)[4], (*iop0)[5]};
    const double nr = norm(r), nc = norm(c);
    if (std::fabs(nr - 1) > 1e-3 || std::fabs(nc - 1) > 1e-3 || std::fabs(dot(r, c)) > 1e-3)
      return brickfmt::corrupt("'" + first.path + "': Image Orientation (Patient) " + format_doubles(*iop0) +
                               " is not two orthogonal unit vectors");
    r = scale(r, 1 / nr);
    c = scale(c, 1 / nc);
    st.has_orientation = true;
  }
  st.axes = {r, c, cross(r, c)};
  return Status::ok();
}

// One slice: nothing to order; spacing z from the header if it says.
void stack_single_slice(const Frame& frame, SliceStack& st) {
  const DicomObject& first = *frame.obj;
  const auto& iop0 = first.orientations[0];
  st.slices = {frame.ref};
  const auto& pos = first.positions[0];
  if (pos) st.origin = *pos;
  if (!iop0 || !pos)
    st.warnings.push_back("'" + first.path + "': no Image " + std::string(iop0 ? "Position" : "Orientation") +
                          " (Patient); a single slice at the origin, axes along x and y, is assumed");
  if (first.spacing_between_slices && *first.spacing_between_slices > 0) {
    st.spacing[2] = *first.spacing_between_slices;
    st.spacing_source = "SpacingBetweenSlices (a single slice)";
  } else if (first.slice_thickness && *first.slice_thickness > 0) {
    st.spacing[2] = *first.slice_thickness;
    st.spacing_source = "SliceThickness (a single slice)";
  } else {
    st.spacing_source = "none (a single slice; 1 assumed)";
  }
}

// One multi-frame object without frame geometry (secondary capture, cine):
// its frames in file order, as every viewer shows them.
void stack_in_file_order(const std::vector<Frame>& frames, SliceStack& st) {
  const DicomObject& first = *frames.front().obj;
  const auto& iop0 = first.orientations[0];
  for (const Frame& f : frames) st.slices.push_back(f.ref);
  if (first.positions[0]) st.origin = *first.positions[0];
  st.spacing[2] = first.spacing_between_slices.value_or(first.slice_thickness.value_or(1.0));
  if (!(st.spacing[2] > 0)) st.spacing[2] = 1.0;
  st.spacing_source = first.spacing_between_slices ? "SpacingBetweenSlices (frames without positions)"
                      : first.slice_thickness      ? "SliceThickness (frames without positions)"
                                                   : "none (frames without positions; 1 assumed)";
  st.warnings.push_back("'" + first.path + "': its " + std::to_string(frames.size()) +
                        " frames carry no Image Position (Patient)" + (iop0 ? "" : " nor Orientation") +
                        "; they are stacked in file order, " + format_double(st.spacing[2]) + " apart");
}

// The frames sorted along the normal; two at one position are an error.
Result<std::vector<Placed>> place_along_normal(const std::vector<Frame>& frames, const V3& n) {
  const DicomObject& first = *frames.front().obj;
  if (!first.orientations[0])
    return brickfmt::corrupt("'" + first.path +
                             "': no Image Orientation (Patient): the slices of a series can only be ordered by their "
                             "positions along the slice normal");
  std::vector<Placed> placed;
  placed.reserve(frames.size());
  for (const Frame& f : frames) {
    const auto& pos = f.obj->positions[f.ref.frame];
    if (!pos)
      return brickfmt::corrupt(quoted_file(*f.obj, f.ref.frame) +
                               ": no Image Position (Patient): the slices of a series can only be ordered by it (not "
                               "by file name or Instance Number)");
    placed.push_back({f, *pos, dot(*pos, n)});
  }
  std::stable_sort(placed.begin(), placed.end(), [](const Placed& a, const Placed& b) { return a.d < b.d; });
  for (std::size_t k = 1; k < placed.size(); ++k) {
    if (placed[k].d - placed[k - 1].d <= 1e-3)
      return brickfmt::corrupt("inconsistent series: " + quoted_file(*placed[k - 1].f.obj, placed[k - 1].f.ref.frame) +
                               " and " + quoted_file(*placed[k].f.obj, placed[k].f.ref.frame) +
                               " lie at the same position along the slice normal (" + format_double(placed[k].d) +
                               " mm): the series holds duplicates or several volumes (echoes, phases, time points)");
  }
  return placed;
}

// Uneven steps: name each gap and how many slices it may be missing.
void report_gaps(const std::vector<Placed>& placed, const std::vector<double>& steps, double spacing, SliceStack& st) {
  const double tol = std::max(0.01 * spacing, 1e-4);
  std::string listed;
  std::size_t uneven = 0;
  for (std::size_t k = 0; k < steps.size(); ++k) {
    if (std::fabs(steps[k] - spacing) <= tol) continue;
    ++uneven;
    const double ratio = steps[k] / spacing;
    const double whole = std::round(ratio);
    const bool missing = whole >= 2 && std::fabs(ratio - whole) <= 0.1;
    if (missing) st.missing_slices += static_cast<std::uint64_t>(whole) - 1;
    if (uneven > 8) continue;
    std::string what = format_double(steps[k]) + " mm between slice " + std::to_string(k + 1) + " (" +
                       quoted_file(*placed[k].f.obj, placed[k].f.ref.frame) + ") and slice " + std::to_string(k + 2) +
                       " (" + quoted_file(*placed[k + 1].f.obj, placed[k + 1].f.ref.frame) + ")";
    if (missing) what += ", about " + format_double(whole - 1) + (whole == 2 ? " slice" : " slices") + " missing";
    listed += (listed.empty() ? "" : "; ") + what;
  }
  if (uneven == 0) return;
  if (uneven > 8) listed += "; and " + std::to_string(uneven - 8) + " more";
  st.gaps = listed;
  st.warnings.push_back("slice positions are not evenly spaced: most steps are " + format_double(spacing) +
                        " mm, but " + listed + ". The volume is stored with " + format_double(spacing) +
                        " mm throughout, so positions beyond a gap are off");
}

// A stack sheared in-plane (gantry tilt): keep the grid; z follows the stack.
void follow_tilt(const std::vector<Placed>& placed, double spacing, SliceStack& st) {
  const V3 n = st.axes[2];
  const V3 span = sub(placed.back().pos, placed.front().pos);
  const double along = dot(span, n);
  const V3 drift = sub(span, scale(n, along));
  if (norm(drift) > 1e-3 * std::fabs(along) && norm(drift) > 1e-3) {
    const V3 z = scale(span, 1 / norm(span));
    st.axes[2] = z;
    st.spacing[2] = spacing * norm(span) / along;
    const double tilt = std::acos(std::clamp(dot(z, n), -1.0, 1.0)) * 180.0 / 3.14159265358979323846;
    st.warnings.push_back("the slices are offset in-plane along the stack by " + format_double(norm(drift)) +
                          " mm in all (gantry tilt of " + format_double(std::round(tilt * 100) / 100) +
                          " degrees?): the voxel grid is kept, not resampled; its z axis follows the stack (see "
                          "\"direction\") rather than the slice normal");
  }
}

// Several slices: ordered by position along the normal, spacing the median step.
Status stack_by_position(const std::vector<Frame>& frames, SliceStack& st) {
  BRICKFMT_ASSIGN_OR_RETURN(std::vector<Placed> placed, place_along_normal(frames, st.axes[2]));
  std::vector<double> steps;
  for (std::size_t k = 1; k < placed.size(); ++k) steps.push_back(placed[k].d - placed[k - 1].d);
  for (const Placed& p : placed) st.slices.push_back(p.f.ref);
  const double spacing = median(steps);
  st.spacing[2] = spacing;
  st.spacing_source = "image positions (median step along the slice normal)";
  st.origin = placed.front().pos;
  report_gaps(placed, steps, spacing, st);
  follow_tilt(placed, spacing, st);
  return Status::ok();
}

}  // namespace

Result<SliceStack> order_slices(const std::vector<DicomObject>& objects, const DicomSeries& s) {
  SliceStack st;
  std::vector<Frame> frames;
  for (std::size_t i : s.objects) {
    for (std::uint64_t f = 0; f < objects[i].frames; ++f) frames.push_back({{i, f}, &objects[i]});
  }
  const DicomObject& first = *frames.front().obj;
  if (first.pixel_spacing) {
    st.spacing[0] = (*first.pixel_spacing)[1];  // column spacing: between pixels of a row (x)
    st.spacing[1] = (*first.pixel_spacing)[0];  // row spacing: between rows (y)
  } else {
    st.warnings.push_back("'" + first.path + "': no Pixel Spacing; in-plane spacing 1 assumed");
  }
  BRICKFMT_RETURN_IF_ERROR(series_orientation(frames, st));
  if (frames.size() == 1) {
    stack_single_slice(frames[0], st);
    return st;
  }
  const bool no_positions = std::none_of(frames.begin(), frames.end(),
                                         [](const Frame& f) { return f.obj->positions[f.ref.frame].has_value(); });
  if (s.objects.size() == 1 && (!first.orientations[0] || no_positions)) {
    stack_in_file_order(frames, st);
    return st;
  }
  BRICKFMT_RETURN_IF_ERROR(stack_by_position(frames, st));
  return st;
}

Result<RescalePlan> plan_rescale(VoxelType stored, std::uint32_t bits_stored, const std::vector<double>& slopes,
                                 const std::vector<double>& intercepts, bool requested, const std::string& where) {
  RescalePlan plan;
  plan.out_type = stored;
  for (std::size_t i = 0; i < slopes.size(); ++i) {
    if (!std::isfinite(slopes[i]) || !std::isfinite(intercepts[i]) || slopes[i] == 0)
      return brickfmt::corrupt(where + "Rescale Slope " + format_double(slopes[i]) + " and Intercept " +
                               format_double(intercepts[i]) + " do not map stored values to physical ones");
    if (slopes[i] != slopes[0] || intercepts[i] != intercepts[0]) plan.varies = true;
  }
  bool identity = true;
  for (std::size_t i = 0; i < slopes.size(); ++i) identity = identity && slopes[i] == 1 && intercepts[i] == 0;
  plan.apply = (requested || plan.varies) && !identity;
  if (!plan.apply) return plan;

  // The stored range: every value the significant bits can hold.
  const bool is_signed = brickfmt::voxel_type_is_signed(stored);
  const double lo_stored = is_signed ? -std::ldexp(1.0, static_cast<int>(bits_stored) - 1) : 0.0;
  const double hi_stored = is_signed ? std::ldexp(1.0, static_cast<int>(bits_stored) - 1) - 1
                                     : std::ldexp(1.0, static_cast<int>(bits_stored)) - 1;
  double lo = std::numeric_limits<double>::infinity(), hi = -lo, min_step = lo;
  bool integral = true;
  for (std::size_t i = 0; i < slopes.size(); ++i) {
    const double a = slopes[i] * lo_stored + intercepts[i], b = slopes[i] * hi_stored + intercepts[i];
    lo = std::min({lo, a, b});
    hi = std::max({hi, a, b});
    min_step = std::min(min_step, std::fabs(slopes[i]));
    integral = integral && slopes[i] == std::floor(slopes[i]) && intercepts[i] == std::floor(intercepts[i]);
  }
  const std::string input = std::to_string(bits_stored) + "-bit " + (is_signed ? "signed" : "unsigned");
  const double kExactInt = 9007199254740992.0;  // 2^53: integers beyond are not exact in double arithmetic
  if (integral && lo >= -kExactInt && hi <= kExactInt) {
    struct Candidate {
      VoxelType t;
      double lo, hi;
    };
    static const Candidate kInts[] = {{VoxelType::kU8, 0, 255},
                                      {VoxelType::kI8, -128, 127},
                                      {VoxelType::kU16, 0, 65535},
                                      {VoxelType::kI16, -32768, 32767},
                                      {VoxelType::kU32, 0, 4294967295.0},
                                      {VoxelType::kI32, -2147483648.0, 2147483647.0},
                                      {VoxelType::kI64, -kExactInt, kExactInt}};
    for (const Candidate& c : kInts) {
      if (lo >= c.lo && hi <= c.hi) {
        plan.out_type = c.t;
        break;
      }
    }
    plan.note = std::string(brickfmt::voxel_type_name(plan.out_type)) +
                ": the smallest type that holds every physical value of the " + input + " input exactly (" +
                format_double(lo) + " to " + format_double(hi) + ")";
    return plan;
  }
  // Non-integer values: float32 when its resolution at the largest magnitude
  // stays well below one step of the stored values, so each is recoverable.
  const double biggest = std::max(std::fabs(lo), std::fabs(hi));
  const double ulp32 = biggest > 0 ? std::ldexp(1.0, std::ilogb(biggest) - 23) : 0.0;
  plan.out_type = ulp32 <= min_step / 4 ? VoxelType::kF32 : VoxelType::kF64;
  plan.note = std::string(brickfmt::voxel_type_name(plan.out_type)) +
              ": the smallest float type in which every physical value of the " + input +
              " input keeps its stored value recoverable as round((value - intercept) / slope) (" + format_double(lo) +
              " to " + format_double(hi) + ")";
  return plan;
}

}  // namespace brickconv::detail
