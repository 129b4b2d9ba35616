#include <charconv>
#include <cmath>
#include <string>

#include "brickfmt/format.hpp"
#include "format/scalar_traits.hpp"

namespace brickfmt {

double scalar_to_double(VoxelType type, const ScalarBits& s) {
  return detail::dispatch_voxel_type(type, [&](auto t) { return static_cast<double>(s.as<decltype(t)>()); });
}

std::string scalar_to_string(VoxelType type, const ScalarBits& s) {
  return detail::dispatch_voxel_type(type, [&](auto t) -> std::string {
    using T = decltype(t);
    const T v = s.as<T>();
    if constexpr (std::is_floating_point_v<T>) {
      if (std::isnan(v)) return "nan";
      if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
      char buf[64];
      auto r = std::to_chars(buf, buf + sizeof(buf), v);  // shortest round-trip form
      return std::string(buf, r.ptr);
    } else {
      return std::to_string(v);
    }
  });
}

std::uint32_t histogram_bin_count(VoxelType type) { return voxel_type_size(type) == 1 ? 256 : 65536; }

void histogram_bin_range(VoxelType type, std::uint32_t bin, ScalarBits* lo, ScalarBits* hi) {
  detail::dispatch_voxel_type(type, [&](auto t) {
    using T = decltype(t);
    using U = typename detail::UnsignedOfSize<T>::type;
    constexpr int kBits = sizeof(T) * 8;
    const int shift = kBits <= 16 ? 0 : kBits - 16;
    const U first = static_cast<U>(static_cast<U>(bin) << shift);
    const U last = static_cast<U>(first | ((shift == 0) ? U(0) : U((U(1) << shift) - 1)));
    *lo = ScalarBits::of(detail::from_order_key<T>(first));
    *hi = ScalarBits::of(detail::from_order_key<T>(last));
  });
}

const char* downsample_filter_name(DownsampleFilter f) {
  switch (f) {
    case DownsampleFilter::kMean:
      return "mean";
    case DownsampleFilter::kMedian:
      return "median";
    case DownsampleFilter::kMin:
      return "min";
    case DownsampleFilter::kMax:
      return "max";
    case DownsampleFilter::kMode:
      return "mode";
    case DownsampleFilter::kNearest:
      return "nearest";
  }
  return "unknown";
}

const char* lossy_method_name(LossyMethod m) {
  switch (m) {
    case LossyMethod::kZfpAccuracy:
      return "zfp-accuracy";
    case LossyMethod::kQuantize:
      return "quantize";
  }
  return "unknown";
}

std::optional<DownsampleFilter> parse_downsample_filter(std::string_view name) {
  for (int i = 0; i <= 5; ++i) {
    auto f = static_cast<DownsampleFilter>(i);
    if (name == downsample_filter_name(f)) return f;
  }
  return std::nullopt;
}

}  // namespace brickfmt
