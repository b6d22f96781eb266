#include "semfield/io/manifest.h"

#include <cmath>
#include <set>
#include <utility>

#include <yaml-cpp/yaml.h>

#include "semfield/core/error.h"
#include "semfield/io/atomic_file.h"
#include "semfield/io/yaml_file.h"

namespace semfield {

int SegmentCount(DetectorType type) { return type == DetectorType::k4Q ? 4 : 3; }

std::vector<double> DefaultSegmentAzimuthsDeg(DetectorType type) {
  if (type == DetectorType::k4Q) return {-65.0, 205.0, 115.0, 25.0};
  return {90.0, 210.0, 330.0};
}

std::string LengthUnit(const Manifest& manifest) {
  if (manifest.um_per_unit) return "µm";
  return manifest.scene_in_pixels ? "px" : "scene units";
}

void Manifest::Check() const {
  auto positive = [](const std::optional<double>& v) {
    return !v || (*v > 0 && std::isfinite(*v));
  };
  if (!positive(pixel_size_um)) ThrowSettingError("pixel_size_um", "must be positive");
  if (!positive(um_per_unit)) ThrowSettingError("um_per_unit", "must be positive");
  if (scene_in_pixels && (um_per_unit || pixel_size_um))
    ThrowSettingError("scene_unit",
                      "px (a scene in pixels) contradicts a known um_per_unit or pixel_size_um");
  if (!positive(working_distance_mm))
    ThrowSettingError("working_distance_mm", "must be positive (mm)");
  if (static_cast<int>(segment_azimuths_deg.size()) != SegmentCount(detector)) {
    ThrowSettingError("segment_azimuths_deg",
                      "has " + std::to_string(segment_azimuths_deg.size()) + " angles, detector " +
                          std::string(ToString(detector)) + " has " +
                          std::to_string(SegmentCount(detector)) + " segments");
  }
  for (double a : segment_azimuths_deg)
    if (!std::isfinite(a)) ThrowSettingError("segment_azimuths_deg", "angles must be finite");
  if (!segment_azimuths_sigma_deg.empty() &&
      segment_azimuths_sigma_deg.size() != segment_azimuths_deg.size())
    ThrowSettingError("segment_azimuths_sigma_deg", "needs one value per segment azimuth");
  for (double s : segment_azimuths_sigma_deg)
    if (!(s >= 0)) ThrowSettingError("segment_azimuths_sigma_deg", "must be finite and >= 0");
  if (bse_intensity_scale && !(*bse_intensity_scale > 0 && std::isfinite(*bse_intensity_scale)))
    ThrowSettingError("bse_intensity_scale", "must be a finite positive factor");
  if (detector_guess) {
    const std::pair<const char*, const std::vector<double>*> parts[] = {
        {"detector_guess.c", &detector_guess->c},
        {"detector_guess.d", &detector_guess->d},
        {"detector_guess.e", &detector_guess->e}};
    for (const auto& [key, values] : parts) {
      if (values->size() != segment_azimuths_deg.size())
        ThrowSettingError(key, "needs one value per segment azimuth");
      for (double v : *values)
        if (!std::isfinite(v)) ThrowSettingError(key, "must be finite");
    }
  }
  if (scene_box) scene_box->Check();
}

std::optional<std::filesystem::path> FindManifest(const std::filesystem::path& dataset) {
  for (const char* name : {"scene.yaml", "scene.json"})
    if (std::filesystem::exists(dataset / name)) return dataset / name;
  return std::nullopt;
}

namespace {

Eigen::Vector3d ReadVector3(const YAML::Node& node, const std::string& key) {
  if (!node.IsSequence() || node.size() != 3) ThrowSettingError(key, "must be a list of 3 numbers");
  return {node[0].as<double>(), node[1].as<double>(), node[2].as<double>()};
}

}  // namespace

namespace {

Manifest FromYaml(const YAML::Node& root, const std::string& what) {
  if (!root.IsMap()) throw InputError(what + ": must hold a mapping of keys");
  static const std::set<std::string> kKeys = {"format",
                                              "name",
                                              "projection",
                                              "pixel_size_um",
                                              "um_per_unit",
                                              "scene_unit",
                                              "working_distance_mm",
                                              "detector",
                                              "segment_azimuths_deg",
                                              "segment_azimuths_source",
                                              "segment_azimuths_sigma_deg",
                                              "detector_guess",
                                              "bse_intensity_scale",
                                              "specimen_class",
                                              "se_images",
                                              "truth",
                                              "scene_box"};
  Manifest m;
  try {
    for (const auto& entry : root) {
      const std::string key = entry.first.as<std::string>();
      if (!kKeys.count(key)) {
        std::string valid;
        for (const auto& k : kKeys) valid += (valid.empty() ? "" : ", ") + k;
        ThrowSettingError(key, "unknown key (valid: " + valid + ")");
      }
    }
    auto key_error = [&](const char* key, auto&& read) {
      try {
        read();
      } catch (const YAML::Exception& e) {
        ThrowSettingError(key, std::string("bad value: ") + e.what());
      }
    };
    if (root["name"]) key_error("name", [&] { m.name = root["name"].as<std::string>(); });
    if (root["projection"])
      m.projection = ParseEnum<Projection>(root["projection"].as<std::string>());
    if (root["pixel_size_um"])
      key_error("pixel_size_um", [&] { m.pixel_size_um = root["pixel_size_um"].as<double>(); });
    if (root["um_per_unit"])
      key_error("um_per_unit", [&] { m.um_per_unit = root["um_per_unit"].as<double>(); });
    if (root["scene_unit"]) {
      std::string unit;
      key_error("scene_unit", [&] { unit = root["scene_unit"].as<std::string>(); });
      if (unit != "px")
        ThrowSettingError("scene_unit",
                          "'" + unit + "' is not a unit (px, or leave it out: um_per_unit says)");
      m.scene_in_pixels = true;
    }
    if (root["working_distance_mm"])
      key_error("working_distance_mm",
                [&] { m.working_distance_mm = root["working_distance_mm"].as<double>(); });
    if (root["detector"]) {
      m.detector = ParseEnum<DetectorType>(root["detector"].as<std::string>());
      m.segment_azimuths_deg = DefaultSegmentAzimuthsDeg(m.detector);
    }
    if (root["segment_azimuths_deg"]) {
      key_error("segment_azimuths_deg", [&] {
        m.segment_azimuths_deg = root["segment_azimuths_deg"].as<std::vector<double>>();
      });
      m.segment_azimuths_source = AzimuthSource::kGiven;
    }
    if (root["segment_azimuths_source"])
      m.segment_azimuths_source =
          ParseEnum<AzimuthSource>(root["segment_azimuths_source"].as<std::string>());
    if (root["segment_azimuths_sigma_deg"]) {
      key_error("segment_azimuths_sigma_deg", [&] {
        m.segment_azimuths_sigma_deg = root["segment_azimuths_sigma_deg"].as<std::vector<double>>();
      });
    }
    if (root["bse_intensity_scale"])
      key_error("bse_intensity_scale",
                [&] { m.bse_intensity_scale = root["bse_intensity_scale"].as<double>(); });
    if (const YAML::Node guess = root["detector_guess"]) {
      key_error("detector_guess", [&] {
        if (!guess.IsMap() || !guess["c"] || !guess["d"] || !guess["e"] || guess.size() != 3)
          ThrowSettingError("detector_guess", "must be a mapping of c, d and e");
        m.detector_guess = DetectorGuess{guess["c"].as<std::vector<double>>(),
                                         guess["d"].as<std::vector<double>>(),
                                         guess["e"].as<std::vector<double>>()};
      });
    }
    if (root["specimen_class"])
      m.specimen = ParseEnum<SpecimenClass>(root["specimen_class"].as<std::string>());
    if (root["se_images"])
      key_error("se_images", [&] { m.se_images = root["se_images"].as<bool>(); });
    if (root["truth"]) key_error("truth", [&] { m.truth = root["truth"].as<std::string>(); });
    if (const YAML::Node box = root["scene_box"]) {
      key_error("scene_box", [&] {
        m.scene_box = SceneBox{ReadVector3(box["lo"], "scene_box.lo"),
                               ReadVector3(box["hi"], "scene_box.hi")};
      });
    }
    m.Check();
  } catch (const InputError& e) {
    throw InputError(what + ": " + e.what());
  } catch (const YAML::Exception& e) {
    throw InputError(what + ": " + e.what());
  }
  return m;
}

}  // namespace

Manifest ParseManifest(std::string_view text, const std::string& what) {
  return FromYaml(ParseYaml(text, what), what);
}

Manifest ReadManifest(const std::filesystem::path& path) {
  return FromYaml(ReadYamlFile(path), path.string());
}

void WriteManifest(const std::filesystem::path& path, const Manifest& m) {
  m.Check();
  YAML::Emitter out;
  out.SetDoublePrecision(17);
  out << YAML::BeginMap;
  out << YAML::Key << "format" << YAML::Value << "semfield-scene/1";
  if (!m.name.empty()) out << YAML::Key << "name" << YAML::Value << m.name;
  out << YAML::Key << "projection" << YAML::Value << std::string(ToString(m.projection));
  if (m.pixel_size_um) out << YAML::Key << "pixel_size_um" << YAML::Value << *m.pixel_size_um;
  if (m.um_per_unit) out << YAML::Key << "um_per_unit" << YAML::Value << *m.um_per_unit;
  if (m.scene_in_pixels) out << YAML::Key << "scene_unit" << YAML::Value << "px";
  if (m.working_distance_mm)
    out << YAML::Key << "working_distance_mm" << YAML::Value << *m.working_distance_mm;
  out << YAML::Key << "detector" << YAML::Value << std::string(ToString(m.detector));
  out << YAML::Key << "segment_azimuths_deg" << YAML::Value << YAML::Flow << m.segment_azimuths_deg;
  out << YAML::Key << "segment_azimuths_source" << YAML::Value
      << std::string(ToString(m.segment_azimuths_source));
  if (!m.segment_azimuths_sigma_deg.empty())
    out << YAML::Key << "segment_azimuths_sigma_deg" << YAML::Value << YAML::Flow
        << m.segment_azimuths_sigma_deg;
  if (m.detector_guess) {
    out << YAML::Key << "detector_guess" << YAML::Value << YAML::BeginMap;
    out << YAML::Key << "c" << YAML::Value << YAML::Flow << m.detector_guess->c;
    out << YAML::Key << "d" << YAML::Value << YAML::Flow << m.detector_guess->d;
    out << YAML::Key << "e" << YAML::Value << YAML::Flow << m.detector_guess->e;
    out << YAML::EndMap;
  }
  if (m.bse_intensity_scale)
    out << YAML::Key << "bse_intensity_scale" << YAML::Value << *m.bse_intensity_scale;
  out << YAML::Key << "specimen_class" << YAML::Value << std::string(ToString(m.specimen));
  out << YAML::Key << "se_images" << YAML::Value << m.se_images;
  if (m.truth) out << YAML::Key << "truth" << YAML::Value << *m.truth;
  if (m.scene_box) {
    const auto& b = *m.scene_box;
    out << YAML::Key << "scene_box" << YAML::Value << YAML::BeginMap;
    out << YAML::Key << "lo" << YAML::Value << YAML::Flow
        << std::vector<double>{b.lo.x(), b.lo.y(), b.lo.z()};
    out << YAML::Key << "hi" << YAML::Value << YAML::Flow
        << std::vector<double>{b.hi.x(), b.hi.y(), b.hi.z()};
    out << YAML::EndMap;
  }
  out << YAML::EndMap;
  WriteTextAtomically(path, std::string(out.c_str()) + "\n");
}

}  // namespace semfield
