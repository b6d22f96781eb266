#include "semfield/report/report.h"

#include <cmath>
#include <cstring>
#include <fstream>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "semfield/core/error.h"
#include "semfield/io/image_file.h"
#include "semfield/io/mesh_io.h"
#include "semfield/mesh/mesh_ops.h"
#include "semfield/pipeline/reconstruction_outputs.h"
#include "support/temp_dir.h"

namespace semfield {
namespace {

namespace fs = std::filesystem;

// A 4 × 3 × 1 box standing on z = 0, outward triangles.
TriangleMesh Box() {
  TriangleMesh m;
  for (int k = 0; k < 8; ++k)
    m.vertices.emplace_back(k & 1 ? 2 : -2, k & 2 ? 1.5 : -1.5, k & 4 ? 1 : 0);
  m.triangles = {{0, 2, 1}, {1, 2, 3}, {4, 5, 6}, {5, 7, 6}, {0, 1, 4}, {1, 5, 4},
                 {2, 6, 3}, {3, 6, 7}, {0, 4, 2}, {2, 4, 6}, {1, 3, 5}, {3, 7, 5}};
  return m;
}

// One orthographic top view of 64 × 48 px of 0.1 scene units, 4Q, grey images; µm = 0.5 × units.
Dataset TopViewDataset() {
  Dataset d;
  d.root = "synthetic";
  d.manifest.name = "box";
  d.manifest.projection = Projection::kOrthographic;
  d.manifest.um_per_unit = 0.5;
  View v{
      .index = 1,
      .camera = Camera(Projection::kOrthographic, OrthographicIntrinsics(0.1, 64, 48),
                       Eigen::Vector3d(1, -1, -1).asDiagonal().toDenseMatrix(), {0, 0, 10}, 64, 48),
      .depth = {},
      .confidence = {},
      .segments = {},
      .se = {}};
  for (int q = 0; q < 4; ++q) v.segments.push_back(ByteImage::Constant(48, 64, 128));
  d.views.push_back(v);
  return d;
}

ViewMaps FlatMaps(int index) {
  ViewMaps m;
  m.index = index;
  m.z_depth = FloatImage::Constant(24, 32, 9);
  m.z_depth(0, 0) = NAN;
  m.opacity = FloatImage::Constant(24, 32, 1);
  m.normal = {FloatImage::Zero(24, 32), FloatImage::Zero(24, 32), FloatImage::Ones(24, 32)};
  for (int q = 0; q < 4; ++q) {
    m.predicted.push_back(FloatImage::Constant(24, 32, 0.5f + 0.05f * q));
    m.shadow.push_back(FloatImage::Constant(24, 32, 0.1f));
    m.mask.push_back(FloatImage::Ones(24, 32));
  }
  return m;
}

void WriteText(const fs::path& path, const std::string& text) {
  fs::create_directories(path.parent_path());
  std::ofstream(path) << text;
}

// A result folder as a finished run leaves it, with `views` and bse_parameters.json or not.
void WriteResult(const fs::path& dir, bool views, bool detector) {
  WriteMesh(dir / "mesh.ply", Box());
  WriteText(
      dir / "loss_history.csv",
      "step,loss,depth,eikonal,sparse,bse,reg,solid,bse_kept,s,rays,samples,occupied,seconds\n"
      "0,1.0,0.5,0.1,0.2,0,0,0.1,0,20,256,1000,0.5,0.1\n"
      "1,0.5,0.25,0.1,0.2,0.1,1e-20,0.1,0.6,21,256,1000,0.5,0.1\n");
  if (detector)
    WriteText(dir / "bse_parameters.json",
              R"({"c": [0.5, 0.5, 0.5, 0.5], "d": [0.3, 0.3, 0.3, 0.3], "e": [0.1, 0.1, 0.1, 0.1],
                  "p": [0, 0, 0, 0], "segment_azimuths_deg": [-65, 205, 115, 25]})");
  if (views) {
    fs::create_directories(dir / "views");
    WriteViewMaps(FlatMaps(1), ResultFolder(dir));
  }
}

std::string Slurp(const fs::path& path) { return testing::Slurp(path); }

std::vector<std::uint8_t> FromBase64(const std::string& text) {
  auto value = [](char c) -> int {
    if (c >= 'A' && c <= 'Z') return c - 'A';
    if (c >= 'a' && c <= 'z') return c - 'a' + 26;
    if (c >= '0' && c <= '9') return c - '0' + 52;
    return c == '+' ? 62 : 63;
  };
  std::vector<std::uint8_t> out;
  for (std::size_t i = 0; i + 3 < text.size(); i += 4) {
    const unsigned v = value(text[i]) << 18 | value(text[i + 1]) << 12 |
                       (text[i + 2] == '=' ? 0 : value(text[i + 2]) << 6) |
                       (text[i + 3] == '=' ? 0 : value(text[i + 3]));
    out.push_back(v >> 16 & 255);
    if (text[i + 2] != '=') out.push_back(v >> 8 & 255);
    if (text[i + 3] != '=') out.push_back(v & 255);
  }
  return out;
}

// The viewer's mesh as the page embeds it.
nlohmann::json EmbeddedMesh(const std::string& page) {
  const std::string open = "<script id=\"semfield-mesh\" type=\"application/json\">";
  const std::size_t start = page.find(open);
  if (start == std::string::npos) return nullptr;
  const std::size_t end = page.find("</script>", start);
  return nlohmann::json::parse(page.substr(start + open.size(), end - start - open.size()));
}

TEST(Report, DrawsEveryFigureAndEmbedsTheMeshInMicrometres) {
  testing::TempDir dir;
  WriteResult(dir.path(), true, true);
  WriteText(dir / "metrics.json", R"({"reconstruction": {"chamfer": 0.1234, "fscore": 0.9},
                                      "support": {"supported": {"chamfer": 0.0567},
                                                  "supported_area_um2": 75,
                                                  "unsupported_area_um2": 25},
                                      "E_BSE": 0.01, "S_shadow": 0.8})");
  WriteText(dir / "tsdf" / "metrics.json", R"({"reconstruction": {"chamfer": 0.4321}})");
  WriteText(dir / "tsdf" / "baseline.json", R"({"method": "tsdf"})");
  ReportOptions options;
  options.compare = {dir / "tsdf"};
  const ReportSummary summary = WriteReport(dir.path(), TopViewDataset(), options);
  std::vector<std::string> names;
  for (const fs::path& f : summary.figures) {
    names.push_back(f.filename().string());
    const auto [width, height] = ReadPngSize(f);
    EXPECT_GT(width, 200) << f;
    EXPECT_GT(height, 100) << f;
  }
  EXPECT_EQ(names, (std::vector<std::string>{"renderings.png", "heightmap.png", "view_001.png",
                                             "view_001_depth.png", "view_001_normals.png",
                                             "bse_model.png", "losses.png"}));
  ASSERT_EQ(summary.page, dir / "report" / "index.html");
  const std::string page = Slurp(summary.page);
  // The metrics of this result and of the compared one, as semfield eval wrote them.
  EXPECT_NE(page.find("<td>this reconstruction</td><td>0.1234</td>"), std::string::npos);
  EXPECT_NE(page.find("<td>tsdf (tsdf)</td><td>0.4321</td>"), std::string::npos);
  EXPECT_NE(page.find("<td>this reconstruction: the part the views support (75 % of the "
                      "area)</td><td>0.0567</td>"),
            std::string::npos);
  EXPECT_EQ(page.find("<td>tsdf (tsdf): the part"), std::string::npos);  // no support block
  EXPECT_NE(page.find("<td>Q4</td><td>25.0</td><td>0.5000</td>"), std::string::npos);  // Φ̂
  // Self-contained: the figures inline, the viewer script inline.
  EXPECT_NE(page.find("src=\"data:image/png;base64,"), std::string::npos);
  EXPECT_EQ(page.find("src=\"http"), std::string::npos);
  EXPECT_NE(page.find("window.semfieldViewer"), std::string::npos);
  // The box in µm (0.5 µm per unit): 12 triangles, none coarsened away.
  const nlohmann::json mesh = EmbeddedMesh(page);
  ASSERT_TRUE(mesh.is_object());
  EXPECT_EQ(mesh["unit"], "µm");
  const std::vector<std::uint8_t> positions = FromBase64(mesh["positions"]);
  const std::vector<std::uint8_t> indices = FromBase64(mesh["indices"]);
  ASSERT_EQ(positions.size(), 8 * 3 * sizeof(float));
  EXPECT_EQ(indices.size(), 12 * 3 * sizeof(std::uint32_t));
  Eigen::Vector3f lo = Eigen::Vector3f::Constant(INFINITY), hi = -lo;
  for (int v = 0; v < 8; ++v) {
    Eigen::Vector3f p;
    std::memcpy(p.data(), positions.data() + 12 * v, 12);
    lo = lo.cwiseMin(p), hi = hi.cwiseMax(p);
  }
  EXPECT_EQ(lo, Eigen::Vector3f(-1, -0.75, 0));
  EXPECT_EQ(hi, Eigen::Vector3f(1, 0.75, 0.5));
}

TEST(Report, SaysWhatItCannotDrawAndRefusesBadInput) {
  testing::TempDir dir;
  WriteResult(dir.path(), false, false);
  const ReportSummary summary = WriteReport(dir.path(), TopViewDataset());
  EXPECT_EQ(summary.figures.size(), 3u);  // renderings, height map, losses
  const std::string page = Slurp(summary.page);
  EXPECT_NE(page.find("view 001: no views/001.npz"), std::string::npos);
  EXPECT_NE(page.find("no bse_parameters.json"), std::string::npos);
  EXPECT_EQ(page.find("Accuracy against"), std::string::npos);  // no metrics.json

  ReportOptions bad;
  bad.views = {2};
  try {
    WriteReport(dir.path(), TopViewDataset(), bad);
    FAIL() << "view 2 of a one-view dataset";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("'view'"), std::string::npos) << e.what();
  }
  fs::remove(dir / "mesh.ply");
  try {
    WriteReport(dir.path(), TopViewDataset());
    FAIL() << "no mesh";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("mesh.ply"), std::string::npos) << e.what();
  }
}

TEST(ViewMaps, ReadBackAsWritten) {
  testing::TempDir dir;
  ViewMaps maps = FlatMaps(3);
  maps.normal[0](2, 5) = 0.25f;
  maps.predicted[2](7, 1) = 0.75f;
  WriteViewMaps(maps, ResultFolder(dir.path()));
  const ViewMaps back = ReadViewMaps(dir / "views" / "003.npz", 3);
  EXPECT_EQ(back.index, 3);
  EXPECT_TRUE(std::isnan(back.z_depth(0, 0)));
  EXPECT_EQ(back.z_depth(1, 1), 9.0f);
  for (int k = 0; k < 3; ++k) EXPECT_EQ(back.normal[k], maps.normal[k]);
  ASSERT_EQ(back.predicted.size(), 4u);
  for (int q = 0; q < 4; ++q) {
    EXPECT_EQ(back.predicted[q], maps.predicted[q]);
    EXPECT_EQ(back.shadow[q], maps.shadow[q]);
    EXPECT_EQ(back.mask[q], maps.mask[q]);
  }
  EXPECT_THROW(ReadViewMaps(dir / "004.npz", 4), InputError);
}

// A UV sphere of radius 1 with about 2·n² triangles.
TriangleMesh Sphere(int n) {
  TriangleMesh m;
  for (int i = 0; i <= n; ++i)
    for (int j = 0; j < 2 * n; ++j) {
      const double theta = M_PI * i / n, phi = M_PI * j / n;
      m.vertices.emplace_back(std::sin(theta) * std::cos(phi), std::sin(theta) * std::sin(phi),
                              std::cos(theta));
    }
  auto at = [n](int i, int j) { return i * 2 * n + (j % (2 * n)); };
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < 2 * n; ++j) {
      m.triangles.emplace_back(at(i, j), at(i + 1, j), at(i + 1, j + 1));
      m.triangles.emplace_back(at(i, j), at(i + 1, j + 1), at(i, j + 1));
    }
  return m;
}

TEST(ClusterVertices, CoarsensWithinACellOfTheSurface) {
  const TriangleMesh sphere = Sphere(120);
  const double cell = 0.1;
  const TriangleMesh coarse = ClusterVertices(sphere, cell);
  EXPECT_LT(coarse.triangles.size(), sphere.triangles.size() / 5);
  EXPECT_GT(coarse.triangles.size(), 500u);
  for (const Eigen::Vector3d& v : coarse.vertices) {
    // A cluster's mean lies inside the sphere's cap within its cell: off the surface by
    // at most the chord sag of a cell's diagonal.
    EXPECT_LT(v.norm(), 1.0 + 1e-9);
    EXPECT_GT(v.norm(), 1.0 - cell * cell * 3 / 2);
  }
  for (const Eigen::Vector3i& t : coarse.triangles) {
    EXPECT_NE(t[0], t[1]);
    EXPECT_NE(t[1], t[2]);
    EXPECT_NE(t[0], t[2]);
  }
  // The shape holds: its area within 5 % of the sphere's.
  EXPECT_NEAR(SurfaceArea(coarse), SurfaceArea(sphere), 0.05 * SurfaceArea(sphere));
  const TriangleMesh shown = SimplifyForDisplay(sphere, 4000);
  EXPECT_LE(shown.triangles.size(), 4000u);
  EXPECT_GT(shown.triangles.size(), 1000u);  // the finest cell that fits, not a much coarser one
  EXPECT_EQ(SimplifyForDisplay(sphere, sphere.triangles.size()).triangles.size(),
            sphere.triangles.size());
  EXPECT_THROW(ClusterVertices(sphere, 0), std::invalid_argument);
}

}  // namespace
}  // namespace semfield
