// The part of every importer's VolumeInput that is fixed once it is open: the
// format's name, the description, and the warnings. An importer derives from
// it and supplies read_slab.
//
//   class RawLikeInput final : public DescribedInput {
//    public:
//     RawLikeInput(brickfmt::VolumeDesc desc) : DescribedInput("raw", std::move(desc)) {}
//     brickfmt::Status read_slab(std::uint64_t z0, std::uint64_t nz, std::span<std::byte> out) override;
//   };
#pragma once

#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "volume_input.hpp"

namespace brickconv::detail {

class DescribedInput : public VolumeInput {
 public:
  // `format` must outlive the input (a literal).
  DescribedInput(std::string_view format, brickfmt::VolumeDesc desc, std::vector<std::string> warnings = {})
      : format_(format), desc_(std::move(desc)), warnings_(std::move(warnings)) {}
  std::string_view format_name() const final { return format_; }
  const brickfmt::VolumeDesc& describe() const final { return desc_; }
  std::vector<std::string> warnings() const final { return warnings_; }

 protected:
  const brickfmt::VolumeDesc& desc() const { return desc_; }

 private:
  std::string_view format_;
  brickfmt::VolumeDesc desc_;
  std::vector<std::string> warnings_;
};

}  // namespace brickconv::detail
