#pragma once
// A loop over independent items (views, files) on OpenMP's threads whose errors behave as
// in a serial loop: an exception must not leave an OpenMP region, so each item's is kept
// and, after the loop, the one of the lowest index is rethrown (the error a serial loop
// would have met first, whatever the threads' timing).
#include <cstdint>
#include <exception>
#include <vector>

namespace semfield {

template <typename Body>
void ParallelForEach(std::int64_t count, Body&& body) {
  std::vector<std::exception_ptr> errors(static_cast<std::size_t>(count > 0 ? count : 0));
#pragma omp parallel for schedule(dynamic, 1)
  for (std::int64_t i = 0; i < count; ++i) {
    try {
      body(i);
    } catch (...) {
      errors[static_cast<std::size_t>(i)] = std::current_exception();
    }
  }
  for (const std::exception_ptr& error : errors)
    if (error) std::rethrow_exception(error);
}

}  // namespace semfield
