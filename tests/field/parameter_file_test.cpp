#include "semfield/field/parameter_file.h"

#include <fstream>
#include <random>

#include <gtest/gtest.h>

#include "semfield/core/error.h"
#include "support/temp_dir.h"

namespace semfield {
namespace {

// A store like the trainer's: a lazy table and two small dense groups.
struct Model {
  ParameterStore store;
  ParameterGroupId table, mlp, s;
  AdamW adam;
  explicit Model(size_t table_size = 64) {
    table = store.AddGroup("hash_grid", table_size, {0.01, 0.01, 2});
    mlp = store.AddGroup("mlp", 10, {0.01, 0.01, 0});
    s = store.AddGroup("s", 1, {0.001, 0.0, 0});
    std::mt19937 rng(1);
    std::normal_distribution<float> normal;
    for (ParameterGroupId id : {table, mlp, s})
      for (float& v : store.values(id)) v = normal(rng);
  }
  // A deterministic pseudo-training step.
  void Step(int t) {
    for (ParameterGroupId id : {table, mlp, s}) {
      auto g = store.gradients(id);
      for (size_t i = 0; i < g.size(); ++i)
        g[i] = std::sin(0.1f * (i + 7 * t)) * store.values(id)[i];
    }
    for (size_t r = 0; r < store.touched_rows(table).size(); r += 1 + t % 3)
      store.touched_rows(table)[r] = 1;
    // Only touched rows may carry gradient (the invariant the field keeps).
    for (size_t r = 0; r < store.touched_rows(table).size(); ++r) {
      if (!store.touched_rows(table)[r])
        store.gradients(table)[2 * r] = store.gradients(table)[2 * r + 1] = 0;
    }
    adam.Step(store);
  }
};

std::vector<float> Values(const ParameterStore& store) {
  std::vector<float> all;
  for (ParameterGroupId id = 0; id < store.group_count(); ++id)
    all.insert(all.end(), store.values(id).begin(), store.values(id).end());
  return all;
}

TEST(ParameterFile, RoundTripResumesBitForBit) {
  testing::TempDir dir;
  Model a;
  for (int t = 0; t < 3; ++t) a.Step(t);
  SaveParameters(dir / "ckpt.bin", a.store, &a.adam);
  EXPECT_FALSE(std::filesystem::exists(dir / "ckpt.bin.tmp"));
  for (int t = 3; t < 6; ++t) a.Step(t);

  Model b;
  LoadParameters(dir / "ckpt.bin", b.store, &b.adam);
  EXPECT_EQ(b.adam.step_count(), 3);
  for (int t = 3; t < 6; ++t) b.Step(t);
  EXPECT_EQ(Values(a.store), Values(b.store));
  EXPECT_TRUE(std::equal(a.adam.first_moment().begin(), a.adam.first_moment().end(),
                         b.adam.first_moment().begin()));
}

TEST(ParameterFile, ValuesOnlyFile) {
  testing::TempDir dir;
  Model a;
  SaveParameters(dir / "p.bin", a.store, nullptr);
  Model b;
  for (float& v : b.store.values(b.mlp)) v = 0;
  LoadParameters(dir / "p.bin", b.store, nullptr);
  EXPECT_EQ(Values(a.store), Values(b.store));
  // Asking for optimiser state a file does not hold is an error.
  EXPECT_THROW(LoadParameters(dir / "p.bin", b.store, &b.adam), InputError);
}

void ExpectInputErrorNaming(const std::filesystem::path& path, Model& model) {
  const std::vector<float> before = Values(model.store);
  try {
    LoadParameters(path, model.store, &model.adam);
    ADD_FAILURE() << "no error for " << path;
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(path.string()), std::string::npos) << e.what();
  }
  EXPECT_EQ(Values(model.store), before);  // left unchanged
}

TEST(ParameterFile, BadFilesAreInputErrorsNamingTheFile) {
  testing::TempDir dir;
  Model a;
  a.Step(0);
  const auto good = dir / "good.bin";
  SaveParameters(good, a.store, &a.adam);
  std::ifstream in(good, std::ios::binary);
  const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());

  auto write = [&](const std::string& name, const std::string& content) {
    std::ofstream(dir / name, std::ios::binary) << content;
    return dir / name;
  };
  Model b;
  ExpectInputErrorNaming(dir / "missing.bin", b);
  ExpectInputErrorNaming(write("truncated.bin", bytes.substr(0, bytes.size() / 2)), b);
  ExpectInputErrorNaming(write("tiny.bin", bytes.substr(0, 5)), b);
  std::string flipped = bytes;
  flipped[bytes.size() / 3] ^= 0x10;
  ExpectInputErrorNaming(write("corrupt.bin", flipped), b);
  ExpectInputErrorNaming(write("other.bin", "PK\x03\x04 not a parameter file at all"), b);
  Model bigger(128);  // the table group differs
  ExpectInputErrorNaming(good, bigger);
}

}  // namespace
}  // namespace semfield
