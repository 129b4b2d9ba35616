// What of a source's metadata goes into the output. Free text and header
// fields that may identify a patient (names, IDs, dates, descriptions, file
// names) are withheld unless the user passes --keep-phi.
#pragma once

#include <cstddef>
#include <span>
#include <string>

#include "brickfmt/slab_source.hpp"

namespace brickconv {

// True for keys that may carry patient-identifying text.
bool may_identify_patient(const std::string& key);

// A SlabSource that forwards to `inner` but describes it with the identifying
// metadata removed; `withheld()` counts what was removed.
class PrivacyFilteredSource final : public brickfmt::SlabSource {
 public:
  explicit PrivacyFilteredSource(brickfmt::SlabSource& inner);
  const brickfmt::VolumeDesc& describe() const override { return desc_; }
  brickfmt::Status read_slab(std::uint64_t z0, std::uint64_t nz, std::span<std::byte> out) override {
    return inner_.read_slab(z0, nz, out);
  }
  std::size_t withheld() const { return withheld_; }

 private:
  brickfmt::SlabSource& inner_;
  brickfmt::VolumeDesc desc_;
  std::size_t withheld_ = 0;
};

}  // namespace brickconv
