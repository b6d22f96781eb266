#pragma once
// What identifies a dataset's content, so that a checkpoint or a result can tell whether it
// was made from the same data: the image size and, per view, a checksum of its camera, its
// coarse depth and confidence and its segment and SE images, plus one of the manifest's
// settings that change what the images mean (projection, scale, detector, azimuths, class).
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "semfield/io/dataset.h"

namespace semfield {

struct DatasetFingerprint {
  int width = 0, height = 0;
  std::uint64_t manifest = 0;
  std::vector<std::uint64_t> views;  // one per view, in order

  static DatasetFingerprint Of(const Dataset& dataset);
  nlohmann::json ToJson() const;
  static DatasetFingerprint FromJson(const nlohmann::json& json);  // throws nlohmann's errors
  // How `other` differs from this, in words, each side called by its name ("37 views in the
  // checkpoint, 36 in the dataset", "views 004, 017 differ"); empty when they are the same.
  std::vector<std::string> Differences(const DatasetFingerprint& other, std::string_view name,
                                       std::string_view other_name) const;
};

}  // namespace semfield
