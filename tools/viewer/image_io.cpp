#include "image_io.hpp"

#include <OpenImageIO/imageio.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <vector>

namespace brickview {
using brickfmt::Result;
using brickfmt::Status;

namespace {
std::uint8_t to_u8(float v) {
  if (!(v > 0)) return 0;
  if (v >= 1) return 255;
  return static_cast<std::uint8_t>(std::lround(v * 255.f));
}
}  // namespace

Status write_png(const std::string& path, const Image& image) {
  std::vector<std::uint8_t> px(image.rgb.size());
  for (std::size_t i = 0; i < px.size(); ++i) px[i] = to_u8(image.rgb[i]);
  const std::filesystem::path target(path);
  const std::string temp =
      (target.parent_path() / ("." + target.filename().string() + ".tmp-" + std::to_string(::getpid()))).string();
  auto out = OIIO::ImageOutput::create("png");
  if (!out) return brickfmt::unsupported("OpenImageIO cannot write PNG: " + OIIO::geterror());
  OIIO::ImageSpec spec(static_cast<int>(image.width), static_cast<int>(image.height), 3, OIIO::TypeDesc::UINT8);
  spec.attribute("Software", "brick-view");
  bool ok = out->open(temp, spec) && out->write_image(OIIO::TypeDesc::UINT8, px.data());
  ok = out->close() && ok;
  if (!ok) {
    const std::string why = out->geterror();
    std::remove(temp.c_str());
    return brickfmt::io_error(path + ": cannot write the PNG: " + why);
  }
  std::error_code ec;
  std::filesystem::rename(temp, target, ec);
  if (ec) {
    std::remove(temp.c_str());
    return brickfmt::io_error(path + ": cannot rename the finished PNG into place: " + ec.message());
  }
  return Status::ok();
}

Result<Image> read_image(const std::string& path) {
  auto in = OIIO::ImageInput::open(path);
  if (!in) return brickfmt::io_error(path + ": cannot read the image: " + OIIO::geterror());
  const OIIO::ImageSpec& spec = in->spec();
  if (spec.width <= 0 || spec.height <= 0 || spec.nchannels <= 0 || spec.depth > 1)
    return brickfmt::corrupt(path + ": not a 2-D image");
  std::vector<float> px(std::size_t(spec.width) * spec.height * spec.nchannels);
  if (!in->read_image(0, 0, 0, spec.nchannels, OIIO::TypeDesc::FLOAT, px.data()))
    return brickfmt::corrupt(path + ": " + in->geterror());
  Image img;
  img.resize(static_cast<std::uint32_t>(spec.width), static_cast<std::uint32_t>(spec.height));
  const int nc = spec.nchannels;
  for (std::size_t p = 0; p < std::size_t(spec.width) * spec.height; ++p)
    for (int c = 0; c < 3; ++c) img.rgb[p * 3 + c] = px[p * nc + (nc >= 3 ? c : 0)];
  return img;
}

Result<ImageDifference> compare_images(const Image& a, const Image& b) {
  if (a.width != b.width || a.height != b.height)
    return brickfmt::invalid_argument("the images differ in size: " + std::to_string(a.width) + "x" +
                                      std::to_string(a.height) + " and " + std::to_string(b.width) + "x" +
                                      std::to_string(b.height));
  ImageDifference d;
  double sq = 0, abs_sum = 0;
  for (std::size_t p = 0; p < std::size_t{a.width} * a.height; ++p) {
    bool differs = false;
    for (int c = 0; c < 3; ++c) {
      const double e = std::abs(double(to_u8(a.rgb[p * 3 + c])) - double(to_u8(b.rgb[p * 3 + c])));
      sq += e * e;
      abs_sum += e;
      d.max_channel_error = std::max(d.max_channel_error, e);
      differs |= e != 0;
    }
    d.differing_pixels += differs;
  }
  const double n = double(a.width) * a.height * 3;
  const double mse = n > 0 ? sq / n : 0;
  d.mean_abs_error = n > 0 ? abs_sum / n : 0;
  d.psnr_db = mse == 0 ? std::numeric_limits<double>::infinity() : 10 * std::log10(255.0 * 255.0 / mse);
  return d;
}

}  // namespace brickview
