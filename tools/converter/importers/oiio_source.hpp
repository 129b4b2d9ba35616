// OpenImageIO images opened from the byte-source seam: a disk file by its
// path (as OpenImageIO reads it best), any other source through an
// OIIO::Filesystem::IOProxy that reads the ByteSource ("oiio:ioproxy"). The
// plugins that take no proxy (sgi, cineon, fits in OpenImageIO 2.4) read only
// disk files; from memory they give kUnsupported.
//
//   BRICKFMT_ASSIGN_OR_RETURN(OpenImage image, open_image(*files, "slices/s001.tif"));
//   image.input->read_image(...);
#pragma once

#include <OpenImageIO/filesystem.h>
#include <OpenImageIO/imageio.h>

#include <memory>
#include <string>

#include "brickfmt/status.hpp"
#include "byte_source.hpp"

namespace brickconv::detail {

// An open image and what it reads from; the proxy outlives the input (the
// members are destroyed input first, and assigning closes the input first).
struct OpenImage {
  std::unique_ptr<OIIO::Filesystem::IOProxy> proxy;  // null for a disk file
  std::unique_ptr<OIIO::ImageInput> input;

  OpenImage() = default;
  OpenImage(OpenImage&&) noexcept = default;
  OpenImage& operator=(OpenImage&& other) noexcept {
    if (this == &other) return *this;
    input.reset();
    proxy = std::move(other.proxy);
    input = std::move(other.input);
    return *this;
  }
};

// OpenImageIO's error for `in` (or its global one), never empty.
std::string oiio_error(OIIO::ImageInput* in);

// OIIO plugin for a file, by extension or by signature; "" = let OIIO search.
std::string plugin_for(const std::string& path, std::string_view head);

// Opens `path` with values as stored (no premultiplied alpha). Errors: kIo
// (unreadable), kCorrupt (OpenImageIO cannot read it), kUnsupported (an
// in-memory image of a plugin without IOProxy support, or of no known format).
brickfmt::Result<OpenImage> open_image(const InputFiles& files, const std::string& path);

}  // namespace brickconv::detail
