#include "semfield/core/parallel.h"

#include <atomic>
#include <stdexcept>
#include <string>
#include <vector>

#include <gtest/gtest.h>

namespace semfield {
namespace {

TEST(ParallelForEach, VisitsEveryItemOnce) {
  std::vector<std::atomic<int>> visits(1000);
  ParallelForEach(1000, [&](std::int64_t i) { ++visits[i]; });
  for (const auto& v : visits) EXPECT_EQ(v.load(), 1);
  ParallelForEach(0, [](std::int64_t) { FAIL() << "no item to visit"; });
}

// The error a serial loop would have met first, whichever thread threw first; every item
// is still visited (an item's error does not stop the others).
TEST(ParallelForEach, RethrowsTheLowestIndexsError) {
  for (int round = 0; round < 20; ++round) {
    std::atomic<int> visited = 0;
    try {
      ParallelForEach(64, [&](std::int64_t i) {
        ++visited;
        if (i == 5 || i == 40 || i == 63) throw std::runtime_error("item " + std::to_string(i));
      });
      FAIL() << "no error rethrown";
    } catch (const std::runtime_error& e) {
      EXPECT_STREQ(e.what(), "item 5");
    }
    EXPECT_EQ(visited.load(), 64);
  }
}

}  // namespace
}  // namespace semfield
