// The field of SPEC §4 written with LibTorch CPU ops and autograd, for comparison with the
// fused engine (SPEC §12): the same hash grid (index arithmetic, index_select gathers,
// trilinear weights), weight-normalised MLP and softplus(β = 100); ∇ₓf by
// torch::autograd::grad, and the training pass's second-order backward through it
// (create_graph = true).
//
//   field_torch_bench --benchmark_counters_tabular=true
//
// Threads: torch::set_num_threads(SEMFIELD_TORCH_THREADS or 2), set explicitly.
#include <cstdlib>
#include <vector>

#include <benchmark/benchmark.h>
#include <torch/torch.h>

#include "semfield/field/field_kernel.h"
#include "semfield/field/sdf_field.h"

namespace semfield {
namespace {

const SceneBox kBox{{-5.0, -5.0, -5.0}, {5.0, 5.0, 5.0}};

struct TorchField {
  field_internal::FieldShape shape = field_internal::MakeShape(FieldOptions{});
  torch::Tensor table, v1, g1, b1, v2, g2, b2;

  TorchField() {
    // The engine's initialisation, so both models start from the same parameters.
    ParameterStore store;
    SdfField field(FieldOptions{}, kBox, store);
    auto from = [](std::span<const float> values, std::vector<int64_t> sizes) {
      return torch::from_blob(const_cast<float*>(values.data()), sizes, torch::kFloat32).clone();
    };
    const auto mlp = store.values(field.mlp_group());
    const int64_t hd = shape.hidden, in = shape.inputs;
    table = from(store.values(field.hash_grid_group()), {int64_t(shape.table_rows), 2});
    v1 = from(mlp.subspan(shape.v1, hd * in), {hd, in});
    v1 += 0.1 * torch::randn_like(v1);  // as in field_bench: make the encoding matter
    g1 = from(mlp.subspan(shape.g1, hd), {hd});
    b1 = from(mlp.subspan(shape.b1, hd), {hd});
    v2 = from(mlp.subspan(shape.v2, hd), {hd});
    g2 = from(mlp.subspan(shape.g2, 1), {1});
    b2 = from(mlp.subspan(shape.b2, 1), {1});
    for (torch::Tensor* t : {&table, &v1, &g1, &b1, &v2, &g2, &b2}) t->requires_grad_(true);
  }

  torch::Tensor Forward(const torch::Tensor& x) const {
    const auto lo = torch::tensor({float(kBox.lo.x()), float(kBox.lo.y()), float(kBox.lo.z())});
    const auto ext =
        torch::tensor({float(kBox.hi.x() - kBox.lo.x()), float(kBox.hi.y() - kBox.lo.y()),
                       float(kBox.hi.z() - kBox.lo.z())});
    const auto u_raw = (x - lo) / ext;
    const auto u = u_raw.clamp(0, 1);
    std::vector<torch::Tensor> inputs = {2 * u_raw - 1};
    const int64_t mask = shape.table_size - 1;
    for (const auto& level : shape.grid) {
      const auto pos = u * level.resolution;
      const auto cell = pos.detach().floor().clamp_max(level.resolution - 1);
      const auto t = pos - cell;
      const auto i = cell.to(torch::kInt64);
      torch::Tensor enc;
      for (int c = 0; c < 8; ++c) {
        const int bx = c & 1, by = (c >> 1) & 1, bz = (c >> 2) & 1;
        const auto ix = i.select(1, 0) + bx, iy = i.select(1, 1) + by, iz = i.select(1, 2) + bz;
        torch::Tensor index;
        if (level.dense) {
          const int64_t s = level.resolution + 1;
          index = ix + s * (iy + s * iz);
        } else {
          index = ix.bitwise_xor(iy * int64_t{2654435761})
                      .bitwise_xor(iz * int64_t{805459861})
                      .bitwise_and(mask);
        }
        index = index + static_cast<int64_t>(level.first_row);
        const auto wx = bx ? t.select(1, 0) : 1 - t.select(1, 0);
        const auto wy = by ? t.select(1, 1) : 1 - t.select(1, 1);
        const auto wz = bz ? t.select(1, 2) : 1 - t.select(1, 2);
        const auto term = (wx * wy * wz).unsqueeze(1) * table.index_select(0, index);
        enc = c == 0 ? term : enc + term;
      }
      inputs.push_back(enc);
    }
    const auto in = torch::cat(inputs, 1);
    const auto w1 = g1.unsqueeze(1) * v1 / v1.norm(2, {1}, true);
    const auto w2 = g2 * v2 / v2.norm();
    const auto h = torch::nn::functional::softplus(
        torch::addmm(b1, in, w1.t()), torch::nn::functional::SoftplusFuncOptions().beta(100));
    return torch::mv(h, w2) + b2;
  }
};

struct Setup {
  TorchField model;
  torch::Tensor points, dl_df, dl_dgrad;
  explicit Setup(int64_t n) {
    torch::manual_seed(1);
    points = torch::rand({n, 3}) * 10 - 5;
    dl_df = torch::randn({n});
    dl_dgrad = torch::randn({n, 3});
  }
};

Setup& SetupFor(int64_t n) {
  static std::vector<std::unique_ptr<Setup>> setups;
  for (auto& s : setups)
    if (s->points.size(0) == n) return *s;
  setups.push_back(std::make_unique<Setup>(n));
  return *setups.back();
}

void Report(benchmark::State& state, int64_t n) {
  state.SetItemsProcessed(state.iterations() * n);
  state.counters["threads"] = torch::get_num_threads();
}

void BM_TorchForward(benchmark::State& state) {
  Setup& s = SetupFor(state.range(0));
  torch::NoGradGuard no_grad;
  for (auto _ : state) benchmark::DoNotOptimize(s.model.Forward(s.points).data_ptr<float>());
  Report(state, state.range(0));
}

void BM_TorchForwardWithGradient(benchmark::State& state) {
  Setup& s = SetupFor(state.range(0));
  for (auto _ : state) {
    const auto x = s.points.clone().requires_grad_(true);
    const auto f = s.model.Forward(x);
    const auto grad = torch::autograd::grad({f}, {x}, {torch::ones_like(f)})[0];
    benchmark::DoNotOptimize(grad.data_ptr<float>());
  }
  Report(state, state.range(0));
}

void BM_TorchTrainingPass(benchmark::State& state) {
  Setup& s = SetupFor(state.range(0));
  for (auto _ : state) {
    const auto x = s.points.clone().requires_grad_(true);
    const auto f = s.model.Forward(x);
    const auto grad = torch::autograd::grad({f}, {x}, {torch::ones_like(f)},
                                            /*retain_graph=*/true, /*create_graph=*/true)[0];
    const auto loss = (s.dl_df * f).sum() + (s.dl_dgrad * grad).sum();
    loss.backward();
    for (torch::Tensor* t : {&s.model.table, &s.model.v1, &s.model.g1, &s.model.b1, &s.model.v2,
                             &s.model.g2, &s.model.b2})
      t->mutable_grad().zero_();
  }
  Report(state, state.range(0));
}

BENCHMARK(BM_TorchForward)
    ->Arg(1 << 16)
    ->Arg(1 << 18)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
BENCHMARK(BM_TorchForwardWithGradient)
    ->Arg(1 << 16)
    ->Arg(1 << 18)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
BENCHMARK(BM_TorchTrainingPass)
    ->Arg(1 << 16)
    ->Arg(1 << 18)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

}  // namespace
}  // namespace semfield

int main(int argc, char** argv) {
  const char* threads = std::getenv("SEMFIELD_TORCH_THREADS");
  torch::set_num_threads(threads ? std::atoi(threads) : 2);
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
