#include "oiio_source.hpp"

#include <array>
#include <utility>

#include "importer_common.hpp"

namespace brickconv::detail {

using namespace std::string_view_literals;

namespace {

// Reads a ByteSource for OpenImageIO. pread never fails loudly: a short count
// is how OpenImageIO's readers learn of an end or an error (kept for error()).
class SourceProxy final : public OIIO::Filesystem::IOProxy {
 public:
  explicit SourceProxy(std::unique_ptr<ByteSource> source)
      : IOProxy(source->name(), IOProxy::Read), source_(std::move(source)) {}
  const char* proxytype() const override { return "brickconv"; }
  std::size_t size() const override { return static_cast<std::size_t>(source_->size()); }
  std::size_t read(void* buf, std::size_t n) override {
    const std::size_t got = pread(buf, n, m_pos);
    m_pos += static_cast<std::int64_t>(got);
    return got;
  }
  std::size_t pread(void* buf, std::size_t n, std::int64_t offset) override {
    if (offset < 0) return 0;
    auto out = std::span(static_cast<std::byte*>(buf), n);
    std::size_t done = 0;
    while (done < n) {
      auto got = source_->read_some(static_cast<std::uint64_t>(offset) + done, out.subspan(done));
      if (!got) {
        error(got.status().message());
        break;
      }
      if (*got == 0) break;
      done += *got;
    }
    return done;
  }
  std::size_t write(const void*, std::size_t) override { return 0; }
  std::size_t pwrite(const void*, std::size_t, std::int64_t) override { return 0; }

 private:
  std::unique_ptr<ByteSource> source_;
};

brickfmt::Status cannot_read(const std::string& path, OIIO::ImageInput* in) {
  return brickfmt::corrupt("cannot read image '" + path + "': " + oiio_error(in));
}

}  // namespace

std::string oiio_error(OIIO::ImageInput* in) {
  std::string e = in ? in->geterror() : OIIO::geterror();
  if (in && e.empty()) e = OIIO::geterror();
  e = std::string(trim(e));
  return e.empty() ? "unknown OpenImageIO error" : e;
}

std::string plugin_for(const std::string& path, std::string_view head) {
  static constexpr std::array<std::pair<std::string_view, std::string_view>, 27> kByExt{{
      {".tif", "tiff"},  {".tiff", "tiff"},   {".png", "png"},      {".jpg", "jpeg"},     {".jpeg", "jpeg"},
      {".jpe", "jpeg"},  {".bmp", "bmp"},     {".dib", "bmp"},      {".gif", "gif"},      {".tga", "targa"},
      {".webp", "webp"}, {".exr", "openexr"}, {".jp2", "jpeg2000"}, {".j2k", "jpeg2000"}, {".pgm", "pnm"},
      {".ppm", "pnm"},   {".pbm", "pnm"},     {".pnm", "pnm"},      {".pfm", "pnm"},      {".sgi", "sgi"},
      {".rgb", "sgi"},   {".bw", "sgi"},      {".psd", "psd"},      {".dpx", "dpx"},      {".cin", "cineon"},
      {".fits", "fits"}, {".dds", "dds"},
  }};
  for (const auto& [ext, plugin] : kByExt) {
    if (ends_with_ci(path, ext)) return std::string(plugin);
  }
  auto starts = [&](std::string_view magic) { return head.substr(0, magic.size()) == magic; };
  if (starts("II*\0"sv) || starts("MM\0*"sv) || starts("II+\0"sv) || starts("MM\0+"sv)) return "tiff";
  if (starts("\x89PNG\r\n\x1a\n"sv)) return "png";
  if (starts("\xff\xd8\xff"sv)) return "jpeg";
  if (starts("\x76\x2f\x31\x01"sv)) return "openexr";
  return "";
}

brickfmt::Result<OpenImage> open_image(const InputFiles& files, const std::string& path) {
  BRICKFMT_ASSIGN_OR_RETURN(std::unique_ptr<ByteSource> source, files.open(path));  // kIo for unreadable files
  BRICKFMT_ASSIGN_OR_RETURN(std::string head, read_head(*source, 16));
  const std::string plugin = plugin_for(path, head);
  // Values as stored: no premultiplying of colour by an unassociated alpha.
  OIIO::ImageSpec config;
  config.attribute("oiio:UnassociatedAlpha", 1);
  OpenImage image;
  if (plugin.empty()) {
    if (!source->disk_path())
      return brickfmt::unsupported("image '" + path +
                                   "' is in memory, and neither its name nor its first bytes tell its format");
    image.input = OIIO::ImageInput::open(path, &config);  // unknown name and signature: let OIIO try its readers
    if (!image.input) return cannot_read(path, nullptr);
    return image;
  }
  // A reader picked by name, not by trying every plugin on a file that may be damaged.
  image.input = OIIO::ImageInput::create(plugin, false);
  if (!image.input) return cannot_read(path, nullptr);
  if (!source->disk_path()) {
    if (!image.input->supports("ioproxy"))
      return brickfmt::unsupported("image '" + path + "': OpenImageIO's " + plugin +
                                   " reader reads files on disk only, not from memory");
    image.proxy = std::make_unique<SourceProxy>(std::move(source));
    void* proxy = image.proxy.get();
    config.attribute("oiio:ioproxy", OIIO::TypeDesc::PTR, &proxy);
  }
  OIIO::ImageSpec spec;
  if (!image.input->open(path, spec, config)) return cannot_read(path, image.input.get());
  return image;
}

}  // namespace brickconv::detail
