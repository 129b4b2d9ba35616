// PNG in and out (through OpenImageIO) and image comparison.
#pragma once

#include <string>

#include "brickfmt/status.hpp"
#include "raycaster.hpp"

namespace brickview {

// 8-bit RGB PNG, written to a temporary beside `path` and renamed into place.
brickfmt::Status write_png(const std::string& path, const Image& image);
// Any image OpenImageIO reads, as RGB 0..1 (grey is replicated, alpha dropped).
brickfmt::Result<Image> read_image(const std::string& path);

struct ImageDifference {
  double psnr_db = 0;            // +inf for identical images
  double max_channel_error = 0;  // in 8-bit steps
  double mean_abs_error = 0;     // in 8-bit steps
  std::uint64_t differing_pixels = 0;
};
// Both images quantised to 8 bits as write_png stores them. Errors: kInvalidArgument (sizes differ).
brickfmt::Result<ImageDifference> compare_images(const Image& a, const Image& b);

}  // namespace brickview
