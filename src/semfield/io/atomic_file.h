#pragma once
// Outputs are written under a temporary name in the destination's folder and renamed into
// place, so an interrupted run never leaves a half-written file where a good one was.
#include <filesystem>
#include <functional>
#include <span>
#include <string_view>

namespace semfield {

// Calls write(temporary_path), then renames the temporary file to `path`. The temporary is
// removed if write throws. Creates the parent folder if needed.
void WriteAtomically(const std::filesystem::path& path,
                     const std::function<void(const std::filesystem::path&)>& write);

void WriteFileAtomically(const std::filesystem::path& path, std::span<const std::byte> bytes);
void WriteTextAtomically(const std::filesystem::path& path, std::string_view text);

// Whole file into memory; InputError naming the file if it cannot be read.
std::vector<std::byte> ReadFileBytes(const std::filesystem::path& path);

}  // namespace semfield
