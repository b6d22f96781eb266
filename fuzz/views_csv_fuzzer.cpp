// The bytes as views.csv (docs/import.md) of a tiny ZEISS acquisition (3 views of 8 × 6 px,
// 4Q and SE, written once): the whole import runs on it, into a dataset folder it replaces
// each time. A dataset, or an InputError naming views.csv or a file.
#include <cstddef>
#include <cstdint>
#include <span>

#include "fuzz_support.h"
#include "sample_dataset.h"
#include "semfield/acquisition/import.h"
#include "semfield/acquisition/vendor_tiffs.h"
#include "semfield/core/error.h"

namespace {

const std::filesystem::path& Files() {
  static const std::filesystem::path folder = [] {
    semfield::testing::SampleOptions sample;
    sample.width = 8;
    sample.height = 6;
    sample.views = 3;
    const semfield::Dataset dataset = semfield::testing::MakeSampleDataset(sample);
    semfield::VendorTiffOptions tiff;
    tiff.vendor = semfield::Vendor::kZeiss;
    tiff.pixel_size_um = dataset.views[0].camera.PixelSizeX();
    const auto path = semfield::fuzz::Scratch() / "tiff";
    semfield::WriteVendorTiffs(dataset, tiff, path);
    return path;
  }();
  return folder;
}

}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  semfield::fuzz::LimitMemory();
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto& scratch = semfield::fuzz::Scratch();
  semfield::ImportOptions options;
  options.views_csv = scratch / "views.csv";
  const std::filesystem::path& files = Files();
  semfield::fuzz::WriteBytes(*options.views_csv, std::span(data, size));
  try {
    (void)semfield::ImportAcquisition(files, options, scratch / "dataset");
  } catch (const semfield::InputError&) {
  }
  return 0;
}
