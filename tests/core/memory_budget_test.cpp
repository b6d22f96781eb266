#include "semfield/core/memory_budget.h"

#include <string>

#include <gtest/gtest.h>

#include "semfield/core/error.h"
#include "support/memory_limit.h"

namespace semfield {
namespace {

bool Has(const std::string& text, const std::string& part) {
  return text.find(part) != std::string::npos;
}

using testing::MemoryLimit;

constexpr double kGiB = 1024.0 * 1024 * 1024;

TEST(MemoryBudget, GiBFormatsTwoDecimalsBelowTen) {
  EXPECT_EQ(GiB(1.5 * kGiB), "1.50 GiB");
  EXPECT_EQ(GiB(0), "0.00 GiB");
  EXPECT_EQ(GiB(123.4 * kGiB), "123 GiB");
}

TEST(MemoryBudget, TheEnvironmentCapsWhatIsAvailable) {
  const std::int64_t machine = AvailableMemoryBytes();
  EXPECT_GT(machine, 0);
  {
    MemoryLimit limit("64M");
    EXPECT_EQ(AvailableMemoryBytes(), std::min<std::int64_t>(machine, 64 << 20));
  }
  {
    MemoryLimit limit("0.5GiB");
    EXPECT_EQ(AvailableMemoryBytes(), std::min<std::int64_t>(machine, 512 << 20));
  }
  {
    MemoryLimit limit("4096");
    EXPECT_EQ(AvailableMemoryBytes(), 4096);
  }
  for (const char* bad : {"lots", "-1G", "8T", "1Gx"}) {
    MemoryLimit limit(bad);
    try {
      AvailableMemoryBytes();
      ADD_FAILURE() << bad << " was accepted";
    } catch (const InputError& e) {
      EXPECT_TRUE(Has(e.what(), "SEMFIELD_MEMORY_LIMIT")) << e.what();
    }
  }
}

TEST(MemoryBudget, ARefusalNamesTheLargestSettingsAndTheirSizes) {
  MemoryEstimate estimate;
  estimate.Add("field.log2_table_size", "tables", 3 * kGiB);
  estimate.Add("", "the dataset's 37 training views", 0.5 * kGiB);
  estimate.Add("render.target_samples", "samples", 6 * kGiB);
  estimate.Add("occupancy.resolution", "grid", 0.001 * kGiB);
  EXPECT_DOUBLE_EQ(estimate.TotalBytes(), 9.501 * kGiB);
  EXPECT_NO_THROW(estimate.CheckFits(static_cast<std::int64_t>(10 * kGiB), "this run"));
  try {
    estimate.CheckFits(static_cast<std::int64_t>(4 * kGiB), "this run");
    FAIL() << "no refusal";
  } catch (const InputError& e) {
    const std::string message = e.what();
    EXPECT_TRUE(Has(message, "this run needs an estimated 9.50 GiB of memory, 4.00 GiB"))
        << message;
    // Largest first; the small grid is left out.
    EXPECT_LT(message.find("render.target_samples"), message.find("field.log2_table_size"));
    EXPECT_TRUE(Has(message, "samples, 6.00 GiB")) << message;
    EXPECT_TRUE(Has(message, "the dataset's 37 training views (0.50 GiB)")) << message;
    EXPECT_FALSE(Has(message, "occupancy")) << message;
    EXPECT_TRUE(Has(message, "lower 'render.target_samples'")) << message;
  }
}

}  // namespace
}  // namespace semfield
