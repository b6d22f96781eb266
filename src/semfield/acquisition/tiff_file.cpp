#include "semfield/acquisition/tiff_file.h"

#include <tiffio.h>

#include <cstdarg>
#include <cstdio>
#include <cstring>
#include <memory>
#include <mutex>

#include "semfield/core/error.h"
#include "semfield/io/atomic_file.h"

namespace semfield {
namespace {

thread_local std::string last_tiff_error;

void OnTiffError(const char* module, const char* format, va_list args) {
  char text[512];
  std::vsnprintf(text, sizeof text, format, args);
  last_tiff_error = text;
}
void OnTiffWarning(const char*, const char*, va_list) {}  // unknown tags and the like

TIFFExtendProc previous_extender = nullptr;

// The vendor tags as text fields (passed with their count), so that they can be written and
// are read back the same way whatever type a vendor's file gives them.
void ExtendTags(TIFF* tif) {
  static const TIFFFieldInfo kFields[] = {
      {kZeissTag, TIFF_VARIABLE2, TIFF_VARIABLE2, TIFF_ASCII, FIELD_CUSTOM, 1, 1,
       const_cast<char*>("ZeissSmartSEM")},
      {kThermoFisherTag, TIFF_VARIABLE2, TIFF_VARIABLE2, TIFF_ASCII, FIELD_CUSTOM, 1, 1,
       const_cast<char*>("ThermoFisherMetadata")},
      {kTescanTag, TIFF_VARIABLE2, TIFF_VARIABLE2, TIFF_ASCII, FIELD_CUSTOM, 1, 1,
       const_cast<char*>("TescanMetadata")},
  };
  TIFFMergeFieldInfo(tif, kFields, sizeof kFields / sizeof kFields[0]);
  if (previous_extender) previous_extender(tif);
}

void SetUpLibtiff() {
  static std::once_flag once;
  std::call_once(once, [] {
    TIFFSetErrorHandler(OnTiffError);
    TIFFSetWarningHandler(OnTiffWarning);
    previous_extender = TIFFSetTagExtender(ExtendTags);
  });
}

struct TiffCloser {
  void operator()(TIFF* tif) const { TIFFClose(tif); }
};

[[noreturn]] void Fail(const std::filesystem::path& path, const std::string& what) {
  const std::string reason = last_tiff_error.empty() ? "" : " (" + last_tiff_error + ")";
  last_tiff_error.clear();
  ThrowFileError(path, what + reason);
}

// A TIFF opened for reading, with the fields of its directory 0 that say how to read it.
struct OpenTiff {
  std::unique_ptr<TIFF, TiffCloser> tif;
  std::uint32_t width = 0, height = 0;
  std::uint16_t bits = 1, samples = 1, planar = PLANARCONFIG_CONTIG, format = SAMPLEFORMAT_UINT;
};

OpenTiff OpenForReading(const std::filesystem::path& path) {
  SetUpLibtiff();
  if (!std::filesystem::exists(path)) ThrowFileError(path, "file does not exist");
  last_tiff_error.clear();
  OpenTiff t;
  t.tif.reset(TIFFOpen(path.c_str(), "r"));
  if (!t.tif) Fail(path, "not a readable TIFF file");
  TIFFGetField(t.tif.get(), TIFFTAG_IMAGEWIDTH, &t.width);
  TIFFGetField(t.tif.get(), TIFFTAG_IMAGELENGTH, &t.height);
  TIFFGetFieldDefaulted(t.tif.get(), TIFFTAG_BITSPERSAMPLE, &t.bits);
  TIFFGetFieldDefaulted(t.tif.get(), TIFFTAG_SAMPLESPERPIXEL, &t.samples);
  TIFFGetFieldDefaulted(t.tif.get(), TIFFTAG_PLANARCONFIG, &t.planar);
  TIFFGetFieldDefaulted(t.tif.get(), TIFFTAG_SAMPLEFORMAT, &t.format);
  if (t.width == 0 || t.height == 0 || t.width > 65536 || t.height > 65536)
    Fail(path, "image size " + std::to_string(t.width) + "x" + std::to_string(t.height) +
                   " is not plausible");
  return t;
}

// The fields of an uncompressed grey image in strips, for writing.
void SetGreyImageFields(TIFF* tif, int width, int height, int bits, std::uint16_t format) {
  TIFFSetField(tif, TIFFTAG_IMAGEWIDTH, static_cast<std::uint32_t>(width));
  TIFFSetField(tif, TIFFTAG_IMAGELENGTH, static_cast<std::uint32_t>(height));
  TIFFSetField(tif, TIFFTAG_BITSPERSAMPLE, static_cast<std::uint16_t>(bits));
  if (format != SAMPLEFORMAT_UINT) TIFFSetField(tif, TIFFTAG_SAMPLEFORMAT, format);
  TIFFSetField(tif, TIFFTAG_SAMPLESPERPIXEL, static_cast<std::uint16_t>(1));
  TIFFSetField(tif, TIFFTAG_PHOTOMETRIC, PHOTOMETRIC_MINISBLACK);
  TIFFSetField(tif, TIFFTAG_PLANARCONFIG, PLANARCONFIG_CONTIG);
  TIFFSetField(tif, TIFFTAG_COMPRESSION, COMPRESSION_NONE);
  TIFFSetField(tif, TIFFTAG_ROWSPERSTRIP, TIFFDefaultStripSize(tif, 0));
}

}  // namespace

TiffImage ReadTiff(const std::filesystem::path& path) {
  OpenTiff opened = OpenForReading(path);
  TIFF* const tif = opened.tif.get();
  const std::uint32_t width = opened.width, height = opened.height;
  const std::uint16_t bits = opened.bits, samples = opened.samples, planar = opened.planar;
  if (bits != 8 && bits != 16)
    Fail(path, std::to_string(bits) + "-bit samples; expected 8- or 16-bit grey");
  if (TIFFIsTiled(tif)) Fail(path, "tiled TIFF; microscopes write strips (re-save it)");
  if (samples != 1 && (samples > 4 || planar != PLANARCONFIG_CONTIG))
    Fail(path, std::to_string(samples) + " samples per pixel; expected grey");

  // A strip past the end of the file is said in bytes here: libtiff's own message prints a
  // negative count as unsigned.
  std::error_code ec;
  const std::uintmax_t file_bytes = std::filesystem::file_size(path, ec);
  for (tstrile_t s = 0; !ec && s < TIFFNumberOfStrips(tif); ++s) {
    const std::uint64_t offset = TIFFGetStrileOffset(tif, s);
    const std::uint64_t bytes = TIFFGetStrileByteCount(tif, s);
    if (offset > file_bytes || bytes > file_bytes - offset)
      Fail(path, "strip " + std::to_string(s) + " lies at bytes " + std::to_string(offset) + "–" +
                     std::to_string(offset + bytes) + ", past the end of the file (" +
                     std::to_string(file_bytes) + " bytes): truncated or corrupt");
  }

  TiffImage image;
  image.width = static_cast<int>(width);
  image.height = static_cast<int>(height);
  image.bits = bits;
  image.pixels.resize(static_cast<std::size_t>(width) * height);
  const tmsize_t line_bytes = TIFFScanlineSize(tif);
  if (line_bytes < static_cast<tmsize_t>(width) * samples * (bits / 8))
    Fail(path, "scanline size disagrees with the image size");
  std::vector<std::uint8_t> line(static_cast<std::size_t>(line_bytes));
  for (std::uint32_t row = 0; row < height; ++row) {
    if (TIFFReadScanline(tif, line.data(), row) < 0)
      Fail(path, "truncated or corrupt at row " + std::to_string(row));
    for (std::uint32_t col = 0; col < width; ++col) {
      std::uint16_t value[4] = {0, 0, 0, 0};
      for (int s = 0; s < samples; ++s) {
        const std::size_t i = static_cast<std::size_t>(col) * samples + s;
        if (bits == 8) {
          value[s] = line[i];
        } else {
          std::memcpy(&value[s], &line[2 * i], 2);  // libtiff gives native byte order
        }
      }
      // Colour files of grey pixels are their grey; an alpha sample (the fourth) is ignored.
      for (int s = 1; s < std::min<int>(samples, 3); ++s)
        if (value[s] != value[0])
          Fail(path, "is a colour image (pixel " + std::to_string(col) + "," + std::to_string(row) +
                         "); expected grey");
      image.pixels[static_cast<std::size_t>(row) * width + col] = value[0];
    }
  }
  for (const int tag : {kZeissTag, kThermoFisherTag, kTescanTag}) {
    std::uint32_t count = 0;
    const char* text = nullptr;
    if (TIFFGetField(tif, static_cast<ttag_t>(tag), &count, &text) == 1 && text && count > 0) {
      std::string value(text, count);
      while (!value.empty() && value.back() == '\0') value.pop_back();
      image.texts[tag] = std::move(value);
    }
  }
  return image;
}

void WriteTiff(const std::filesystem::path& path, const TiffImage& image) {
  SetUpLibtiff();
  if ((image.bits != 8 && image.bits != 16) || image.width <= 0 || image.height <= 0 ||
      image.pixels.size() != static_cast<std::size_t>(image.width) * image.height)
    throw std::logic_error("WriteTiff: bad image");
  WriteAtomically(path, [&](const std::filesystem::path& temporary) {
    last_tiff_error.clear();
    std::unique_ptr<TIFF, TiffCloser> tif(TIFFOpen(temporary.c_str(), "w"));
    if (!tif) Fail(path, "cannot create TIFF");
    SetGreyImageFields(tif.get(), image.width, image.height, image.bits, SAMPLEFORMAT_UINT);
    for (const auto& [tag, text] : image.texts) {
      // With its NUL, as an ASCII field's count includes it.
      TIFFSetField(tif.get(), static_cast<ttag_t>(tag), static_cast<std::uint32_t>(text.size() + 1),
                   text.c_str());
    }
    const int bytes = image.bits / 8;
    std::vector<std::uint8_t> line(static_cast<std::size_t>(image.width) * bytes);
    for (int row = 0; row < image.height; ++row) {
      for (int col = 0; col < image.width; ++col) {
        const std::uint16_t v = image.at(row, col);
        if (bytes == 1) {
          line[col] = static_cast<std::uint8_t>(v);
        } else {
          std::memcpy(&line[2 * col], &v, 2);
        }
      }
      if (TIFFWriteScanline(tif.get(), line.data(), static_cast<std::uint32_t>(row)) < 0)
        Fail(path, "cannot write row " + std::to_string(row));
    }
    if (!TIFFWriteDirectory(tif.get())) Fail(path, "cannot write the TIFF directory");
  });
}

FloatImage ReadFloatTiff(const std::filesystem::path& path) {
  OpenTiff opened = OpenForReading(path);
  TIFF* const tif = opened.tif.get();
  const std::uint32_t width = opened.width, height = opened.height;
  const std::uint16_t bits = opened.bits, samples = opened.samples, format = opened.format;
  if (bits != 32 || format != SAMPLEFORMAT_IEEEFP || samples != 1)
    Fail(path, "expected one 32-bit float sample per pixel (a depth map), found " +
                   std::to_string(samples) + " sample(s) of " + std::to_string(bits) + " bits" +
                   (format == SAMPLEFORMAT_IEEEFP ? " (float)" : " (integer)"));
  if (TIFFIsTiled(tif)) Fail(path, "tiled TIFF; expected strips (re-save it)");
  if (TIFFScanlineSize(tif) < static_cast<tmsize_t>(width) * 4)
    Fail(path, "scanline size disagrees with the image size");
  std::vector<std::uint8_t> line(static_cast<std::size_t>(TIFFScanlineSize(tif)));
  FloatImage image(height, width);
  for (std::uint32_t row = 0; row < height; ++row) {
    if (TIFFReadScanline(tif, line.data(), row) < 0)
      Fail(path, "truncated or corrupt at row " + std::to_string(row));
    std::memcpy(image.row(row).data(), line.data(), static_cast<std::size_t>(width) * 4);
  }
  return image;
}

std::optional<double> ReadTiffPixelSizeUm(const std::filesystem::path& path) {
  const OpenTiff opened = OpenForReading(path);
  float resolution = 0;
  std::uint16_t unit = RESUNIT_NONE;
  if (!TIFFGetField(opened.tif.get(), TIFFTAG_XRESOLUTION, &resolution) || !(resolution > 0))
    return std::nullopt;
  TIFFGetFieldDefaulted(opened.tif.get(), TIFFTAG_RESOLUTIONUNIT, &unit);
  if (unit == RESUNIT_CENTIMETER) return 1e4 / resolution;
  if (unit == RESUNIT_INCH) return 25.4e3 / resolution;
  return std::nullopt;
}

void WriteFloatTiff(const std::filesystem::path& path, const FloatImage& image, double pixel_um,
                    const std::string& description) {
  SetUpLibtiff();
  if (image.size() == 0) throw std::logic_error("WriteFloatTiff: empty image");
  WriteAtomically(path, [&](const std::filesystem::path& temporary) {
    last_tiff_error.clear();
    std::unique_ptr<TIFF, TiffCloser> tif(TIFFOpen(temporary.c_str(), "w"));
    if (!tif) Fail(path, "cannot create TIFF");
    SetGreyImageFields(tif.get(), static_cast<int>(image.cols()), static_cast<int>(image.rows()),
                       32, SAMPLEFORMAT_IEEEFP);
    if (pixel_um > 0) {
      TIFFSetField(tif.get(), TIFFTAG_RESOLUTIONUNIT, RESUNIT_CENTIMETER);
      TIFFSetField(tif.get(), TIFFTAG_XRESOLUTION, static_cast<float>(1e4 / pixel_um));
      TIFFSetField(tif.get(), TIFFTAG_YRESOLUTION, static_cast<float>(1e4 / pixel_um));
    }
    if (!description.empty())
      TIFFSetField(tif.get(), TIFFTAG_IMAGEDESCRIPTION, description.c_str());
    std::vector<float> line(static_cast<std::size_t>(image.cols()));
    for (Eigen::Index row = 0; row < image.rows(); ++row) {
      std::memcpy(line.data(), image.row(row).data(), line.size() * 4);
      if (TIFFWriteScanline(tif.get(), line.data(), static_cast<std::uint32_t>(row)) < 0)
        Fail(path, "cannot write row " + std::to_string(row));
    }
    if (!TIFFWriteDirectory(tif.get())) Fail(path, "cannot write the TIFF directory");
  });
}

}  // namespace semfield
