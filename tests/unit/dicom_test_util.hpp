// Helpers the DICOM importer tests share (importer_dicom_test.cpp,
// importer_dicom_real_files_test.cpp).
#pragma once

#include <string>
#include <vector>

#include "volume_input.hpp"

namespace brickfmt_test {

// The numbers of a space-separated list ("1 0 0 0 1 0").
inline std::vector<double> nums(const std::string& s) {
  std::vector<double> v;
  std::size_t i = 0;
  while (i < s.size()) {
    std::size_t used = 0;
    v.push_back(std::stod(s.substr(i), &used));
    i += used;
    while (i < s.size() && s[i] == ' ') ++i;
  }
  return v;
}

// Every warning of an input, one per line.
inline std::string joined_warnings(const brickconv::VolumeInput& in) {
  std::string all;
  for (const auto& w : in.warnings()) all += w + "\n";
  return all;
}

}  // namespace brickfmt_test
