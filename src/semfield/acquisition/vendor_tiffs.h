#pragma once
// A dataset's acquisition written back as the TIFFs a microscope would hand over — one file
// per view and channel (NNN_SE.tif, NNN_Q1.tif, ...), 16-bit (8-bit × 257) or 8-bit, with
// a data bar below the image and the vendor's metadata (its TIFF tag; Hitachi and JEOL: a
// sidecar NNN_Q1.txt, and for JEOL, whose text has no stage position, a views.csv) — so that
// `semfield import` can be tested end to end on simulated data (`semfield simulate --tiff`).
// Or, with `export_format`, as the PNG, JPEG or BMP exports many users have instead: 8-bit,
// no metadata, no data bar, and the views.csv a user writes for them (`--export`).
#include <filesystem>
#include <optional>

#include "semfield/acquisition/image_files.h"
#include "semfield/acquisition/vendor_metadata.h"
#include "semfield/io/dataset.h"

namespace semfield {

struct VendorTiffOptions {
  Vendor vendor = Vendor::kZeiss;
  int bits = 16;           // 8 or 16
  int data_bar_rows = -1;  // rows of the data bar below the image; −1: a twelfth of the height
  double voltage_kv = 5;
  double pixel_size_um = 0;  // 0: the manifest's (pinhole datasets have none)
  // Exports of this format instead of the vendor's TIFFs: views.csv then gives each file's
  // tilt, rotation and pixel size.
  std::optional<ImageFormat> export_format;

  void Check() const;  // InputError naming the setting
};

// Every camera must be one of a single-axis stage with rotation (import.h's StageCamera):
// a view tilted about the stage's y axis is an InputError naming it. A pinhole's working
// distance is f · pixel.
void WriteVendorTiffs(const Dataset& dataset, const VendorTiffOptions& options,
                      const std::filesystem::path& folder);

}  // namespace semfield
