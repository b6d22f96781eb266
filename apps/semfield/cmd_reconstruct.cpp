// `semfield reconstruct DATASET -o OUT`: the NFH-SEM optimisation and its outputs (SPEC §8).
#include <atomic>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstring>
#include <fstream>
#include <future>
#include <numbers>
#include <optional>
#include <sstream>

#include <fmt/format.h>
#include <spdlog/spdlog.h>
#include <nlohmann/json.hpp>

#include "commands.h"
#include "reconstruct_config.h"
#include "semfield/core/error.h"
#include "semfield/io/atomic_file.h"
#include "semfield/io/dataset.h"
#include "semfield/io/image.h"
#include "semfield/io/mesh_io.h"
#include "semfield/io/npz.h"
#include "semfield/mesh/extract.h"
#include "semfield/mesh/mesh_ops.h"
#include "semfield/sim/ray_caster.h"
#include "semfield/train/trainer.h"
#include "semfield/train/view_renderer.h"

namespace semfield::cli {
namespace {

namespace fs = std::filesystem;

std::atomic<bool> g_interrupted{false};
extern "C" void OnInterrupt(int) { g_interrupted = true; }

struct ReconstructArgs {
  std::string dataset, output, config;
  std::vector<std::string> overrides;
  bool resume = false;
};

constexpr char kHistoryHeader[] =
    "step,loss,depth,eikonal,sparse,bse,reg,bse_kept,s,rays,samples,occupied,seconds";

// The loss history up to (not including) `step`, so a resumed run continues it seamlessly.
std::string HistoryBefore(const fs::path& path, int step) {
  std::ifstream in(path);
  std::string line, kept = std::string(kHistoryHeader) + "\n";
  std::getline(in, line);  // header
  while (std::getline(in, line)) {
    if (line.empty()) continue;
    if (std::stoi(line.substr(0, line.find(','))) >= step) break;
    kept += line + "\n";
  }
  return kept;
}

void WriteBseOutputs(const Trainer& trainer, const fs::path& out) {
  const BseParameters p = trainer.bse_parameters();
  const BseForwardModel& model = trainer.bse_model();
  nlohmann::json j = {{"c", p.c},
                      {"d", p.d},
                      {"e", p.e},
                      {"p", p.p},
                      {"segment_azimuths_deg", nlohmann::json::array()}};
  for (int i = 0; i < model.SegmentCount(); ++i)
    j["segment_azimuths_deg"].push_back(model.AzimuthRad(i) * 180 / std::numbers::pi);
  WriteTextAtomically(out / "bse_parameters.json", j.dump(2) + "\n");
  // F_i(θ, φ_i) for θ in [0°, 60°): the learned forward-model curves (SPEC §8).
  std::ostringstream csv;
  csv << "theta_deg";
  for (int i = 0; i < model.SegmentCount(); ++i) csv << ",Q" << i + 1;
  csv << "\n";
  for (int deg = 0; deg < 60; ++deg) {
    csv << deg;
    for (int i = 0; i < model.SegmentCount(); ++i)
      csv << "," << model.Evaluate(p, i, deg * std::numbers::pi / 180, model.AzimuthRad(i));
    csv << "\n";
  }
  WriteTextAtomically(out / "bse_curves.csv", csv.str());
}

// K images of equal size stacked as a (K, H, W) float32 array, or interleaved (H, W, K).
NpyArray Stack(const std::vector<const FloatImage*>& images, bool interleaved) {
  const std::int64_t K = static_cast<std::int64_t>(images.size()), H = images[0]->rows(),
                     W = images[0]->cols();
  NpyArray a;
  a.type = NpyType::kFloat32;
  a.shape = interleaved ? std::vector<std::int64_t>{H, W, K} : std::vector<std::int64_t>{K, H, W};
  std::vector<float> values(static_cast<std::size_t>(K * H * W));
  for (std::int64_t k = 0; k < K; ++k)
    for (std::int64_t i = 0; i < H * W; ++i)
      values[interleaved ? i * K + k : k * H * W + i] = images[k]->data()[i];
  a.data.resize(values.size() * sizeof(float));
  std::memcpy(a.data.data(), values.data(), a.data.size());
  return a;
}

// Values in [lo, hi] to 8 bits for looking at; NaN is black.
ByteImage Picture(const FloatImage& image, float lo, float hi) {
  return ToByteImage(((image.array() - lo) / (hi - lo)).matrix());
}

void WriteViewMaps(const ViewMaps& maps, const fs::path& folder) {
  const std::string stem = ViewFileStem(maps.index);
  const int K = static_cast<int>(maps.predicted.size());
  NpzArchive archive;
  archive["depth_map"] = FromFloatImage(maps.z_depth);
  archive["opacity"] = FromFloatImage(maps.opacity);
  archive["normal_map"] = Stack({&maps.normal[0], &maps.normal[1], &maps.normal[2]}, true);
  std::vector<const FloatImage*> predicted, shadow, mask;
  for (int q = 0; q < K; ++q) {
    predicted.push_back(&maps.predicted[q]);
    shadow.push_back(&maps.shadow[q]);
    mask.push_back(&maps.mask[q]);
  }
  archive["bse_predicted"] = Stack(predicted, false);
  archive["shadow_map"] = Stack(shadow, false);
  archive["shadow_mask"] = Stack(mask, false);
  WriteNpz(folder / (stem + ".npz"), archive);

  float lo = INFINITY, hi = -INFINITY;
  for (Eigen::Index i = 0; i < maps.z_depth.size(); ++i) {
    const float z = maps.z_depth.data()[i];
    if (std::isnan(z)) continue;
    lo = std::min(lo, z);
    hi = std::max(hi, z);
  }
  // Near is bright, as in a height map seen from the detector.
  if (lo < hi) WriteGreyImage(folder / (stem + "_depth.png"), Picture(maps.z_depth, hi, lo));
  const int H = static_cast<int>(maps.z_depth.rows()), W = static_cast<int>(maps.z_depth.cols());
  std::vector<std::uint8_t> rgb(3 * static_cast<std::size_t>(H) * W, 0);
  for (int k = 0; k < 3; ++k) {
    const ByteImage channel = Picture(maps.normal[k], -1.0f, 1.0f);
    for (int i = 0; i < H * W; ++i) rgb[3 * i + k] = channel.data()[i];
  }
  WriteRgbImage(folder / (stem + "_normal.png"), W, H, rgb);
  for (int q = 0; q < K; ++q) {
    const std::string segment = "_Q" + std::to_string(q + 1);
    WriteGreyImage(folder / (stem + segment + "_predicted.png"),
                   Picture(maps.predicted[q], 0.0f, 1.0f));
    // ψ̂ is small where the model fits: ×4 so that shadows stand out.
    WriteGreyImage(folder / (stem + segment + "_shadow.png"), Picture(maps.shadow[q], 0.0f, 0.25f));
    WriteGreyImage(folder / (stem + segment + "_mask.png"), Picture(maps.mask[q], 0.0f, 1.0f));
  }
}

int RunReconstruct(const ReconstructArgs& args) {
  const Dataset dataset = ReadDataset(args.dataset);
  ReconstructConfig config;
  config.train.weights = LossWeights::For(dataset.manifest.specimen);
  if (!args.config.empty()) ApplyConfigFile(config, args.config);
  for (const std::string& o : args.overrides) ApplyOverride(config, o);
  config.train.Check();
  config.extract.Check();

  const fs::path out = args.output;
  fs::create_directories(out);
  WriteTextAtomically(out / "config.yaml", DumpConfig(config));
  Trainer trainer(dataset, config.train);
  const fs::path checkpoint = out / "checkpoint";
  const fs::path history_path = out / "loss_history.csv";
  if (args.resume) {
    trainer.LoadCheckpoint(checkpoint);
    spdlog::info("resumed from {} at step {}", checkpoint.string(), trainer.step());
  }
  std::ofstream history;
  {
    const std::string before = args.resume ? HistoryBefore(history_path, trainer.step())
                                           : std::string(kHistoryHeader) + "\n";
    WriteTextAtomically(history_path, before);
    history.open(history_path, std::ios::app);
  }
  const TrainingScene& scene = trainer.scene();
  spdlog::info(
      "{} views of {}x{} px, {} segments; scene box [{:.4g} {:.4g} {:.4g}]–[{:.4g} {:.4g} {:.4g}]; "
      "{} steps",
      scene.views.size(), scene.width, scene.height, dataset.SegmentCount(), scene.scene_box.lo.x(),
      scene.scene_box.lo.y(), scene.scene_box.lo.z(), scene.scene_box.hi.x(),
      scene.scene_box.hi.y(), scene.scene_box.hi.z(), config.train.steps);

  g_interrupted = false;
  const auto previous = std::signal(SIGINT, OnInterrupt);
  const auto start = std::chrono::steady_clock::now();
  const int first_step = trainer.step();
  std::int64_t samples = 0;
  while (!trainer.Done()) {
    const StepStats s = trainer.Step();
    samples += s.samples;
    history << fmt::format(
        "{},{:.6g},{:.6g},{:.6g},{:.6g},{:.6g},{:.6g},{:.4f},{:.6g},{},{},{:.4f},{:.4f}\n", s.step,
        s.loss, s.depth, s.eikonal, s.sparse, s.bse, s.reg, s.bse_kept_fraction, s.s, s.rays,
        s.samples, s.occupied_fraction, s.seconds);
    const int done = trainer.step() - first_step;
    if (trainer.step() % config.log_every == 0 || trainer.Done()) {
      history.flush();
      const double elapsed =
          std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      const double eta = elapsed / done * (config.train.steps - trainer.step());
      spdlog::info(
          "step {:>5}/{}  loss {:.4f}  depth {:.4f}  eik {:.4f}  bse {:.4f}  s {:.1f}  rays {}  "
          "{:.0f} k samples/s  ETA {:.0f} s",
          trainer.step(), config.train.steps, s.loss, s.depth, s.eikonal, s.bse, s.s, s.rays,
          samples / elapsed / 1e3, eta);
    }
    const bool periodic =
        config.checkpoint_every > 0 && trainer.step() % config.checkpoint_every == 0;
    if (periodic || g_interrupted) trainer.SaveCheckpoint(checkpoint);
    if (g_interrupted) {
      std::signal(SIGINT, previous);
      spdlog::warn("interrupted at step {}: checkpoint saved; continue with --resume",
                   trainer.step());
      return 130;
    }
  }
  std::signal(SIGINT, previous);
  trainer.SaveCheckpoint(checkpoint);

  spdlog::info("extracting the surface ({}³ fine grid)", config.extract.resolution);
  ExtractionStats stats;
  TriangleMesh mesh = ExtractSurface(
      [&](const float* p, std::size_t n, float* f) { trainer.field().Forward(p, n, f); },
      scene.training_box, config.extract, &stats);
  if (mesh.Empty())
    throw InputError("the reconstructed field has no zero level set inside the scene box");
  // The view maps at full image size are cast against the surface (training coordinates).
  std::optional<RayCaster> surface;
  if (config.drop_unseen) {
    surface.emplace(mesh, false);
    const std::size_t before = mesh.triangles.size();
    int kept = 0, components = 0;
    mesh = KeepComponents(mesh, TrianglesSeen(scene, *surface, 2), &kept, &components);
    surface.reset();
    spdlog::info("kept the {} of {} surface components that a view sees ({} of {} triangles)", kept,
                 components, mesh.triangles.size(), before);
    if (mesh.Empty()) throw InputError("no view sees the reconstructed surface");
  }
  if (config.view_map_stride > 0) surface.emplace(mesh, false);
  TransformVertices(mesh, 1.0 / scene.frame.scale, scene.frame.centre);
  WriteMesh(out / "mesh.ply", mesh);
  WriteMesh(out / "mesh.obj", mesh);
  if (dataset.manifest.um_per_unit) {
    TriangleMesh um = mesh;
    TransformVertices(um, *dataset.manifest.um_per_unit, Eigen::Vector3d::Zero());
    WriteMesh(out / "mesh_um.ply", um);
  }
  spdlog::info("mesh: {} triangles; field evaluated at {} fine points of {} ({:.1f} %)",
               mesh.triangles.size(), stats.fine_points, stats.dense_points,
               100.0 * stats.fine_points / stats.dense_points);
  WriteBseOutputs(trainer, out);
  if (config.view_map_stride > 0) {
    // Each view's files are compressed and written while the next view renders.
    std::future<void> writing;
    for (std::size_t v = 0; v < scene.views.size(); ++v) {
      ViewMaps maps =
          RenderViewMaps(trainer, static_cast<int>(v), config.view_map_stride, &*surface);
      if (writing.valid()) writing.get();
      writing = std::async(std::launch::async,
                           [&out, maps = std::move(maps)] { WriteViewMaps(maps, out / "views"); });
      spdlog::info("view maps {}/{}", v + 1, scene.views.size());
    }
    if (writing.valid()) writing.get();
  }
  spdlog::info("wrote {}", out.string());
  return 0;
}

}  // namespace

Command AddReconstructCommand(CLI::App& app) {
  auto args = std::make_shared<ReconstructArgs>();
  CLI::App* cmd = app.add_subcommand("reconstruct",
                                     "Reconstruct the surface of a dataset (NFH-SEM, SPEC §5–§8)");
  cmd->add_option("dataset", args->dataset, "Dataset folder")->required();
  cmd->add_option("-o,--output", args->output, "Output folder")->required();
  cmd->add_option("--config", args->config, "YAML file of settings (dotted keys or nested maps)");
  cmd->add_flag("--resume", args->resume, "Continue from OUTPUT/checkpoint");
  cmd->add_option("overrides", args->overrides,
                  "Settings as key=value, e.g. train.steps=500 loss.bse=0");
  return {cmd, [args] { return RunReconstruct(*args); }};
}

}  // namespace semfield::cli
