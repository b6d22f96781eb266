// Feeds arbitrary bytes as one file of a checkpoint (the first byte picks state.json,
// params.bin or occupancy.bin; the other two are those of a valid checkpoint of a tiny
// model) to Trainer::LoadCheckpoint, as --resume does: it loads, or it is an InputError.
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <span>
#include <string>
#include <vector>

#include "fuzz_support.h"
#include "sample_dataset.h"
#include "semfield/core/error.h"
#include "semfield/train/trainer.h"

namespace {

namespace fs = std::filesystem;

const char* const kFiles[] = {"state.json", "params.bin", "occupancy.bin"};

const semfield::Dataset& TinyDataset() {
  static const semfield::Dataset dataset = semfield::testing::MakeSampleDataset();
  return dataset;
}

semfield::TrainingOptions TinyOptions() {
  semfield::TrainingOptions o;
  o.steps = 4;
  o.field.levels = 2;
  o.field.log2_table_size = 6;
  o.field.base_resolution = 4;
  o.field.hidden = 8;
  o.occupancy.resolution = 8;
  o.rays.initial_rays = 16;
  o.rays.target_samples = 512;
  return o;
}

// A checkpoint after two steps, written once.
const fs::path& ValidCheckpoint() {
  static const fs::path folder = [] {
    const fs::path f = semfield::fuzz::Scratch() / "valid";
    semfield::Model model(TinyDataset(), TinyOptions());
    semfield::Trainer trainer(model, TinyOptions());
    trainer.Step();
    trainer.Step();
    trainer.SaveCheckpoint(f);
    return f;
  }();
  return folder;
}

}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  semfield::fuzz::LimitMemory();
  if (const char* seeds = semfield::fuzz::SeedFolder()) {
    for (std::uint8_t which = 0; which < 3; ++which) {
      std::vector<char> bytes = {static_cast<char>(which)};
      std::ifstream in(ValidCheckpoint() / kFiles[which], std::ios::binary);
      bytes.insert(bytes.end(), std::istreambuf_iterator<char>(in), {});
      std::ofstream(fs::path(seeds) / (std::string("valid_") + kFiles[which]), std::ios::binary)
          .write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    }
  }
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  const fs::path folder = semfield::fuzz::Scratch() / "fuzzed";
  fs::remove_all(folder);
  fs::copy(ValidCheckpoint(), folder);
  semfield::fuzz::WriteBytes(folder / kFiles[data[0] % 3], std::span(data + 1, size - 1));
  semfield::Model model(TinyDataset(), TinyOptions());
  semfield::Trainer trainer(model, TinyOptions());
  try {
    trainer.LoadCheckpoint(folder);
    trainer.Step();  // a checkpoint that loads must train on
  } catch (const semfield::InputError&) {
  }
  return 0;
}
