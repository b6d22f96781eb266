#pragma once
// Save and load of a ParameterStore's values and, optionally, the AdamW state, as one
// binary file (little-endian):
//   "SEMFPRM1", u32 version = 1, u32 group count, i64 Adam step count (−1: no optimiser
//   state); per group: u32 name length, name, u64 size, u64 row width; per group: its
//   values (f32), then its first and second moments if saved; last, a u64 checksum of
//   everything before it. Learning rates are settings, not state: they are not saved.
#include <filesystem>

#include "semfield/field/adam.h"
#include "semfield/field/parameter_store.h"

namespace semfield {

// Writes to "<path>.tmp" and renames it onto path, so that a crash mid-write never leaves a
// half-written file under the real name. optimizer may be null. Throws InputError naming
// the file if it cannot be written.
void SaveParameters(const std::filesystem::path& path, const ParameterStore& store,
                    const AdamW* optimizer);

// Restores the values of every group, and the AdamW
// state if optimizer is not null. The file's groups must match the store's (names, sizes,
// row widths, in order). Throws InputError naming the file if it is missing, truncated,
// corrupt (checksum), of another format, mismatched, or lacks optimiser state that was
// asked for; the store and optimiser are then left unchanged.
void LoadParameters(const std::filesystem::path& path, ParameterStore& store, AdamW* optimizer);

}  // namespace semfield
