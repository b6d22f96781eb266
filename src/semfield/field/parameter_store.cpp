#include "semfield/field/parameter_store.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "semfield/core/error.h"

namespace semfield {

void ParameterGroupOptions::Check(std::string_view prefix) const {
  if (!(learning_rate >= 0 && learning_rate <= 1))
    ThrowSettingError(prefix, "learning_rate", "must be in [0, 1]");
  if (!(weight_decay >= 0 && weight_decay <= 1))
    ThrowSettingError(prefix, "weight_decay", "must be in [0, 1]");
}

ParameterGroupId ParameterStore::AddGroup(std::string name, size_t size,
                                          const ParameterGroupOptions& options) {
  options.Check();
  if (name.empty()) throw InputError("parameter group: the name must not be empty");
  if (Find(name)) throw InputError("parameter group '" + name + "' exists already");
  if (size == 0) throw InputError("parameter group '" + name + "': size must be positive");
  if (options.row_width && size % options.row_width != 0)
    throw InputError("parameter group '" + name + "': size is not a multiple of the row width");
  ParameterGroup group{std::move(name), values_.size(), size, options};
  values_.resize(values_.size() + size, 0.0f);
  gradients_.resize(values_.size(), 0.0f);
  touched_.emplace_back(group.rows(), uint8_t{0});
  groups_.push_back(std::move(group));
  return static_cast<ParameterGroupId>(groups_.size() - 1);
}

std::optional<ParameterGroupId> ParameterStore::Find(std::string_view name) const {
  for (size_t i = 0; i < groups_.size(); ++i) {
    if (groups_[i].name == name) return static_cast<ParameterGroupId>(i);
  }
  return std::nullopt;
}

std::span<float> ParameterStore::values(ParameterGroupId id) {
  const ParameterGroup& g = groups_.at(id);
  return {values_.data() + g.offset, g.size};
}
std::span<const float> ParameterStore::values(ParameterGroupId id) const {
  const ParameterGroup& g = groups_.at(id);
  return {values_.data() + g.offset, g.size};
}
std::span<float> ParameterStore::gradients(ParameterGroupId id) {
  const ParameterGroup& g = groups_.at(id);
  return {gradients_.data() + g.offset, g.size};
}
std::span<const float> ParameterStore::gradients(ParameterGroupId id) const {
  const ParameterGroup& g = groups_.at(id);
  return {gradients_.data() + g.offset, g.size};
}
std::span<uint8_t> ParameterStore::touched_rows(ParameterGroupId id) { return touched_.at(id); }
std::span<const uint8_t> ParameterStore::touched_rows(ParameterGroupId id) const {
  return touched_.at(id);
}

void ParameterStore::set_learning_rate(ParameterGroupId id, double learning_rate) {
  ParameterGroupOptions options = groups_.at(id).options;
  options.learning_rate = learning_rate;
  options.Check();
  groups_[id].options = options;
}

void ParameterStore::ZeroGradients() {
  for (size_t i = 0; i < groups_.size(); ++i) {
    const ParameterGroup& g = groups_[i];
    float* grad = gradients_.data() + g.offset;
    if (!g.options.row_width) {
      std::fill(grad, grad + g.size, 0.0f);
      continue;
    }
    // Block by block, as AdamW's lazy step: a touched block is cleared whole (its other rows
    // are zero already), so the loop neither branches nor calls memset per 8-byte row.
    const int64_t width = static_cast<int64_t>(g.options.row_width);
    const int64_t rows = static_cast<int64_t>(g.rows());
    const int64_t blocks = (rows + kTouchedBlockRows - 1) / kTouchedBlockRows;
    uint8_t* touched = touched_[i].data();
#pragma omp parallel for schedule(static)
    for (int64_t b = 0; b < blocks; ++b) {
      const int64_t r0 = b * kTouchedBlockRows, r1 = std::min(rows, r0 + kTouchedBlockRows);
      if (!AnyTouched(touched + r0, r1 - r0)) continue;
      std::fill(grad + r0 * width, grad + r1 * width, 0.0f);
      std::fill(touched + r0, touched + r1, 0);
    }
  }
}

}  // namespace semfield
