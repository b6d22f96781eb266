#pragma once
// Sets SEMFIELD_MEMORY_LIMIT for a scope (memory estimates then refuse deterministically,
// whatever the machine has), restoring what was there.
#include <cstdlib>
#include <string>

namespace semfield::testing {

class MemoryLimit {
 public:
  explicit MemoryLimit(const char* value) {
    if (const char* old = std::getenv("SEMFIELD_MEMORY_LIMIT")) old_ = old;
    setenv("SEMFIELD_MEMORY_LIMIT", value, 1);
  }
  ~MemoryLimit() {
    if (old_.empty()) {
      unsetenv("SEMFIELD_MEMORY_LIMIT");
    } else {
      setenv("SEMFIELD_MEMORY_LIMIT", old_.c_str(), 1);
    }
  }
  MemoryLimit(const MemoryLimit&) = delete;
  MemoryLimit& operator=(const MemoryLimit&) = delete;

 private:
  std::string old_;
};

}  // namespace semfield::testing
