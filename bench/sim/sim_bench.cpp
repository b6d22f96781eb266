// Timed run of the full simulator (SPEC §9 performance target: 37 views of 1024×768, 4Q,
// 64 shadow rays per segment within 3 minutes on 2 cores). Prints the wall time, the peak
// resident memory and the Chamfer distance of the coarse geometry to the truth; optionally
// writes a contact sheet (Q1..QK and SE of one view) for the documentation.
//
//   sim_bench --specimen terrace --output /tmp/terrace [--contact-sheet docs/x.png] [--view 10]
#include <sys/resource.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <random>
#include <string>

#include <nanoflann.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "semfield/io/image_file.h"
#include "semfield/io/mesh_io.h"
#include "semfield/sim/simulate.h"
#include "semfield/sim/specimens.h"

namespace {

using semfield::TriangleMesh;

// Points uniformly by area on the part of the mesh inside `crop` (triangles overlapping it
// are sampled, points outside it rejected).
std::vector<Eigen::Vector3d> SampleByArea(const TriangleMesh& mesh, const Eigen::AlignedBox3d& crop,
                                          int count, std::uint64_t seed) {
  std::vector<double> cumulative;
  std::vector<int> kept;
  double total = 0;
  for (int t = 0; t < static_cast<int>(mesh.triangles.size()); ++t) {
    const Eigen::Vector3i& f = mesh.triangles[t];
    Eigen::AlignedBox3d box;
    for (int k = 0; k < 3; ++k) box.extend(mesh.vertices[f[k]]);
    if (!crop.intersects(box)) continue;
    const Eigen::Vector3d a = mesh.vertices[f[0]], b = mesh.vertices[f[1]], c = mesh.vertices[f[2]];
    total += 0.5 * (b - a).cross(c - a).norm();
    cumulative.push_back(total);
    kept.push_back(t);
  }
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0, 1);
  std::vector<Eigen::Vector3d> points;
  for (long tries = 0; static_cast<int>(points.size()) < count && total > 0 && tries < 100L * count;
       ++tries) {
    const size_t k =
        std::lower_bound(cumulative.begin(), cumulative.end(), u(rng) * total) - cumulative.begin();
    const Eigen::Vector3i& f = mesh.triangles[kept[std::min(k, kept.size() - 1)]];
    const double r1 = std::sqrt(u(rng)), r2 = u(rng);
    const Eigen::Vector3d p = (1 - r1) * mesh.vertices[f[0]] + r1 * (1 - r2) * mesh.vertices[f[1]] +
                              r1 * r2 * mesh.vertices[f[2]];
    if (crop.contains(p)) points.push_back(p);
  }
  return points;
}

struct Cloud {
  std::vector<Eigen::Vector3d> points;
  size_t kdtree_get_point_count() const { return points.size(); }
  double kdtree_get_pt(size_t i, size_t d) const { return points[i][d]; }
  template <class Box>
  bool kdtree_get_bbox(Box&) const {
    return false;
  }
};
using Tree =
    nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<double, Cloud>, Cloud, 3>;

double MeanNearest(const Cloud& from, const Cloud& to) {
  Tree tree(3, to, nanoflann::KDTreeSingleIndexAdaptorParams(16));
  tree.buildIndex();
  double sum = 0;
  for (const Eigen::Vector3d& p : from.points) {
    unsigned index;
    double squared;
    tree.knnSearch(p.data(), 1, &index, &squared);
    sum += std::sqrt(squared);
  }
  return sum / from.points.size();
}

void WriteContactSheet(const std::filesystem::path& dataset, int segments, int view,
                       const std::filesystem::path& out) {
  char stem[16];
  std::snprintf(stem, sizeof stem, "%03d.png", view);
  std::vector<cv::Mat> tiles;
  std::vector<std::string> names;
  for (int q = 1; q <= segments; ++q) names.push_back("Q" + std::to_string(q));
  names.push_back("SE");
  for (const std::string& name : names) {
    cv::Mat image = cv::imread((dataset / name / stem).string(), cv::IMREAD_GRAYSCALE);
    cv::Mat small;
    cv::resize(image, small, cv::Size(image.cols / 2, image.rows / 2), 0, 0, cv::INTER_AREA);
    cv::putText(small, name, {12, 36}, cv::FONT_HERSHEY_SIMPLEX, 1.1, 255, 2);
    tiles.push_back(small);
  }
  while (tiles.size() % 3) tiles.push_back(cv::Mat::zeros(tiles[0].size(), CV_8U));
  std::vector<cv::Mat> rows;
  for (size_t i = 0; i < tiles.size(); i += 3) {
    cv::Mat row;
    cv::hconcat(std::vector<cv::Mat>(tiles.begin() + i, tiles.begin() + i + 3), row);
    rows.push_back(row);
  }
  cv::Mat sheet;
  cv::vconcat(rows, sheet);
  std::filesystem::create_directories(out.parent_path());
  cv::imwrite(out.string(), sheet);
}

}  // namespace

int main(int argc, char** argv) {
  std::string specimen_name = "terrace", output = "/tmp/semfield_sim_bench", sheet;
  int view = 10, rays = 64;
  bool early_out = false;
  bool reuse = false;   // --reuse 1: measure an existing output instead of simulating
  bool sample = false;  // --sample-views 1: five representative views, for A/B timing
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string key = argv[i], value = argv[i + 1];
    if (key == "--specimen")
      specimen_name = value;
    else if (key == "--output")
      output = value;
    else if (key == "--contact-sheet")
      sheet = value;
    else if (key == "--view")
      view = std::stoi(value);
    else if (key == "--shadow-rays")
      rays = std::stoi(value);
    else if (key == "--reuse")
      reuse = value == "1";
    else if (key == "--sample-views")
      sample = value == "1";
    else if (key == "--early-out")
      early_out = value == "1";
    else {
      std::fprintf(stderr, "unknown option %s\n", key.c_str());
      return 2;
    }
  }
  const semfield::ProceduralSpecimen kind =
      semfield::ParseEnum<semfield::ProceduralSpecimen>(specimen_name);
  semfield::SpecimenOptions specimen_options;
  const TriangleMesh specimen = semfield::MakeSpecimen(kind, specimen_options);
  semfield::SimulationOptions options;
  options.name = specimen_name;
  options.specimen_class = semfield::ClassOf(kind);
  options.shadow_rays_per_segment = rays;
  options.shadow_early_out = early_out;
  if (sample)
    options.views = {{semfield::TiltAxis::kX, -45},
                     {semfield::TiltAxis::kX, -15},
                     {semfield::TiltAxis::kNone, 0},
                     {semfield::TiltAxis::kX, 30},
                     {semfield::TiltAxis::kY, 45}};
  if (!reuse) {
    std::filesystem::remove_all(output);
    const auto start = std::chrono::steady_clock::now();
    const semfield::SimulationSummary summary = semfield::Simulate(specimen, options, output);
    const double seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    rusage usage{};
    getrusage(RUSAGE_SELF, &usage);
    std::printf(
        "%s: %d views %dx%d, %d shadow rays/segment%s: %.1f s (scene %.1f, coarse %.1f, views "
        "%.1f, "
        "writing %.1f), peak RSS %.0f MiB, CPU %.1f s\n",
        specimen_name.c_str(), summary.views, options.width, options.height, rays,
        early_out ? " (early out)" : "", seconds, summary.seconds_scene, summary.seconds_coarse,
        summary.seconds_views, summary.seconds_writing, usage.ru_maxrss / 1024.0,
        usage.ru_utime.tv_sec + usage.ru_utime.tv_usec * 1e-6);
  }

  // Chamfer distance (SPEC §10) of the coarse geometry to the visible truth, both cropped
  // to the specimen's bounds plus 2 µm and to z ≥ 1 µm: the specimen, not the substrate
  // (whose square in the truth mesh also runs under the specimen, unseen).
  Eigen::AlignedBox3d crop = semfield::SpecimenBounds(specimen);
  crop.min() -= Eigen::Vector3d::Constant(2.0);
  crop.max() += Eigen::Vector3d::Constant(2.0);
  crop.min().z() = 1.0;
  const TriangleMesh truth =
      semfield::ReadMesh(std::filesystem::path(output) / "truth/visible_mesh.ply");
  const TriangleMesh coarse =
      semfield::ReadMesh(std::filesystem::path(output) / "truth/coarse_mesh.ply");
  const Cloud a{SampleByArea(truth, crop, 200000, 1)}, b{SampleByArea(coarse, crop, 200000, 2)};
  const double ab = MeanNearest(a, b), ba = MeanNearest(b, a);
  std::printf("coarse geometry vs truth: Chamfer %.3f µm (truth→coarse %.3f, coarse→truth %.3f)\n",
              0.5 * (ab + ba), ab, ba);
  if (!sheet.empty()) WriteContactSheet(output, options.detector.SegmentCount(), view, sheet);
  return 0;
}
