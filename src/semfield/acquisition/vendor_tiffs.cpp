#include "semfield/acquisition/vendor_tiffs.h"

#include <cmath>
#include <numbers>
#include <optional>
#include <string>
#include <utility>

#include <fmt/format.h>

#include "semfield/acquisition/tiff_file.h"
#include "semfield/core/error.h"
#include "semfield/core/stage.h"
#include "semfield/io/atomic_file.h"

namespace semfield {
namespace {

constexpr double kDegPerRad = 180.0 / std::numbers::pi;

// The stage tilt and rotation of R = R₀·R_x(tilt)·R_z(rotation); nullopt if R is not of that
// form (R₀ᵀR = [[c, −s, 0], [cₜs, cₜc, −sₜ], [sₜs, sₜc, cₜ]]).
std::optional<std::pair<double, double>> TiltAndRotation(const Eigen::Matrix3d& R) {
  const Eigen::Matrix3d M = UntiltedRotation().transpose() * R;
  if (std::abs(M(0, 2)) > 1e-9) return std::nullopt;
  // + 0.0: atan2(−0, 1) is −0, which a microscope never writes.
  return std::pair{std::atan2(-M(1, 2), M(2, 2)) * kDegPerRad + 0.0,
                   std::atan2(-M(0, 1), M(0, 0)) * kDegPerRad + 0.0};
}

}  // namespace

void VendorTiffOptions::Check() const {
  if (bits != 8 && bits != 16) ThrowSettingError("tiff_bits", "must be 8 or 16");
  if (data_bar_rows < -1 || data_bar_rows > 100000)
    ThrowSettingError("data_bar_rows",
                      "must be -1 (a twelfth of the height) or rows in [0, 100000]");
  if (!(voltage_kv > 0 && voltage_kv <= 1000))
    ThrowSettingError("voltage_kv", "must be in (0, 1000] kV");
  if (!(pixel_size_um >= 0 && std::isfinite(pixel_size_um)))
    ThrowSettingError("pixel_size_um", "must be a finite size >= 0 (0: the manifest's)");
}

void WriteVendorTiffs(const Dataset& dataset, const VendorTiffOptions& options,
                      const std::filesystem::path& folder) {
  options.Check();
  const double pixel = options.pixel_size_um > 0 ? options.pixel_size_um
                                                 : dataset.manifest.pixel_size_um.value_or(0);
  if (!(pixel > 0)) throw InputError("vendor TIFFs: the pixel size is unknown");
  std::filesystem::create_directories(folder);
  int view_number = 0;
  const std::optional<ImageFormat>& exported = options.export_format;
  std::string table =
      exported ? "file,tilt_deg,rotation_deg,pixel_size_um\n" : "file,tilt_deg,rotation_deg\n";
  for (const View& view : dataset.views) {
    const auto pose = TiltAndRotation(view.camera.R());
    if (!pose)
      throw InputError(fmt::format(
          "view {:03d} is tilted about the stage's y axis, which a single-axis stage with rotation "
          "cannot reproduce: simulate it on a single-axis stage",
          view.index));
    const int width = view.camera.width(), height = view.camera.height();
    const int bar = exported                     ? 0
                    : options.data_bar_rows >= 0 ? options.data_bar_rows
                                                 : std::max(1, height / 12);
    AcquisitionMetadata m;
    m.vendor = options.vendor;
    m.pixel_size_um = pixel;
    m.tilt_deg = pose->first;
    m.rotation_deg = pose->second;
    m.working_distance_mm = view.camera.projection() == Projection::kPinhole
                                ? view.camera.K()(0, 0) * pixel / 1e3
                                : dataset.manifest.working_distance_mm.value_or(8.5);
    m.voltage_kv = options.voltage_kv;
    m.magnification = 127e3 / (width * pixel);  // against a 127 mm wide print, as vendors do
    m.scan_rotation_deg = 0;
    m.tilt_correction = false;
    m.image_width = width;
    m.image_height = height;
    m.data_bar_rows = bar;
    auto write = [&](const ByteImage& image, Channel channel) {
      m.channel = channel;
      m.detector.clear();
      // A stage move and focus between views; the segments of one scan at once, the SE image
      // in a scan of its own.
      const int seconds = 90 * view_number + (channel.se ? 20 : 0);
      m.acquired = fmt::format("2026-12-17 {:02d}:{:02d}:{:02d}", 10 + seconds / 3600,
                               seconds / 60 % 60, seconds % 60);
      TiffImage tiff;
      tiff.width = width;
      tiff.height = height + bar;
      tiff.bits = options.bits;
      tiff.pixels.assign(static_cast<std::size_t>(tiff.width) * tiff.height, 0);
      const int scale = options.bits == 16 ? 257 : 1;
      for (int r = 0; r < height; ++r)
        for (int c = 0; c < width; ++c)
          tiff.pixels[static_cast<std::size_t>(r) * width + c] =
              static_cast<std::uint16_t>(image(r, c) * scale);
      // The data bar: bright lettering on black, nothing import may keep.
      for (int r = height; r < tiff.height; ++r)
        for (int c = 0; c < width; ++c)
          tiff.pixels[static_cast<std::size_t>(r) * width + c] =
              ((r + c / 3) % 5 == 0) ? static_cast<std::uint16_t>(255 * scale) : 0;
      const std::string stem = fmt::format("{}_{}", ViewFileStem(view.index), channel.Name());
      if (exported) {
        tiff.bits = 8;
        if (scale != 1)
          for (std::uint16_t& v : tiff.pixels) v = static_cast<std::uint16_t>(v / scale);
        const std::string name =
            stem +
            (*exported == ImageFormat::kJpeg ? ".jpg" : "." + std::string(ToString(*exported)));
        WriteExportedImage(folder / name, *exported, tiff);
        table +=
            fmt::format("{},{:.17g},{:.17g},{:.17g}\n", name, *m.tilt_deg, *m.rotation_deg, pixel);
        return;
      }
      switch (options.vendor) {
        case Vendor::kZeiss:
          tiff.texts[kZeissTag] = FormatMetadata(m);
          break;
        case Vendor::kThermoFisher:
          tiff.texts[kThermoFisherTag] = FormatMetadata(m);
          break;
        case Vendor::kTescan:
          tiff.texts[kTescanTag] = FormatMetadata(m);
          break;
        case Vendor::kHitachi:
        case Vendor::kJeol:
          WriteTextAtomically(folder / (stem + ".txt"), FormatMetadata(m));
          break;
      }
      WriteTiff(folder / (stem + ".tif"), tiff);
      // JEOL's text holds no stage position: the table a user would write.
      table += fmt::format("{}.tif,{:.17g},{:.17g}\n", stem, *m.tilt_deg, *m.rotation_deg);
    };
    if (view.se) write(*view.se, Channel{true, 0});
    for (std::size_t q = 0; q < view.segments.size(); ++q)
      write(view.segments[q], Channel{false, static_cast<int>(q) + 1});
    ++view_number;
  }
  if (exported || options.vendor == Vendor::kJeol) WriteTextAtomically(folder / "views.csv", table);
}

}  // namespace semfield
