#include "semfield/io/dataset_fingerprint.h"

#include <cstring>
#include <fstream>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "semfield/core/error.h"
#include "semfield/io/atomic_file.h"

namespace semfield {
namespace {

// FNV-1a over 64-bit words (the tail byte by byte): a checksum against mix-ups, not an
// adversary; fast enough not to matter beside reading 37 full-size views.
class Checksum {
 public:
  void Add(const void* data, std::size_t bytes) {
    const auto* p = static_cast<const unsigned char*>(data);
    std::size_t i = 0;
    for (; i + 8 <= bytes; i += 8) {
      std::uint64_t word;
      std::memcpy(&word, p + i, 8);
      Mix(word);
    }
    for (; i < bytes; ++i) Mix(p[i]);
    Mix(bytes);
  }
  template <typename T>
  void AddValue(const T& value) {
    Add(&value, sizeof value);
  }
  template <typename M>
  void AddMatrix(const M& m) {
    Add(m.data(), static_cast<std::size_t>(m.size()) * sizeof(typename M::Scalar));
  }
  std::uint64_t value() const { return hash_; }

 private:
  void Mix(std::uint64_t word) {
    hash_ ^= word;
    hash_ *= 0x100000001b3ULL;
  }
  std::uint64_t hash_ = 0xcbf29ce484222325ULL;
};

std::string Hex(std::uint64_t v) { return fmt::format("{:016x}", v); }
std::uint64_t FromHex(const std::string& s) { return std::stoull(s, nullptr, 16); }

}  // namespace

DatasetFingerprint DatasetFingerprint::Of(const Dataset& dataset) {
  DatasetFingerprint f;
  f.width = dataset.Width();
  f.height = dataset.Height();
  const Manifest& m = dataset.manifest;
  Checksum manifest;
  manifest.AddValue(m.projection);
  manifest.AddValue(m.pixel_size_um.value_or(-1));
  manifest.AddValue(m.um_per_unit.value_or(-1));
  manifest.AddValue(m.detector);
  manifest.Add(m.segment_azimuths_deg.data(), m.segment_azimuths_deg.size() * sizeof(double));
  manifest.AddValue(m.specimen);
  f.manifest = manifest.value();
  for (const View& view : dataset.views) {
    Checksum c;
    c.AddMatrix(view.camera.K());
    c.AddMatrix(view.camera.R());
    c.AddMatrix(view.camera.t());
    c.AddMatrix(view.depth);
    c.AddMatrix(view.confidence);
    for (const ByteImage& segment : view.segments) c.AddMatrix(segment);
    if (view.se) c.AddMatrix(*view.se);
    f.views.push_back(c.value());
  }
  return f;
}

nlohmann::json DatasetFingerprint::ToJson() const {
  nlohmann::json views_json = nlohmann::json::array();
  for (std::uint64_t v : views) views_json.push_back(Hex(v));
  return {{"width", width}, {"height", height}, {"manifest", Hex(manifest)}, {"views", views_json}};
}

DatasetFingerprint DatasetFingerprint::FromJson(const nlohmann::json& json) {
  DatasetFingerprint f;
  f.width = json.at("width").get<int>();
  f.height = json.at("height").get<int>();
  f.manifest = FromHex(json.at("manifest").get<std::string>());
  for (const auto& v : json.at("views")) f.views.push_back(FromHex(v.get<std::string>()));
  return f;
}

std::vector<std::string> DatasetFingerprint::Differences(const DatasetFingerprint& other,
                                                         std::string_view name,
                                                         std::string_view other_name) const {
  std::vector<std::string> out;
  if (views.size() != other.views.size())
    out.push_back(fmt::format("{} views in {}, {} in {}", views.size(), name, other.views.size(),
                              other_name));
  if (width != other.width || height != other.height)
    out.push_back(fmt::format("images of {}x{} px in {}, {}x{} in {}", width, height, name,
                              other.width, other.height, other_name));
  if (manifest != other.manifest)
    out.push_back("another manifest (projection, scale, detector, azimuths or specimen class)");
  std::string changed;
  int count = 0;
  for (std::size_t i = 0; i < std::min(views.size(), other.views.size()); ++i)
    if (views[i] != other.views[i] && ++count <= 8)
      changed += (changed.empty() ? "" : ", ") + ViewFileStem(static_cast<int>(i) + 1);
  if (count)
    out.push_back(fmt::format("view{} {}{} differ{}", count > 1 ? "s" : "", changed,
                              count > 8 ? fmt::format(" and {} more", count - 8) : "",
                              count > 1 ? "" : "s"));
  return out;
}

}  // namespace semfield
