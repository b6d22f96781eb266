// Feeds arbitrary bytes as a parameter file (params.bin) to a store of a lazy table and a
// dense group, with and without the optimiser's state: the file loads entirely or is an
// InputError, and a refused file leaves the store as it was.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <span>
#include <vector>

#include "fuzz_support.h"
#include "semfield/core/error.h"
#include "semfield/field/parameter_file.h"

namespace {

// All values of the store, group after group.
std::vector<float> Values(const semfield::ParameterStore& store) {
  std::vector<float> all;
  for (int g = 0; g < store.group_count(); ++g) {
    const auto v = store.values(g);
    all.insert(all.end(), v.begin(), v.end());
  }
  return all;
}

semfield::ParameterStore MakeStore() {
  semfield::ParameterStore store;
  const auto table = store.AddGroup("hash_grid", 64, {0.01, 0.01, 2});
  const auto mlp = store.AddGroup("mlp", 10, {0.01, 0.01, 0});
  for (const auto g : {table, mlp}) {
    auto v = store.values(g);
    for (std::size_t i = 0; i < v.size(); ++i) v[i] = 0.001f * static_cast<float>(i);
  }
  return store;
}

}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  if (const char* seeds = semfield::fuzz::SeedFolder()) {
    semfield::ParameterStore store = MakeStore();
    semfield::AdamW adam;
    const auto table = store.Find("hash_grid").value();
    store.gradients(table)[3] = 1;
    store.touched_rows(table)[1] = 1;
    adam.Step(store);
    semfield::SaveParameters(std::filesystem::path(seeds) / "with_moments.bin", store, &adam);
    semfield::SaveParameters(std::filesystem::path(seeds) / "values_only.bin", store, nullptr);
  }
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto path = semfield::fuzz::Scratch() / "params.bin";
  semfield::fuzz::WriteBytes(path, std::span(data, size));
  for (const bool with_optimiser : {true, false}) {
    semfield::ParameterStore store = MakeStore();
    const std::vector<float> before = Values(store);
    semfield::AdamW adam;
    try {
      semfield::LoadParameters(path, store, with_optimiser ? &adam : nullptr);
    } catch (const semfield::InputError&) {
      if (Values(store) != before) std::abort();  // a refused file changed the store
    }
  }
  return 0;
}
