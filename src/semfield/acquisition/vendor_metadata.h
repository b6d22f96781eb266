#pragma once
// What a microscope records about an image, from its vendor's own text (docs/import.md lists
// the fields each parser reads): one struct, filled as far as the text allows, by one
// parser per vendor; and the same text written back, for the simulator's vendor files.
#include <map>
#include <optional>
#include <string>
#include <string_view>

#include "semfield/core/enum_names.h"

namespace semfield {

enum class Vendor { kZeiss, kThermoFisher, kTescan, kHitachi, kJeol };
template <>
struct EnumNames<Vendor> {
  static constexpr std::string_view kWhat = "vendor";
  static constexpr EnumName<Vendor> kNames[] = {{Vendor::kZeiss, "zeiss"},
                                                {Vendor::kThermoFisher, "fei"},
                                                {Vendor::kTescan, "tescan"},
                                                {Vendor::kHitachi, "hitachi"},
                                                {Vendor::kJeol, "jeol"}};
};

// Which detector signal an image is: the SE image or one BSE segment (1-based).
struct Channel {
  bool se = false;
  int segment = 0;  // 1..4 for Q1..Q4 (3Q: segments A, B, C are 1, 2, 3); 0: not a segment

  bool Known() const { return se || segment > 0; }
  std::string Name() const;  // "SE", "Q2", or "unknown"
};
// "SE", "Q1".."Q4" (any case); nullopt for anything else.
std::optional<Channel> ParseChannel(std::string_view text);

struct AcquisitionMetadata {
  Vendor vendor = Vendor::kZeiss;
  std::optional<double> pixel_size_um;  // of the stored pixel
  std::optional<double> tilt_deg;       // stage tilt
  std::optional<double> rotation_deg;   // stage rotation about its normal
  std::optional<double> working_distance_mm;
  std::optional<double> voltage_kv;
  std::optional<double> magnification;
  std::optional<double> scan_rotation_deg;
  std::optional<bool> tilt_correction;  // the vendor's tilt-corrected (foreshortening) scan
  std::string detector;                 // the vendor's name of the signal ("SE2", "ABS")
  std::optional<Channel> channel;
  // Set when the fields name more than one signal ("DP_4QBSD_Q1 and DP_4QBSD_Q3 are both On").
  std::string channel_conflict;
  std::optional<int> image_width, image_height;  // the image without the data bar
  std::optional<int> data_bar_rows;              // rows below the image
  std::string acquired;                          // date and time as the vendor writes them
  // Every field read, by the vendor's key, as its text: for the import report.
  std::map<std::string, std::string> fields;
};

// ZEISS SmartSEM (TIFF tag 34118): Latin-1 or UTF-8 text, CRLF or LF; unlabelled numbers,
// then pairs of a KEY line and a "Label = value unit" line. InputError ("<what>: ...") for
// a value that does not read as its field's kind.
AcquisitionMetadata ParseZeissMetadata(std::string_view text, const std::string& what);
// Thermo Fisher / FEI (tag 34682): INI text, SI units (m, V, radians).
AcquisitionMetadata ParseThermoFisherMetadata(std::string_view text, const std::string& what);
// TESCAN (tag 50431 or the sidecar .hdr): INI text, [MAIN] and [SEM] sections.
AcquisitionMetadata ParseTescanMetadata(std::string_view text, const std::string& what);
// Hitachi (sidecar FILE.txt, [SemImageFile]): PixelSize (nm), DataSize, StagePositionT/R,
// WorkingDistance, AcceleratingVoltage, SignalName.
AcquisitionMetadata ParseHitachiMetadata(std::string_view text, const std::string& what);
// JEOL (sidecar FILE.txt): $$SM_MICRON_MARKER over $$SM_MICRON_BAR pixels gives the pixel
// size; $CM_FULL_SIZE, $CM_SIGNAL, $CM_ACCEL_VOLT, $$SM_WD. No stage tilt (views.csv).
AcquisitionMetadata ParseJeolMetadata(std::string_view text, const std::string& what);
// Any of the above, for text in UTF-8 or, where it is not valid UTF-8, Latin-1 (what vendor
// software writes): the fields come out as UTF-8.
AcquisitionMetadata ParseMetadata(Vendor vendor, std::string_view text, const std::string& what);
// The vendor that writes its metadata next to the image (TESCAN .hdr, Hitachi and JEOL
// .txt), recognised by the text; nullopt for anything else.
std::optional<Vendor> SidecarVendor(std::string_view text);

// `acquired` as seconds, for telling apart views taken at one stage position: since 1970-01-01
// when it holds a date (2026-12-17, 2026/12/17, 17.12.2026, 12/17/2026 as Thermo Fisher
// writes it, 17 Dec 2026), else since midnight; the time as 14:22:05 or 02:22:05 PM (seconds
// optional). nullopt when no time reads.
std::optional<double> AcquisitionSeconds(std::string_view acquired);

// The vendor's text for these fields, as its microscope writes it (what the parsers read;
// JEOL's has no stage tilt).
std::string FormatMetadata(const AcquisitionMetadata& metadata);

}  // namespace semfield
