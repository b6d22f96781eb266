// Throughput of the field engine (SPEC §12), and the machine's random-access throughput
// into a table of the hash grid's size, the roofline of the encoding.
//
//   field_bench --benchmark_counters_tabular=true
//
// Points are uniform in the box (the worst case for caches: no two points share corners).
#include <omp.h>
#include <bit>

#include <cstdint>
#include <random>
#include <vector>

#include <benchmark/benchmark.h>
#include <Eigen/Core>

#include "semfield/field/adam.h"
#include "semfield/field/sdf_field.h"

namespace semfield {
namespace {

const SceneBox kBox{{-5.0, -5.0, -5.0}, {5.0, 5.0, 5.0}};

struct Setup {
  ParameterStore store;
  SdfField field;
  std::vector<float> points, f, grad, dl_df, dl_dgrad;
  FieldBatch batch;

  explicit Setup(size_t n) : field(FieldOptions{}, kBox, store) {
    std::mt19937_64 rng(1);
    std::uniform_real_distribution<float> u(-5.0f, 5.0f);
    std::normal_distribution<float> normal;
    points.resize(3 * n);
    for (float& p : points) p = u(rng);
    // Trained-looking parameters: the encoding weights of the initialisation are zero.
    for (float& v : store.values(field.mlp_group())) v += 0.1f * normal(rng);
    f.resize(n);
    grad.resize(3 * n);
    dl_df.resize(n);
    dl_dgrad.resize(3 * n);
    for (float& v : dl_df) v = normal(rng);
    for (float& v : dl_dgrad) v = normal(rng);
  }
};

Setup& SetupFor(size_t n) {
  static std::vector<std::unique_ptr<Setup>> setups;
  for (auto& s : setups)
    if (s->points.size() == 3 * n) return *s;
  setups.push_back(std::make_unique<Setup>(n));
  return *setups.back();
}

void Report(benchmark::State& state, size_t n) {
  state.SetItemsProcessed(static_cast<int64_t>(state.iterations() * n));
  state.counters["threads"] = omp_get_max_threads();
}

// (1) f alone.
void BM_Forward(benchmark::State& state) {
  FieldScratch scratch;
  const size_t n = state.range(0);
  Setup& s = SetupFor(n);
  for (auto _ : state) s.field.Forward(s.points.data(), n, s.f.data(), scratch);
  Report(state, n);
}

// (2) f and ∇ₓf.
void BM_ForwardWithGradient(benchmark::State& state) {
  FieldScratch scratch;
  const size_t n = state.range(0);
  Setup& s = SetupFor(n);
  for (auto _ : state)
    s.field.ForwardWithGradient(s.points.data(), n, s.f.data(), s.grad.data(), scratch);
  Report(state, n);
}

// (2) + (3): a training pass, f and ∇ₓf keeping the batch's encoding, then the second-order
// backward, plus zeroing the gradients (touched rows only) as a training step does.
void BM_TrainingPass(benchmark::State& state) {
  const size_t n = state.range(0);
  Setup& s = SetupFor(n);
  for (auto _ : state) {
    s.field.ForwardForTraining(s.points.data(), n, s.f.data(), s.grad.data(), s.batch);
    s.field.Backward(s.batch, s.dl_df.data(), s.dl_dgrad.data());
    s.store.ZeroGradients();
  }
  Report(state, n);
}

// The same pass with ForwardWithGradient, whose Backward reads the table again.
void BM_TrainingPassRereading(benchmark::State& state) {
  FieldScratch scratch;
  const size_t n = state.range(0);
  Setup& s = SetupFor(n);
  for (auto _ : state) {
    s.field.ForwardWithGradient(s.points.data(), n, s.f.data(), s.grad.data(), scratch);
    s.field.Backward(s.points.data(), n, s.dl_df.data(), s.dl_dgrad.data());
    s.store.ZeroGradients();
  }
  Report(state, n);
}

// (3) alone.
void BM_Backward(benchmark::State& state) {
  const size_t n = state.range(0);
  Setup& s = SetupFor(n);
  for (auto _ : state) {
    s.field.Backward(s.points.data(), n, s.dl_df.data(), s.dl_dgrad.data());
    s.store.ZeroGradients();
  }
  Report(state, n);
}

// The optimiser step after a batch of n points (lazy rows: only those the batch touched),
// which also clears the gradients it consumed.
void BM_AdamStep(benchmark::State& state) {
  const size_t n = state.range(0);
  Setup& s = SetupFor(n);
  AdamW adam;
  for (auto _ : state) {
    state.PauseTiming();
    s.field.Backward(s.points.data(), n, s.dl_df.data(), s.dl_dgrad.data());
    state.ResumeTiming();
    adam.Step(s.store);
  }
  Report(state, n);
}

// The optimiser step after a training step's worth of samples near a surface (2^16 points
// within 0.05 of a sphere): as in the trainer, about half the rows of each fine level are
// touched, scattered over the table, so no block of rows is skipped and the update's
// per-row choice is unpredictable.
void BM_AdamStepAfterSurfaceBatch(benchmark::State& state) {
  const size_t n = state.range(0);
  Setup& s = SetupFor(n);
  std::vector<float> shell(3 * n);
  std::mt19937_64 rng(2);
  std::normal_distribution<float> normal;
  for (size_t i = 0; i < n; ++i) {
    Eigen::Vector3f d(normal(rng), normal(rng), normal(rng));
    d = d.normalized() * (3.0f + 0.05f * normal(rng));
    for (int a = 0; a < 3; ++a) shell[3 * i + a] = d[a];
  }
  AdamW adam;
  for (auto _ : state) {
    state.PauseTiming();
    s.field.Backward(shell.data(), n, s.dl_df.data(), s.dl_dgrad.data());
    state.ResumeTiming();
    adam.Step(s.store);
  }
  Report(state, n);
}

// Roofline of the optimiser step: four arrays of the whole field's parameter count (values,
// two moments, gradients) each read and written once, in parallel, at the machine's streaming
// bandwidth. Counts bytes moved.
void BM_StreamFourArrays(benchmark::State& state) {
  Setup& s = SetupFor(1 << 18);
  const int64_t n = static_cast<int64_t>(s.store.size());
  std::vector<float> p(n, 1.0f), m(n, 0.5f), v(n, 0.25f), g(n, 0.125f);
  for (auto _ : state) {
#pragma omp parallel for schedule(static)
    for (int64_t i = 0; i < n; ++i) {
      p[i] = 0.5f * p[i] + g[i];
      m[i] = 0.5f * m[i] + g[i];
      v[i] = 0.5f * v[i] + g[i];
      g[i] = 0.125f;
    }
    benchmark::DoNotOptimize(p.data());
  }
  state.SetBytesProcessed(state.iterations() * n * 8 * static_cast<int64_t>(sizeof(float)));
  state.counters["threads"] = omp_get_max_threads();
}

// Roofline: independent random 8-byte reads (a row of 2 floats) from a 56 MB table, the
// size of the hash grid, and the same reads restricted to one 4 MB level at a time. The
// index stream is a cheap hash so that it costs no memory traffic of its own.
std::vector<float>& Table() {
  static std::vector<float> table(2 * 7000000, 1.0f);
  return table;
}

inline uint32_t Mix(uint64_t i) {
  i *= 0x9E3779B97F4A7C15ull;
  return static_cast<uint32_t>(i >> 32);
}

// Independent reads of random rows among `rows`, `read_row(r)` each, on every thread.
template <typename ReadRow>
void RandomRowReads(benchmark::State& state, uint32_t rows, double row_bytes, ReadRow read_row) {
  const int64_t per_thread = 1 << 22;
  for (auto _ : state) {
    float total = 0;
#pragma omp parallel reduction(+ : total)
    {
      const uint64_t base = static_cast<uint64_t>(omp_get_thread_num()) << 40;
      float sum = 0;
      for (int64_t i = 0; i < per_thread; ++i)
        sum += read_row(static_cast<uint32_t>((uint64_t(Mix(base + i)) * rows) >> 32));
      total += sum;
    }
    benchmark::DoNotOptimize(total);
  }
  state.SetItemsProcessed(state.iterations() * per_thread * omp_get_max_threads());
  state.counters["table_MB"] = rows * row_bytes / 1e6;
}

void BM_Gather(benchmark::State& state) {
  const std::vector<float>& table = Table();
  RandomRowReads(state, static_cast<uint32_t>(state.range(0)), 8,
                 [&table](uint32_t r) { return table[2 * r] + table[2 * r + 1]; });
}

// The same reads of 4-byte rows (two bfloat16 features widened to float): the roofline a
// half-precision table would have, at half the bytes per level.
void BM_GatherHalf(benchmark::State& state) {
  static const std::vector<uint32_t> table(7000000, 0x3F803F80u);  // (1, 1) in bfloat16
  RandomRowReads(state, static_cast<uint32_t>(state.range(0)), 4, [](uint32_t r) {
    const uint32_t row = table[r];
    return std::bit_cast<float>(row << 16) + std::bit_cast<float>(row & 0xFFFF0000u);
  });
}

// Random read-modify-write of 8-byte rows, as the backward scatter does.
void BM_Scatter(benchmark::State& state) {
  const uint32_t rows = static_cast<uint32_t>(state.range(0));
  std::vector<float>& table = Table();
  const int64_t per_thread = 1 << 22;
  for (auto _ : state) {
#pragma omp parallel
    {
      const int t = omp_get_thread_num(), threads = omp_get_num_threads();
      // Each thread owns a slice of the rows, as each owns whole levels in the field.
      const uint32_t slice = rows / threads;
      const uint64_t base = static_cast<uint64_t>(t) << 40;
      for (int64_t i = 0; i < per_thread; ++i) {
        const uint32_t r =
            t * slice + static_cast<uint32_t>((uint64_t(Mix(base + i)) * slice) >> 32);
        table[2 * r] += 1e-7f;
        table[2 * r + 1] += 1e-7f;
      }
    }
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(state.iterations() * per_thread * omp_get_max_threads());
  state.counters["table_MB"] = rows * 8.0 / 1e6;
}

BENCHMARK(BM_Forward)->Arg(1 << 16)->Arg(1 << 18)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_ForwardWithGradient)
    ->Arg(1 << 16)
    ->Arg(1 << 18)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
BENCHMARK(BM_TrainingPass)
    ->Arg(1 << 16)
    ->Arg(1 << 18)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
BENCHMARK(BM_TrainingPassRereading)
    ->Arg(1 << 16)
    ->Arg(1 << 18)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
BENCHMARK(BM_Backward)->Arg(1 << 16)->Arg(1 << 18)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_AdamStep)->Arg(1 << 18)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_AdamStepAfterSurfaceBatch)->Arg(1 << 16)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_StreamFourArrays)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_Gather)
    ->Arg(7000000)
    ->Arg(1 << 19)
    ->Arg(40000)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
BENCHMARK(BM_GatherHalf)
    ->Arg(7000000)
    ->Arg(1 << 19)
    ->Arg(40000)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
BENCHMARK(BM_Scatter)->Arg(7000000)->Arg(1 << 20)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
}  // namespace semfield

BENCHMARK_MAIN();
