#include "semfield/acquisition/vendor_metadata.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdlib>
#include <numbers>
#include <vector>

#include <fmt/format.h>

#include "semfield/core/error.h"
#include "semfield/core/text.h"

namespace semfield {
namespace {

constexpr double kDegPerRad = 180.0 / std::numbers::pi;

std::vector<std::string_view> Lines(std::string_view text) {
  std::vector<std::string_view> lines;
  while (!text.empty()) {
    const auto end = text.find('\n');
    std::string_view line = text.substr(0, end);
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    lines.push_back(line);
    if (end == std::string_view::npos) break;
    text.remove_prefix(end + 1);
  }
  return lines;
}

// A number and what follows it ("55.82 nm" → 55.82, "nm"); µ (Latin-1 or UTF-8) and ° are
// kept as "u" and "deg".
struct Quantity {
  double value = 0;
  std::string unit;
};
Quantity ReadQuantity(std::string_view text, const std::string& field, const std::string& what) {
  const std::string s(Trim(text));
  char* end = nullptr;
  const double value = std::strtod(s.c_str(), &end);
  if (end == s.c_str() || !std::isfinite(value))
    throw InputError(what + ": field " + field + " = '" + s + "' is not a number");
  std::string unit;
  for (const char* p = end; *p; ++p) {
    const unsigned char c = static_cast<unsigned char>(*p);
    if (c == 0xb5) {
      unit += 'u';  // µ, Latin-1
    } else if (c == 0xc2 && (static_cast<unsigned char>(p[1]) == 0xb5 ||
                             static_cast<unsigned char>(p[1]) == 0xb0)) {
      unit += static_cast<unsigned char>(p[1]) == 0xb5 ? "u" : "deg";  // µ, ° in UTF-8
      ++p;
    } else if (c == 0xb0) {
      unit += "deg";  // °, Latin-1
    } else if (!std::isspace(c)) {
      unit += static_cast<char>(c);
    }
  }
  return {value, unit};
}

double LengthInUm(const Quantity& q, const std::string& field, const std::string& what) {
  const std::string u = Lower(q.unit);
  if (u == "pm") return q.value * 1e-6;
  if (u == "nm") return q.value * 1e-3;
  if (u == "um") return q.value;
  if (u == "mm") return q.value * 1e3;
  if (u == "m") return q.value * 1e6;
  throw InputError(what + ": field " + field + " has unit '" + q.unit +
                   "', expected pm, nm, µm, mm or m");
}

double AngleInDeg(const Quantity& q, const std::string& field, const std::string& what) {
  const std::string u = Lower(q.unit);
  if (u == "deg" || u.empty()) return q.value;
  if (u == "rad") return q.value * kDegPerRad;
  throw InputError(what + ": field " + field + " has unit '" + q.unit + "', expected °");
}

std::optional<bool> OnOff(std::string_view text) {
  const std::string v = Lower(Trim(text));
  if (v == "on" || v == "yes" || v == "true" || v == "1") return true;
  if (v == "off" || v == "no" || v == "false" || v == "0") return false;
  return std::nullopt;
}

// SE detectors by their vendors' names; everything else is a BSE detector.
bool IsSeDetector(std::string_view name) {
  const std::string n = Lower(Trim(name));
  for (const char* se : {"se", "se1", "se2", "inlens", "in-lens", "etd", "tld", "sesi", "e-t",
                         "everhart-thornley", "ise", "lvd"}) {
    if (n == se) return true;
  }
  return false;
}

// ---- ZEISS -------------------------------------------------------------------------------

// KEY → the value of its "Label = value" (or "Label :value") line.
std::map<std::string, std::string> ZeissPairs(std::string_view text) {
  std::map<std::string, std::string> pairs;
  const std::vector<std::string_view> lines = Lines(text);
  auto is_key = [](std::string_view line) {
    if (line.size() < 3) return false;
    for (char c : line)
      if (!(std::isupper(static_cast<unsigned char>(c)) ||
            std::isdigit(static_cast<unsigned char>(c)) || c == '_'))
        return false;
    return line.find('_') != std::string_view::npos;
  };
  for (std::size_t i = 0; i + 1 < lines.size(); ++i) {
    if (!is_key(lines[i])) continue;
    const std::string_view next = lines[i + 1];
    auto sep = next.find(" = ");
    std::size_t skip = 3;
    if (sep == std::string_view::npos) {
      sep = next.find(" :");
      skip = 2;
    }
    if (sep == std::string_view::npos) continue;
    pairs.emplace(std::string(lines[i]), std::string(Trim(next.substr(sep + skip))));
    ++i;
  }
  return pairs;
}

}  // namespace

std::string Channel::Name() const {
  if (se) return "SE";
  if (segment > 0) return "Q" + std::to_string(segment);
  return "unknown";
}

std::optional<Channel> ParseChannel(std::string_view text) {
  const std::string t = Lower(Trim(text));
  if (t == "se") return Channel{true, 0};
  if (t.size() == 2 && t[0] == 'q' && t[1] >= '1' && t[1] <= '4') return Channel{false, t[1] - '0'};
  return std::nullopt;
}

AcquisitionMetadata ParseZeissMetadata(std::string_view text, const std::string& what) {
  AcquisitionMetadata m;
  m.vendor = Vendor::kZeiss;
  m.fields = ZeissPairs(text);
  const auto& f = m.fields;
  auto get = [&](const char* key) -> const std::string* {
    const auto it = f.find(key);
    return it == f.end() ? nullptr : &it->second;
  };
  if (auto v = get("AP_IMAGE_PIXEL_SIZE"))
    m.pixel_size_um =
        LengthInUm(ReadQuantity(*v, "AP_IMAGE_PIXEL_SIZE", what), "AP_IMAGE_PIXEL_SIZE", what);
  if (auto v = get("AP_STAGE_AT_T"))
    m.tilt_deg = AngleInDeg(ReadQuantity(*v, "AP_STAGE_AT_T", what), "AP_STAGE_AT_T", what);
  if (auto v = get("AP_STAGE_AT_R"))
    m.rotation_deg = AngleInDeg(ReadQuantity(*v, "AP_STAGE_AT_R", what), "AP_STAGE_AT_R", what);
  if (auto v = get("AP_WD"))
    m.working_distance_mm = LengthInUm(ReadQuantity(*v, "AP_WD", what), "AP_WD", what) / 1e3;
  if (auto v = get("AP_ACTUALKV")) {
    const Quantity q = ReadQuantity(*v, "AP_ACTUALKV", what);
    m.voltage_kv = Lower(q.unit) == "v" ? q.value / 1e3 : q.value;
  }
  if (auto v = get("AP_MAG")) {
    const Quantity q = ReadQuantity(*v, "AP_MAG", what);
    const std::string u = Lower(q.unit);
    m.magnification = q.value * (u.rfind("k", 0) == 0 ? 1e3 : u.rfind("m", 0) == 0 ? 1e6 : 1.0);
  }
  if (auto v = get("AP_SCANROTATION"))
    m.scan_rotation_deg =
        AngleInDeg(ReadQuantity(*v, "AP_SCANROTATION", what), "AP_SCANROTATION", what);
  if (auto v = get("DP_TILT_CORRECTION")) m.tilt_correction = OnOff(*v);
  if (auto v = get("DP_IMAGE_STORE")) {
    int w = 0, h = 0;
    if (std::sscanf(v->c_str(), "%d * %d", &w, &h) != 2 || w <= 0 || h <= 0)
      throw InputError(what + ": field DP_IMAGE_STORE = '" + *v + "' is not 'width * height'");
    m.image_width = w;
    m.image_height = h;
  }
  if (auto v = get("DP_DETECTOR_CHANNEL")) {
    m.detector = *v;
    if (IsSeDetector(*v)) {
      m.channel = Channel{true, 0};
    } else {
      std::vector<std::string> on;
      int segment = 0;
      for (int q = 1; q <= 4; ++q) {
        const std::string key = "DP_4QBSD_Q" + std::to_string(q);
        const std::string* flag = get(key.c_str());
        if (flag && OnOff(*flag).value_or(false)) {
          on.push_back(key);
          segment = q;
        }
      }
      if (on.size() == 1) m.channel = Channel{false, segment};
      if (on.size() > 1) m.channel_conflict = fmt::format("{} are all On", fmt::join(on, ", "));
    }
  }
  const std::string* date = get("AP_DATE");
  const std::string* time = get("AP_TIME");
  m.acquired = (date ? *date : "") + (date && time ? " " : "") + (time ? *time : "");
  return m;
}

namespace {

// ---- INI (Thermo Fisher, TESCAN) ---------------------------------------------------------

// "Section.Key" → value.
std::map<std::string, std::string> IniPairs(std::string_view text) {
  std::map<std::string, std::string> pairs;
  std::string section;
  for (std::string_view line : Lines(text)) {
    line = Trim(line);
    if (line.empty() || line[0] == ';' || line[0] == '#') continue;
    if (line.front() == '[' && line.back() == ']') {
      section = std::string(Trim(line.substr(1, line.size() - 2)));
      continue;
    }
    const auto eq = line.find('=');
    if (eq == std::string_view::npos) continue;
    pairs.emplace(section + "." + std::string(Trim(line.substr(0, eq))),
                  std::string(Trim(line.substr(eq + 1))));
  }
  return pairs;
}

double IniNumber(const std::map<std::string, std::string>& f, const std::string& key,
                 const std::string& what) {
  return ReadQuantity(f.at(key), key, what).value;
}

// A number of pixels or rows: whole and in [0, 65536] (a TIFF's largest side).
int IniCount(const std::map<std::string, std::string>& f, const std::string& key,
             const std::string& what) {
  const double v = IniNumber(f, key, what);
  if (!(v >= 0 && v <= 65536) || v != std::floor(v))
    throw InputError(what + ": field " + key + " = '" + f.at(key) +
                     "' is not a whole number of pixels in [0, 65536]");
  return static_cast<int>(v);
}

}  // namespace

AcquisitionMetadata ParseThermoFisherMetadata(std::string_view text, const std::string& what) {
  AcquisitionMetadata m;
  m.vendor = Vendor::kThermoFisher;
  m.fields = IniPairs(text);
  const auto& f = m.fields;
  auto has = [&](const char* key) { return f.count(key) > 0; };
  auto number = [&](const char* key) { return IniNumber(f, key, what); };
  if (has("Scan.PixelWidth")) {
    m.pixel_size_um = number("Scan.PixelWidth") * 1e6;
    if (has("Scan.PixelHeight") &&
        std::abs(number("Scan.PixelHeight") * 1e6 - *m.pixel_size_um) > 1e-6 * *m.pixel_size_um)
      throw InputError(what + ": [Scan] PixelWidth and PixelHeight differ (non-square pixels)");
  }
  if (has("Stage.StageT")) m.tilt_deg = number("Stage.StageT") * kDegPerRad;
  if (has("Stage.StageR")) m.rotation_deg = number("Stage.StageR") * kDegPerRad;
  if (has("Stage.WorkingDistance")) m.working_distance_mm = number("Stage.WorkingDistance") * 1e3;
  if (has("Beam.HV")) m.voltage_kv = number("Beam.HV") / 1e3;
  if (has("Beam.ScanRotation")) m.scan_rotation_deg = number("Beam.ScanRotation") * kDegPerRad;
  if (has("EBeam.TiltCorrectionIsOn")) m.tilt_correction = OnOff(f.at("EBeam.TiltCorrectionIsOn"));
  if (has("Image.ResolutionX")) m.image_width = IniCount(f, "Image.ResolutionX", what);
  if (has("Image.ResolutionY")) m.image_height = IniCount(f, "Image.ResolutionY", what);
  if (has("PrivateFei.DatabarHeight"))
    m.data_bar_rows = IniCount(f, "PrivateFei.DatabarHeight", what);
  if (has("Detectors.Name")) {
    m.detector = f.at("Detectors.Name");
    if (IsSeDetector(m.detector)) {
      m.channel = Channel{true, 0};
    } else if (has("Detectors.Mode")) {
      // Segments A, B, C (D) of a segmented BSE detector.
      const std::string mode = Lower(f.at("Detectors.Mode"));
      if (mode.size() == 1 && mode[0] >= 'a' && mode[0] <= 'd')
        m.channel = Channel{false, mode[0] - 'a' + 1};
    }
  }
  const auto date = f.find("User.Date"), time = f.find("User.Time");
  if (date != f.end()) m.acquired = date->second;
  if (time != f.end()) m.acquired += (m.acquired.empty() ? "" : " ") + time->second;
  return m;
}

namespace {

// A detector name's segment: a trailing digit 1..4 ("BSE2", "BEI3"); 0 if none.
int TrailingSegment(std::string_view name) {
  const std::string n = Lower(Trim(name));
  return !n.empty() && n.back() >= '1' && n.back() <= '4' ? n.back() - '0' : 0;
}

std::optional<Channel> SegmentOfDetector(const std::string& name) {
  if (const int segment = TrailingSegment(name)) return Channel{false, segment};
  return std::nullopt;
}

std::optional<std::pair<int, int>> ReadSize(const std::string& text, const char* format) {
  int w = 0, h = 0;
  if (std::sscanf(text.c_str(), format, &w, &h) != 2 || w <= 0 || h <= 0) return std::nullopt;
  return std::pair{w, h};
}

}  // namespace

AcquisitionMetadata ParseTescanMetadata(std::string_view text, const std::string& what) {
  AcquisitionMetadata m;
  m.vendor = Vendor::kTescan;
  m.fields = IniPairs(text);
  const auto& f = m.fields;
  auto has = [&](const char* key) { return f.count(key) > 0; };
  auto number = [&](const char* key) { return IniNumber(f, key, what); };
  if (has("MAIN.PixelSizeX")) m.pixel_size_um = number("MAIN.PixelSizeX") * 1e6;
  if (has("MAIN.ImageStripSize")) m.data_bar_rows = IniCount(f, "MAIN.ImageStripSize", what);
  if (has("SEM.StageTilt")) m.tilt_deg = number("SEM.StageTilt");
  if (has("SEM.StageRotation")) m.rotation_deg = number("SEM.StageRotation");
  if (has("SEM.WD")) m.working_distance_mm = number("SEM.WD") * 1e3;
  if (has("SEM.HV")) m.voltage_kv = number("SEM.HV") / 1e3;
  if (has("SEM.ScanRotation")) m.scan_rotation_deg = number("SEM.ScanRotation");
  if (has("SEM.Detector")) {
    m.detector = f.at("SEM.Detector");
    if (IsSeDetector(m.detector)) {
      m.channel = Channel{true, 0};
    } else {
      m.channel = SegmentOfDetector(m.detector);
    }
  }
  const auto date = f.find("MAIN.Date"), time = f.find("MAIN.Time");
  if (date != f.end()) m.acquired = date->second;
  if (time != f.end()) m.acquired += (m.acquired.empty() ? "" : " ") + time->second;
  return m;
}

AcquisitionMetadata ParseHitachiMetadata(std::string_view text, const std::string& what) {
  AcquisitionMetadata m;
  m.vendor = Vendor::kHitachi;
  m.fields = IniPairs(text);
  auto get = [&](const char* key) -> const std::string* {
    const auto it = m.fields.find(std::string("SemImageFile.") + key);
    return it == m.fields.end() ? nullptr : &it->second;
  };
  if (auto v = get("PixelSize")) m.pixel_size_um = ReadQuantity(*v, "PixelSize", what).value * 1e-3;
  if (auto v = get("StagePositionT")) m.tilt_deg = ReadQuantity(*v, "StagePositionT", what).value;
  if (auto v = get("StagePositionR"))
    m.rotation_deg = ReadQuantity(*v, "StagePositionR", what).value;
  if (auto v = get("WorkingDistance")) {
    Quantity q = ReadQuantity(*v, "WorkingDistance", what);
    if (q.unit.empty()) q.unit = "um";
    m.working_distance_mm = LengthInUm(q, "WorkingDistance", what) / 1e3;
  }
  if (auto v = get("AcceleratingVoltage"))
    m.voltage_kv = ReadQuantity(*v, "AcceleratingVoltage", what).value / 1e3;
  if (auto v = get("Magnification"))
    m.magnification = ReadQuantity(*v, "Magnification", what).value;
  if (auto v = get("DataSize")) {
    const auto size = ReadSize(*v, "%dx%d");
    if (!size) throw InputError(what + ": field DataSize = '" + *v + "' is not 'WIDTHxHEIGHT'");
    m.image_width = size->first;
    m.image_height = size->second;
  }
  if (auto v = get("SignalName")) {
    m.detector = *v;
    m.channel = Lower(*v).rfind("se", 0) == 0 ? std::optional<Channel>(Channel{true, 0})
                                              : SegmentOfDetector(*v);
  }
  const std::string* date = get("Date");
  const std::string* time = get("Time");
  m.acquired = (date ? *date : "") + (date && time ? " " : "") + (time ? *time : "");
  return m;
}

AcquisitionMetadata ParseJeolMetadata(std::string_view text, const std::string& what) {
  AcquisitionMetadata m;
  m.vendor = Vendor::kJeol;
  for (std::string_view line : Lines(text)) {
    line = Trim(line);
    if (line.empty() || line[0] != '$') continue;
    const auto space = line.find_first_of(" \t");
    if (space == std::string_view::npos) continue;
    m.fields.emplace(std::string(line.substr(0, space)), std::string(Trim(line.substr(space))));
  }
  auto get = [&](const char* key) -> const std::string* {
    const auto it = m.fields.find(key);
    return it == m.fields.end() ? nullptr : &it->second;
  };
  const std::string* marker = get("$$SM_MICRON_MARKER");
  const std::string* bar = get("$$SM_MICRON_BAR");
  if (marker && bar) {
    Quantity length = ReadQuantity(*marker, "$$SM_MICRON_MARKER", what);
    if (length.unit.empty()) length.unit = "um";
    const double pixels = ReadQuantity(*bar, "$$SM_MICRON_BAR", what).value;
    if (!(pixels > 0)) throw InputError(what + ": field $$SM_MICRON_BAR must be positive");
    m.pixel_size_um = LengthInUm(length, "$$SM_MICRON_MARKER", what) / pixels;
  }
  if (auto v = get("$CM_FULL_SIZE")) {
    const auto size = ReadSize(*v, "%d %d");
    if (!size)
      throw InputError(what + ": field $CM_FULL_SIZE = '" + *v + "' is not 'WIDTH HEIGHT'");
    m.image_width = size->first;
    m.image_height = size->second;
  }
  if (auto v = get("$CM_ACCEL_VOLT")) m.voltage_kv = ReadQuantity(*v, "$CM_ACCEL_VOLT", what).value;
  if (auto v = get("$$SM_WD")) m.working_distance_mm = ReadQuantity(*v, "$$SM_WD", what).value;
  if (auto v = get("$CM_MAG")) m.magnification = ReadQuantity(*v, "$CM_MAG", what).value;
  if (auto v = get("$CM_SIGNAL")) {
    m.detector = *v;
    const std::string n = Lower(*v);
    m.channel = n.rfind("sei", 0) == 0 || n == "se" ? std::optional<Channel>(Channel{true, 0})
                                                    : SegmentOfDetector(*v);
  }
  const std::string* date = get("$CM_DATE");
  const std::string* time = get("$CM_TIME");
  m.acquired = (date ? *date : "") + (date && time ? " " : "") + (time ? *time : "");
  return m;
}

std::optional<Vendor> SidecarVendor(std::string_view text) {
  if (text.find("[SemImageFile]") != std::string_view::npos) return Vendor::kHitachi;
  if (text.find("$CM_FORMAT") != std::string_view::npos ||
      text.find("$$SM_MICRON_BAR") != std::string_view::npos)
    return Vendor::kJeol;
  if (text.find("[MAIN]") != std::string_view::npos) return Vendor::kTescan;
  return std::nullopt;
}

AcquisitionMetadata ParseMetadata(Vendor vendor, std::string_view raw, const std::string& what) {
  // Every field read is kept as text (and written to JSON): decoded once, as the vendor wrote it.
  const std::string decoded = AsUtf8(raw);
  const std::string_view text = decoded;
  switch (vendor) {
    case Vendor::kZeiss:
      return ParseZeissMetadata(text, what);
    case Vendor::kThermoFisher:
      return ParseThermoFisherMetadata(text, what);
    case Vendor::kTescan:
      return ParseTescanMetadata(text, what);
    case Vendor::kHitachi:
      return ParseHitachiMetadata(text, what);
    case Vendor::kJeol:
      return ParseJeolMetadata(text, what);
  }
  throw std::logic_error("ParseMetadata: unknown vendor");
}

std::string FormatMetadata(const AcquisitionMetadata& m) {
  std::string out;
  const double pixel_um = m.pixel_size_um.value_or(0);
  const double tilt = m.tilt_deg.value_or(0), rotation = m.rotation_deg.value_or(0);
  const double wd = m.working_distance_mm.value_or(0), kv = m.voltage_kv.value_or(0);
  const double scan = m.scan_rotation_deg.value_or(0);
  const int width = m.image_width.value_or(0), height = m.image_height.value_or(0);
  const Channel channel = m.channel.value_or(Channel{});
  switch (m.vendor) {
    case Vendor::kZeiss: {
      // As SmartSEM writes it: Latin-1 (° is 0xB0), CRLF.
      const std::string deg = "\xb0";
      auto pair = [&](const char* key, const std::string& line) {
        out += std::string(key) + "\r\n" + line + "\r\n";
      };
      out += "0\r\n0\r\n0\r\n0\r\n";
      pair("AP_IMAGE_PIXEL_SIZE", fmt::format("Image Pixel Size = {:.12g} nm", pixel_um * 1e3));
      pair("AP_PIXEL_SIZE", fmt::format("Pixel Size = {:.12g} nm", 2 * pixel_um * 1e3));
      pair("AP_STAGE_AT_T", fmt::format("Stage at T = {:.12g} {}", tilt, deg));
      pair("AP_STAGE_AT_R", fmt::format("Stage at R = {:.12g} {}", rotation, deg));
      pair("AP_WD", fmt::format("WD = {:.12g} mm", wd));
      pair("AP_ACTUALKV", fmt::format("EHT = {:.2f} kV", kv));
      pair("AP_MAG", fmt::format("Mag = {:.3g} K X", m.magnification.value_or(1000) / 1e3));
      pair("DP_DETECTOR_CHANNEL",
           "Signal A = " +
               (m.detector.empty() ? std::string(channel.se ? "SE2" : "4QBSD") : m.detector));
      for (int q = 1; q <= 4; ++q)
        pair(("DP_4QBSD_Q" + std::to_string(q)).c_str(),
             fmt::format("Q{} = {}", q, !channel.se && channel.segment == q ? "On" : "Off"));
      pair("DP_IMAGE_STORE", fmt::format("Store resolution = {} * {}", width, height));
      pair("AP_SCANROTATION", fmt::format("Scan Rotation = {:.12g} {}", scan, deg));
      pair("DP_TILT_CORRECTION",
           std::string("Tilt Corrn. = ") + (m.tilt_correction.value_or(false) ? "On" : "Off"));
      if (!m.acquired.empty()) pair("AP_TIME", "Time :" + m.acquired);
      out += "END\r\n";
      break;
    }
    case Vendor::kThermoFisher: {
      const char* segments = "ABCD";
      out += "[User]\r\nTime=" + m.acquired + "\r\n";
      out += fmt::format("[Beam]\r\nHV={:.12g}\r\nScanRotation={:.17g}\r\n", kv * 1e3,
                         scan / kDegPerRad);
      out += std::string("[EBeam]\r\nTiltCorrectionIsOn=") +
             (m.tilt_correction.value_or(false) ? "yes" : "no") + "\r\n";
      out +=
          fmt::format("[Stage]\r\nStageT={:.17g}\r\nStageR={:.17g}\r\nWorkingDistance={:.17g}\r\n",
                      tilt / kDegPerRad, rotation / kDegPerRad, wd / 1e3);
      out += fmt::format("[Scan]\r\nPixelWidth={:.17g}\r\nPixelHeight={:.17g}\r\n", pixel_um / 1e6,
                         pixel_um / 1e6);
      out += "[Detectors]\r\nName=" +
             (m.detector.empty() ? std::string(channel.se ? "ETD" : "ABS") : m.detector) + "\r\n";
      out += std::string("Mode=") +
             (channel.se ? "SE" : std::string(1, segments[std::max(channel.segment, 1) - 1])) +
             "\r\n";
      out += fmt::format("[Image]\r\nResolutionX={}\r\nResolutionY={}\r\n", width, height);
      out += fmt::format("[PrivateFei]\r\nDatabarHeight={}\r\n", m.data_bar_rows.value_or(0));
      break;
    }
    case Vendor::kTescan: {
      out += fmt::format(
          "[MAIN]\r\nPixelSizeX={:.17g}\r\nPixelSizeY={:.17g}\r\nImageStripSize={}\r\nTime={}\r\n",
          pixel_um / 1e6, pixel_um / 1e6, m.data_bar_rows.value_or(0), m.acquired);
      out += fmt::format(
          "[SEM]\r\nStageTilt={:.17g}\r\nStageRotation={:.17g}\r\nWD={:.17g}\r\nHV={:.12g}"
          "\r\nScanRotation={:.17g}\r\n",
          tilt, rotation, wd / 1e3, kv * 1e3, scan);
      out +=
          "Detector=" +
          (channel.se ? std::string("SE") : "BSE" + std::to_string(std::max(channel.segment, 1))) +
          "\r\n";
      break;
    }
    case Vendor::kHitachi: {
      out += "[SemImageFile]\r\nInstructName=semfield\r\n";
      out += fmt::format("DataSize={}x{}\r\nPixelSize={:.12g}\r\n", width, height, pixel_um * 1e3);
      out += "SignalName=" +
             (channel.se ? std::string("SE(U)")
                         : "BSE" + std::to_string(std::max(channel.segment, 1))) +
             "\r\n";
      out += fmt::format("AcceleratingVoltage={:.12g} Volt\r\nMagnification={:.6g}\r\n", kv * 1e3,
                         m.magnification.value_or(1000));
      out += fmt::format(
          "WorkingDistance={:.12g} um\r\nStagePositionR={:.17g}\r\nStagePositionT={:.17g}\r\n",
          wd * 1e3, rotation, tilt);
      out += "Time=" + m.acquired + "\r\n";
      break;
    }
    case Vendor::kJeol: {
      // A micron bar of 100 pixels; JEOL's text has no stage tilt.
      out += "$CM_FORMAT JEOL/SEM\r\n$CM_VERSION 1.0\r\n";
      out +=
          "$CM_SIGNAL " +
          (channel.se ? std::string("SEI") : "BEI" + std::to_string(std::max(channel.segment, 1))) +
          "\r\n";
      out += fmt::format("$CM_FULL_SIZE {} {}\r\n$CM_ACCEL_VOLT {:.12g}\r\n$CM_MAG {:.6g}\r\n",
                         width, height, kv, m.magnification.value_or(1000));
      out +=
          fmt::format("$$SM_MICRON_BAR 100\r\n$$SM_MICRON_MARKER {:.15g}um\r\n$$SM_WD {:.12g}\r\n",
                      100 * pixel_um, wd);
      out += "$CM_TIME " + m.acquired + "\r\n";
      break;
    }
  }
  return out;
}

namespace {

// Days from 1970-01-01 of a proleptic Gregorian date (H. Hinnant's days_from_civil).
long DaysFromCivil(long y, long m, long d) {
  y -= m <= 2;
  const long era = (y >= 0 ? y : y - 399) / 400;
  const long yoe = y - era * 400;
  const long doy = (153 * (m + (m > 2 ? -3 : 9)) + 2) / 5 + d - 1;
  const long doe = yoe * 365 + yoe / 4 - yoe / 100 + doy;
  return era * 146097 + doe - 719468;
}

}  // namespace

std::optional<double> AcquisitionSeconds(std::string_view acquired) {
  std::vector<std::string> tokens;
  std::string token;
  for (std::size_t i = 0; i <= acquired.size(); ++i) {
    const char c = i < acquired.size() ? acquired[i] : ' ';
    if (c == ' ' || c == '\t' || c == ',') {
      if (!token.empty()) tokens.push_back(token);
      token.clear();
    } else {
      token += c;
    }
  }
  auto numbers = [](const std::string& t, char separator) {
    std::vector<long> out;
    std::string part;
    for (std::size_t i = 0; i <= t.size(); ++i) {
      if (i == t.size() || t[i] == separator) {
        if (part.empty() || part.size() > 4 ||
            !std::all_of(part.begin(), part.end(), [](char c) { return c >= '0' && c <= '9'; }))
          return std::vector<long>{};
        out.push_back(std::stol(part));
        part.clear();
      } else {
        part += t[i];
      }
    }
    return out;
  };
  static const char* kMonths[] = {"jan", "feb", "mar", "apr", "may", "jun",
                                  "jul", "aug", "sep", "oct", "nov", "dec"};
  std::optional<long> day;
  std::optional<double> seconds;
  bool pm = false, am = false;
  for (std::size_t i = 0; i < tokens.size(); ++i) {
    const std::string t = Lower(tokens[i]);
    if (t == "pm") pm = true;
    if (t == "am") am = true;
    if (const auto hms = numbers(t, ':'); hms.size() == 2 || hms.size() == 3) {
      if (hms[0] < 24 && hms[1] < 60 && (hms.size() == 2 || hms[2] < 61))
        seconds = hms[0] * 3600.0 + hms[1] * 60.0 + (hms.size() == 3 ? hms[2] : 0);
      continue;
    }
    std::vector<long> ymd;
    for (const char separator : {'-', '/', '.'}) {
      const auto parts = numbers(t, separator);
      if (parts.size() != 3) continue;
      if (parts[0] > 31) {
        ymd = parts;  // year first
      } else if (separator == '/') {
        ymd = {parts[2], parts[0], parts[1]};  // month/day/year
      } else {
        ymd = {parts[2], parts[1], parts[0]};  // day.month.year
      }
    }
    // "17 Dec 2026"
    for (int m = 0; m < 12 && ymd.empty(); ++m) {
      if (t.rfind(kMonths[m], 0) != 0 || i == 0 || i + 1 >= tokens.size()) continue;
      const auto d = numbers(tokens[i - 1], ':'), y = numbers(tokens[i + 1], ':');
      if (d.size() == 1 && y.size() == 1) ymd = {y[0], m + 1, d[0]};
    }
    if (ymd.size() == 3 && ymd[1] >= 1 && ymd[1] <= 12 && ymd[2] >= 1 && ymd[2] <= 31)
      day = DaysFromCivil(ymd[0] < 100 ? ymd[0] + 2000 : ymd[0], ymd[1], ymd[2]);
  }
  if (!seconds) return std::nullopt;
  if (seconds && *seconds >= 12 * 3600.0 && am) *seconds -= 12 * 3600.0;
  if (seconds && *seconds < 12 * 3600.0 && pm) *seconds += 12 * 3600.0;
  return *seconds + (day ? *day * 86400.0 : 0.0);
}

}  // namespace semfield
