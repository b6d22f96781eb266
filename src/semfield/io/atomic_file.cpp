#include "semfield/io/atomic_file.h"

#include <cerrno>
#include <cstring>
#include <fstream>
#include <random>
#include <string>
#include <system_error>

#include "semfield/core/error.h"

namespace semfield {

namespace fs = std::filesystem;

void WriteAtomically(const fs::path& path, const std::function<void(const fs::path&)>& write) {
  if (path.has_parent_path()) fs::create_directories(path.parent_path());
  // The random part keeps two writers of the same file (threads, processes) apart.
  thread_local std::mt19937_64 rng{std::random_device{}()};
  const fs::path temporary = path.parent_path() / ("." + path.filename().string() + ".tmp" +
                                                   std::to_string(rng() % 1000000));
  try {
    write(temporary);
    fs::rename(temporary, path);
  } catch (...) {
    std::error_code ec;
    fs::remove(temporary, ec);
    throw;
  }
}

void WriteFileAtomically(const fs::path& path, std::span<const std::byte> bytes) {
  WriteAtomically(path, [&](const fs::path& temporary) {
    std::ofstream out(temporary, std::ios::binary);
    out.write(reinterpret_cast<const char*>(bytes.data()),
              static_cast<std::streamsize>(bytes.size()));
    out.close();
    if (!out) ThrowFileError(path, std::string("could not write: ") + std::strerror(errno));
  });
}

void WriteTextAtomically(const fs::path& path, std::string_view text) {
  WriteFileAtomically(path, std::as_bytes(std::span(text.data(), text.size())));
}

std::vector<std::byte> ReadFileBytes(const fs::path& path) {
  std::ifstream in(path, std::ios::binary | std::ios::ate);
  if (!in) ThrowFileError(path, "cannot open for reading");
  const std::streamsize size = in.tellg();
  std::vector<std::byte> bytes(static_cast<size_t>(size));
  in.seekg(0);
  in.read(reinterpret_cast<char*>(bytes.data()), size);
  if (!in) ThrowFileError(path, "read failed");
  return bytes;
}

}  // namespace semfield
