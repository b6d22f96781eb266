#pragma once
// A fresh directory under the system temp dir, removed with everything in it at the end of
// the test.
#include <filesystem>
#include <string>

namespace semfield::testing {

class TempDir {
 public:
  TempDir();
  ~TempDir();
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  const std::filesystem::path& path() const { return path_; }
  std::filesystem::path operator/(const std::filesystem::path& p) const { return path_ / p; }

 private:
  std::filesystem::path path_;
};

// The whole file as bytes ("" if it cannot be read), for comparing outputs.
std::string Slurp(const std::filesystem::path& path);

}  // namespace semfield::testing
