#include "semfield/pipeline/reconstruction_outputs.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <numbers>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "semfield/core/error.h"
#include "semfield/core/parallel.h"
#include "semfield/io/atomic_file.h"
#include "semfield/io/dataset.h"
#include "semfield/io/image_file.h"
#include "semfield/io/mesh_io.h"
#include "semfield/io/npz.h"
#include "semfield/mesh/mesh_ops.h"

namespace semfield {
namespace {

namespace fs = std::filesystem;

constexpr char kHistoryHeader[] =
    "step,loss,depth,eikonal,sparse,bse,reg,solid,bse_kept,s,rays,samples,occupied,seconds";

std::string HistoryRow(const StepStats& s) {
  return fmt::format(
      "{},{:.6g},{:.6g},{:.6g},{:.6g},{:.6g},{:.6g},{:.6g},{:.4f},{:.6g},{},{},{:.4f},{:.4f}\n",
      s.step, s.loss, s.depth, s.eikonal, s.sparse, s.bse, s.reg, s.solid, s.bse_kept_fraction, s.s,
      s.rays, s.samples, s.occupied_fraction, s.seconds);
}

// The history's rows before `step`, after the header.
std::string HistoryBefore(const fs::path& path, int step) {
  std::ifstream in(path);
  std::string line, kept = std::string(kHistoryHeader) + "\n";
  if (step == 0) return kept;
  std::getline(in, line);  // header
  while (std::getline(in, line)) {
    if (line.empty()) continue;
    int row_step = 0;
    try {
      row_step = std::stoi(line.substr(0, line.find(',')));
    } catch (const std::exception&) {
      ThrowFileError(path, "corrupt row '" + line + "'");
    }
    if (row_step >= step) break;
    kept += line + "\n";
  }
  return kept;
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

// The inverse of Stack: a C-order float32 (K, H, W) array, or (H, W, K) when `interleaved`,
// with `K` planes unless `K` is 0, as K images.
std::vector<FloatImage> Unstack(const NpzArchive& archive, const std::string& name,
                                bool interleaved, std::int64_t K, const fs::path& path) {
  const NpyArray& a = RequireArray(archive, name, path);
  if (a.type != NpyType::kFloat32 || a.shape.size() != 3 || a.fortran_order ||
      (K > 0 && a.shape[interleaved ? 2 : 0] != K))
    ThrowFileError(path, fmt::format("{} must be a C-order float32 {} array, is {}", name,
                                     interleaved ? "(H, W, 3)" : "(K, H, W)", a.ShapeString()));
  const std::int64_t planes = a.shape[interleaved ? 2 : 0];
  const std::int64_t H = a.shape[interleaved ? 0 : 1], W = a.shape[interleaved ? 1 : 2];
  std::vector<FloatImage> images(planes, FloatImage(H, W));
  const auto* values = reinterpret_cast<const float*>(a.data.data());
  for (std::int64_t k = 0; k < planes; ++k)
    for (std::int64_t i = 0; i < H * W; ++i)
      images[k].data()[i] = values[interleaved ? i * planes + k : k * H * W + i];
  return images;
}

// Values in [lo, hi] to 8 bits for looking at; NaN is black.
ByteImage Picture(const FloatImage& image, float lo, float hi) {
  return ToByteImage(((image.array() - lo) / (hi - lo)).matrix());
}

}  // namespace

LossHistory::LossHistory(const fs::path& path, int first_step) : path_(path) {
  WriteTextAtomically(path, HistoryBefore(path, first_step));
  out_.open(path, std::ios::app);
  if (!out_) ThrowFileError(path, "cannot be opened for writing");
}

void LossHistory::Append(const StepStats& step) { out_ << HistoryRow(step); }

void LossHistory::Flush() {
  out_.flush();
  if (!out_) ThrowFileError(path_, "write failed");
}

std::vector<double> LossHistoryTable::Column(const std::string& name) const {
  const auto it = std::find(columns.begin(), columns.end(), name);
  if (it == columns.end()) return {};
  const std::size_t k = it - columns.begin();
  std::vector<double> out;
  for (const auto& row : rows) out.push_back(k < row.size() ? row[k] : NAN);
  return out;
}

LossHistoryTable ReadLossHistory(const fs::path& path) {
  std::ifstream in(path);
  if (!in) ThrowFileError(path, "cannot open");
  LossHistoryTable table;
  std::string line, cell;
  std::getline(in, line);
  for (std::istringstream header(line); std::getline(header, cell, ',');)
    table.columns.push_back(cell);
  while (std::getline(in, line)) {
    if (line.empty()) continue;
    std::vector<double>& row = table.rows.emplace_back();
    for (std::istringstream cells(line); std::getline(cells, cell, ',');) {
      char* end = nullptr;
      const double v = std::strtod(cell.c_str(), &end);
      row.push_back(end != cell.c_str() ? v : NAN);
    }
  }
  return table;
}

KeptSurface KeepSurface(TriangleMesh mesh, const Dataset& dataset, SurfaceKeep keep) {
  KeptSurface kept{.mesh = std::move(mesh), .support = {}};
  kept.support = ComputeSurfaceSupport(kept.mesh, dataset.Cameras());
  if (keep == SurfaceKeep::kSupported) {
    std::vector<int> vertex_map;
    kept.mesh = KeepTriangles(kept.mesh, SupportedTriangles(kept.mesh, kept.support), &vertex_map);
    kept.support = PickVertices(kept.support, vertex_map, kept.mesh);
  }
  const double um = dataset.manifest.um_per_unit.value_or(1.0);
  kept.coarse_offset_um.assign(kept.mesh.vertices.size(), NAN);
  for (std::size_t i = 0; i < kept.mesh.vertices.size(); ++i) {
    const int best = kept.support.best_view[i];
    if (best < 0 || !dataset.views[best].HasDepth()) continue;
    const View& view = dataset.views[best];
    const Eigen::Vector3d uvz = view.camera.Project(kept.mesh.vertices[i]);
    const int col = static_cast<int>(std::floor(uvz.x())),
              row = static_cast<int>(std::floor(uvz.y()));
    if (row < 0 || col < 0 || row >= view.depth.rows() || col >= view.depth.cols()) continue;
    const float depth = view.depth(row, col);
    if (std::isfinite(depth)) kept.coarse_offset_um[i] = static_cast<float>((uvz.z() - depth) * um);
  }
  return kept;
}

std::vector<VertexProperty> SupportProperties(const KeptSurface& surface) {
  const SurfaceSupport& support = surface.support;
  std::vector<VertexProperty> properties{{"support", {}},
                                         {"incidence_deg", support.incidence_deg},
                                         {"supported", {}},
                                         {"coarse_offset_um", surface.coarse_offset_um}};
  for (int views : support.views) properties[0].values.push_back(static_cast<float>(views));
  for (std::uint8_t s : support.supported) properties[2].values.push_back(s);
  return properties;
}

void WriteMeshes(const TriangleMesh& mesh, std::optional<double> um_per_unit,
                 const fs::path& folder, const std::vector<VertexProperty>& properties) {
  std::vector<std::pair<fs::path, const TriangleMesh*>> files;
  TriangleMesh um;
  if (um_per_unit) {
    um = mesh;
    TransformVertices(um, *um_per_unit, Eigen::Vector3d::Zero());
  }
  for (const std::string& name : ResultFolder::MeshFiles(um_per_unit.has_value()))
    files.emplace_back(folder / name, name.starts_with("mesh_um") ? &um : &mesh);
  // A file per thread: formatting the OBJs' numbers takes most of the time.
  ParallelForEach(static_cast<std::int64_t>(files.size()),
                  [&](std::int64_t i) { WriteMesh(files[i].first, *files[i].second, properties); });
}

void WriteBseOutputs(const Model& model, const ResultFolder& result) {
  const BseParameters p = model.bse_parameters();
  const BseForwardModel& bse = model.bse_model();
  nlohmann::json j = {{"c", p.c},
                      {"d", p.d},
                      {"e", p.e},
                      {"p", p.p},
                      {"segment_azimuths_deg", nlohmann::json::array()}};
  for (int i = 0; i < bse.SegmentCount(); ++i)
    j["segment_azimuths_deg"].push_back(bse.AzimuthRad(i) * 180 / std::numbers::pi);
  WriteTextAtomically(result.bse_parameters(), j.dump(2) + "\n");
  // F_i(θ, φ_i) for θ in [0°, 60°): the learned forward-model curves (SPEC §8).
  std::ostringstream csv;
  csv << "theta_deg";
  for (int i = 0; i < bse.SegmentCount(); ++i) csv << ",Q" << i + 1;
  csv << "\n";
  for (int deg = 0; deg < 60; ++deg) {
    csv << deg;
    for (int i = 0; i < bse.SegmentCount(); ++i)
      csv << "," << bse.Evaluate(p, i, deg * std::numbers::pi / 180, bse.AzimuthRad(i));
    csv << "\n";
  }
  WriteTextAtomically(result.bse_curves(), csv.str());
}

BseParameters ReadBseParameters(const fs::path& path, std::vector<double>* azimuths_deg) {
  std::ifstream in(path);
  if (!in) ThrowFileError(path, "cannot open");
  try {
    const nlohmann::json j = nlohmann::json::parse(in);
    BseParameters p;
    p.c = j.at("c").get<std::vector<double>>();
    p.d = j.at("d").get<std::vector<double>>();
    p.e = j.at("e").get<std::vector<double>>();
    const auto poly = j.at("p").get<std::vector<double>>();
    if (poly.size() != 4) ThrowFileError(path, "'p' must hold 4 numbers");
    for (int k = 0; k < 4; ++k) p.p[k] = poly[k];
    p.Check();
    if (azimuths_deg) {
      *azimuths_deg = j.at("segment_azimuths_deg").get<std::vector<double>>();
      if (static_cast<int>(azimuths_deg->size()) != p.SegmentCount())
        ThrowFileError(path, "segment_azimuths_deg must give one azimuth per segment");
    }
    return p;
  } catch (const nlohmann::json::exception& e) {
    ThrowFileError(path, std::string("malformed: ") + e.what());
  } catch (const InputError& e) {
    ThrowFileError(path, e.what());
  }
}

void WriteViewMaps(const ViewMaps& maps, const ResultFolder& result) {
  const fs::path folder = result.views();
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
  // Deflate shrinks the rendered BSE, normal and shadow maps little for the CPU it costs each
  // full-size view, time taken from the next view's rendering: stored, the views' maps take a
  // little more disk and less time (bench/README.md "Reconstruction").
  WriteNpz(result.view_maps(maps.index), archive, {"bse_predicted", "normal_map", "shadow_map"});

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

TruthViewSurface ReadTruthViewSurface(const fs::path& path) {
  const NpzArchive archive = ReadNpz(path);
  TruthViewSurface out;
  out.z_depth =
      ToFloatImage(RequireArray(archive, "depth_map", path), path.string() + ":depth_map");
  const std::vector<FloatImage> normal = Unstack(archive, "normal_map", true, 3, path);
  for (int k = 0; k < 3; ++k) {
    if (normal[k].rows() != out.z_depth.rows() || normal[k].cols() != out.z_depth.cols())
      ThrowFileError(path, "normal_map and depth_map differ in size");
    out.normal[k] = normal[k];
  }
  return out;
}

ViewMaps ReadViewMaps(const fs::path& path, int index) {
  const NpzArchive archive = ReadNpz(path);
  ViewMaps maps;
  maps.index = index;
  maps.z_depth =
      ToFloatImage(RequireArray(archive, "depth_map", path), path.string() + ":depth_map");
  maps.opacity = ToFloatImage(RequireArray(archive, "opacity", path), path.string() + ":opacity");
  const std::vector<FloatImage> normal = Unstack(archive, "normal_map", true, 3, path);
  for (int k = 0; k < 3; ++k) maps.normal[k] = normal[k];
  maps.predicted = Unstack(archive, "bse_predicted", false, 0, path);
  const auto K = static_cast<std::int64_t>(maps.predicted.size());
  maps.shadow = Unstack(archive, "shadow_map", false, K, path);
  maps.mask = Unstack(archive, "shadow_mask", false, K, path);
  for (const std::vector<FloatImage>* planes : {&maps.predicted, &maps.shadow, &maps.mask})
    for (const FloatImage& m : *planes)
      if (m.rows() != maps.z_depth.rows() || m.cols() != maps.z_depth.cols() ||
          normal[0].rows() != m.rows() || normal[0].cols() != m.cols() ||
          maps.opacity.rows() != m.rows() || maps.opacity.cols() != m.cols())
        ThrowFileError(path, "its maps differ in size");
  return maps;
}

}  // namespace semfield
