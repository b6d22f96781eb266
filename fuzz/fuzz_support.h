#pragma once
// What the fuzz targets share: a memory limit that makes the estimates' refusals reachable
// (libFuzzer's own limit is 2 GB), a private scratch folder for the parsers that read files,
// and a place to write seeds.
#include <unistd.h>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <span>
#include <string>

namespace semfield::fuzz {

inline void LimitMemory() { setenv("SEMFIELD_MEMORY_LIMIT", "256M", 1); }

// A folder of this process's own, removed at exit. The handler is registered once the path
// is built: exit runs handlers and static destructors in reverse order of registration, so
// one registered while the path was still being built would find it destroyed (the folders
// were left in /tmp).
inline const std::filesystem::path& Scratch() {
  static const std::filesystem::path folder = [] {
    auto p = std::filesystem::temp_directory_path() / ("semfield-fuzz-" + std::to_string(getpid()));
    std::filesystem::create_directories(p);
    return p;
  }();
  static const bool removed_at_exit = [] {
    return std::atexit([] {
             std::error_code ignored;
             std::filesystem::remove_all(folder, ignored);
           }) == 0;
  }();
  (void)removed_at_exit;
  return folder;
}

inline void WriteBytes(const std::filesystem::path& path, std::span<const std::uint8_t> bytes) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(bytes.data()),
            static_cast<std::streamsize>(bytes.size()));
}

// Set by SEMFIELD_FUZZ_WRITE_SEEDS=<folder>: targets whose valid inputs depend on their own
// set-up (parameter files, checkpoints) write them there, to start a corpus.
inline const char* SeedFolder() { return std::getenv("SEMFIELD_FUZZ_WRITE_SEEDS"); }

}  // namespace semfield::fuzz
