// Feeds arbitrary bytes to the microscope-file readers: as a TIFF file (libtiff, then the
// vendor parser of each metadata tag it holds), and as each vendor's metadata text. An image
// and a record, or an InputError.
#include <cstddef>
#include <cstdint>
#include <span>
#include <string_view>

#include "fuzz_support.h"
#include "semfield/acquisition/tiff_file.h"
#include "semfield/acquisition/vendor_metadata.h"
#include "semfield/core/error.h"

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  semfield::fuzz::LimitMemory();
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using semfield::Vendor;
  const auto path = semfield::fuzz::Scratch() / "image.tif";
  semfield::fuzz::WriteBytes(path, std::span(data, size));
  try {
    const semfield::TiffImage image = semfield::ReadTiff(path);
    for (const auto& [tag, text] : image.texts) {
      const Vendor vendor = tag == semfield::kZeissTag          ? Vendor::kZeiss
                            : tag == semfield::kThermoFisherTag ? Vendor::kThermoFisher
                                                                : Vendor::kTescan;
      try {
        (void)semfield::ParseMetadata(vendor, text, "fuzz.tif");
      } catch (const semfield::InputError&) {
      }
    }
  } catch (const semfield::InputError&) {
  }
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  for (const Vendor vendor :
       {Vendor::kZeiss, Vendor::kThermoFisher, Vendor::kTescan, Vendor::kHitachi, Vendor::kJeol}) {
    try {
      const semfield::AcquisitionMetadata m = semfield::ParseMetadata(vendor, text, "fuzz");
      (void)semfield::FormatMetadata(m);
    } catch (const semfield::InputError&) {
    }
  }
  return 0;
}
