#pragma once
// One flat float32 buffer holding every trainable parameter of a reconstruction (the hash
// grid, the MLP, and whatever small groups the trainer adds, such as the NeuS s or the BSE
// parameters), with a gradient buffer of the same layout. Modules do not own parameters:
// they keep a group id and ask the store for the group's span at call time, so adding a
// group later (which may move the buffer) never leaves a module with a dangling view.
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace semfield {

using ParameterGroupId = int;

// A lazy group's rows are swept in blocks of this many (AdamW's step, ZeroGradients): a block
// whose touched flags are all clear is skipped after one look at them.
inline constexpr std::int64_t kTouchedBlockRows = 32;  // a multiple of 8

// Whether any of `count` (at most kTouchedBlockRows) touched flags is set, read 8 at a time.
inline bool AnyTouched(const std::uint8_t* flags, std::int64_t count) {
  std::uint64_t words[kTouchedBlockRows / 8] = {};
  std::memcpy(words, flags, static_cast<std::size_t>(count));
  std::uint64_t any = 0;
  for (const std::uint64_t word : words) any |= word;
  return any != 0;
}

struct ParameterGroupOptions {
  double learning_rate = 0.01;  // base learning rate (the optimiser multiplies a schedule in)
  double weight_decay = 0.01;   // AdamW decoupled decay, per unit of learning rate
  // 0: a dense group, updated every step. k > 0: the group is a table of rows of k floats
  // and only the rows marked touched since the last ZeroGradients() are updated (lazy Adam,
  // see adam.h).
  size_t row_width = 0;

  void Check(std::string_view prefix = {}) const;
};

struct ParameterGroup {
  std::string name;
  size_t offset = 0;  // first float of the group in the flat buffer
  size_t size = 0;    // floats
  ParameterGroupOptions options;
  size_t rows() const { return options.row_width ? size / options.row_width : 0; }
};

class ParameterStore {
 public:
  // Appends a zero-initialised group. Throws InputError on a duplicate or empty name, or a
  // size that is zero or not a multiple of row_width.
  ParameterGroupId AddGroup(std::string name, size_t size, const ParameterGroupOptions& options);

  std::optional<ParameterGroupId> Find(std::string_view name) const;
  const ParameterGroup& group(ParameterGroupId id) const { return groups_.at(id); }
  int group_count() const { return static_cast<int>(groups_.size()); }
  size_t size() const { return values_.size(); }

  std::span<float> values(ParameterGroupId id);
  std::span<const float> values(ParameterGroupId id) const;
  std::span<float> gradients(ParameterGroupId id);
  std::span<const float> gradients(ParameterGroupId id) const;
  // One flag per row of a lazy group; whoever accumulates gradients into a row sets its
  // flag to 1. Empty for dense groups.
  std::span<uint8_t> touched_rows(ParameterGroupId id);
  std::span<const uint8_t> touched_rows(ParameterGroupId id) const;

  void set_learning_rate(ParameterGroupId id, double learning_rate);

  // Zeroes every gradient and clears the touched flags. For a lazy group only the touched
  // rows are cleared: the others are zero already, and a step then costs in proportion to
  // the rows the batch reached, not to the table size.
  void ZeroGradients();

 private:
  std::vector<ParameterGroup> groups_;
  std::vector<float> values_;
  std::vector<float> gradients_;
  std::vector<std::vector<uint8_t>> touched_;  // per group; empty for dense groups
};

}  // namespace semfield
