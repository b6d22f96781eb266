#pragma once
// .npz archives (a zip of .npy files, as numpy.savez writes them), through libzip.
#include <filesystem>
#include <map>
#include <set>
#include <span>
#include <string>

#include "semfield/io/npy.h"

namespace semfield {

using NpzArchive = std::map<std::string, NpyArray>;  // key = array name without ".npy"

// Throws InputError naming the file for a missing, truncated or corrupt archive (CRC and
// consistency are checked) and for any malformed array inside it.
NpzArchive ReadNpz(const std::filesystem::path& path);
// The same from bytes in memory; `what` names the source in messages.
NpzArchive ParseNpz(std::span<const std::byte> bytes, const std::string& what);

// Written atomically (temporary name, then rename), deflate-compressed except the arrays named
// in `stored`, which are kept as they are (numpy reads both): for arrays that deflate shrinks
// little at much CPU.
void WriteNpz(const std::filesystem::path& path, const NpzArchive& archive,
              const std::set<std::string>& stored = {});

// The named array, or InputError "<file>: no array '<name>' (has: a, b, ...)".
const NpyArray& RequireArray(const NpzArchive& archive, const std::string& name,
                             const std::filesystem::path& path);

}  // namespace semfield
