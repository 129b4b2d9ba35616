#include "metadata_privacy.hpp"

#include <algorithm>
#include <array>
#include <cctype>
#include <string_view>

namespace brickconv {

bool may_identify_patient(const std::string& key) {
  std::string k = key;
  std::transform(k.begin(), k.end(), k.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  // Arbitrary user fields of the formats and free-text fields.
  static constexpr std::array<std::string_view, 8> kPrefixes = {
      "nrrd.kv.",       "nrrd.content",  "nrrd.data_file", "nifti.descrip",
      "nifti.aux_file", "nifti.db_name", "source_file",    "metaimage.elementdatafile"};
  for (auto p : kPrefixes) {
    if (k.rfind(p, 0) == 0) return true;
  }
  // Attributes copied wholesale from netCDF, HDF5 and image files: free text
  // (titles, histories, descriptions, artists). The facts the importers need
  // (units, fill values, packing, spacing) are recorded under their own keys.
  static constexpr std::array<std::string_view, 4> kUserFields = {"netcdf.attr.", "netcdf.global.", "hdf5.attr.",
                                                                  "image.attr."};
  for (auto p : kUserFields) {
    if (k.rfind(p, 0) == 0) return true;
  }
  // DICOM attributes ("dicom.<Keyword>") are withheld unless known to be
  // technical: UIDs, times, device and protocol names identify as well as names do.
  if (k.rfind("dicom.", 0) == 0) {
    static constexpr std::array<std::string_view, 36> kTechnical = {"modality",
                                                                    "sopclassuid",
                                                                    "transfersyntaxuid",
                                                                    "transfer_syntax",
                                                                    "imagetype",
                                                                    "seriesnumber",
                                                                    "photometricinterpretation",
                                                                    "samplesperpixel",
                                                                    "rows",
                                                                    "columns",
                                                                    "bitsallocated",
                                                                    "bitsstored",
                                                                    "highbit",
                                                                    "pixelrepresentation",
                                                                    "planarconfiguration",
                                                                    "numberofframes",
                                                                    "windowcenter",
                                                                    "windowwidth",
                                                                    "lossyimagecompression",
                                                                    "lossyimagecompressionratio",
                                                                    "slicethickness",
                                                                    "spacingbetweenslices",
                                                                    "kvp",
                                                                    "convolutionkernel",
                                                                    "magneticfieldstrength",
                                                                    "repetitiontime",
                                                                    "echotime",
                                                                    "doseunits",
                                                                    "imageorientationpatient",
                                                                    "pixelspacing",
                                                                    "rescaleslope",
                                                                    "rescaleintercept",
                                                                    "rescaletype",
                                                                    "series_selected",
                                                                    "slices",
                                                                    "files"};
    const std::string_view name = std::string_view(k).substr(6);
    return std::find(kTechnical.begin(), kTechnical.end(), name) == kTechnical.end();
  }
  // DICOM tags carried in headers (ITK writes "0010|0010 = Doe^John" into MetaImage files).
  if (k.find('|') != std::string::npos) return true;
  static constexpr std::array<std::string_view, 14> kWords = {
      "patient",   "name",  "birth", "physician", "institution", "address",   "operator",
      "accession", "study", "date",  "comment",   "descrip",     "referring", "performing"};
  for (auto w : kWords) {
    if (k.find(w) != std::string::npos) return true;
  }
  return false;
}

PrivacyFilteredSource::PrivacyFilteredSource(brickfmt::SlabSource& inner) : inner_(inner), desc_(inner.describe()) {
  brickfmt::Metadata kept;
  const std::string* format = brickfmt::find_metadata(desc_.metadata, "source_format");
  const bool synthetic = format && *format == "synthetic";  // its "file" is a generator spec
  for (auto& kv : desc_.metadata) {
    if (may_identify_patient(kv.first) && !(synthetic && kv.first == "source_file")) {
      ++withheld_;
    } else {
      kept.push_back(std::move(kv));
    }
  }
  desc_.metadata = std::move(kept);
}

}  // namespace brickconv
