#include "semfield/coarse/tilt_estimation.h"

#include <cmath>
#include <cstring>
#include <fstream>
#include <numeric>
#include <sstream>

#include <gtest/gtest.h>

#include "semfield/acquisition/import.h"
#include "semfield/acquisition/vendor_tiffs.h"
#include "semfield/core/error.h"
#include "semfield/io/dataset.h"
#include "support/temp_dir.h"
#include "textured_scene.h"

namespace semfield {
namespace {

// The views of one stage rotation (the scene's first series), their cameras replaced by
// untilted ones: what import knows of a series without tilts.
Dataset UnknownTilts(const testing::TexturedScene& scene, std::size_t views) {
  Dataset dataset = scene.dataset;
  dataset.views.erase(dataset.views.begin() + static_cast<std::ptrdiff_t>(views),
                      dataset.views.end());
  for (View& view : dataset.views)
    view.camera = StageCamera(Projection::kOrthographic, 0, 0, 1.0, view.camera.width(),
                              view.camera.height(), 0);
  return dataset;
}

std::vector<double> Centred(std::vector<double> tilts) {
  const double mean = std::accumulate(tilts.begin(), tilts.end(), 0.0) / tilts.size();
  for (double& t : tilts) t -= mean;
  return tilts;
}

// A textured hemisphere at tilts unequally spaced: the estimate's steps are the true ones,
// its zero their mean, its sign their order; the tracks' image x agree across views (the
// tilt axis is the image x axis).
TEST(TiltEstimation, RecoversTheStepsOfAnOrthographicSeries) {
  const std::vector<double> truth = {-14, -9, -5, -2, 0, 3, 7, 12};
  const testing::TexturedScene scene =
      testing::MakeTexturedScene(Projection::kOrthographic, 192, 144, truth, 40);
  const TiltEstimate estimate = EstimateTilts(UnknownTilts(scene, truth.size()), {});
  ASSERT_EQ(estimate.tilts_deg.size(), truth.size());
  const std::vector<double> expected = Centred(truth);
  for (std::size_t k = 0; k < truth.size(); ++k)
    EXPECT_NEAR(estimate.tilts_deg[k], expected[k], 0.25) << "view " << k + 1;
  EXPECT_TRUE(estimate.converged);
  EXPECT_GT(estimate.tracks, 200);
  EXPECT_LT(estimate.rms_px, 0.2);
  EXPECT_LT(estimate.axis_spread_px, 0.2);

  // The files in the reverse order: the estimate is the same series, reversed (ascending
  // again: the order is all it knows of the sign).
  Dataset reversed = UnknownTilts(scene, truth.size());
  std::reverse(reversed.views.begin(), reversed.views.end());
  const TiltEstimate backwards = EstimateTilts(reversed, {});
  for (std::size_t k = 0; k < truth.size(); ++k)
    EXPECT_NEAR(backwards.tilts_deg[k], -expected[truth.size() - 1 - k], 0.25) << "view " << k;
}

// Two views do not fix their angle; images without texture give no tracks, a plane no relief;
// each says so.
TEST(TiltEstimation, RefusesWhatCannotFixTheTilts) {
  const testing::TexturedScene scene =
      testing::MakeTexturedScene(Projection::kOrthographic, 96, 72, {-5, 0, 5}, 20);
  try {
    EstimateTilts(UnknownTilts(scene, 2), {});
    ADD_FAILURE() << "two views accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("three views or more"), std::string::npos) << e.what();
  }
  Dataset blank = UnknownTilts(scene, 3);
  for (View& view : blank.views)
    for (auto& segment : view.segments) segment.setConstant(128);
  try {
    EstimateTilts(blank, {});
    ADD_FAILURE() << "blank images accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("between views 1 and 2"), std::string::npos) << e.what();
  }
  // A textured plane: its views differ by foreshortening alone, which fixes no tilt here.
  const testing::TexturedScene plane =
      testing::MakeTexturedScene(Projection::kOrthographic, 192, 144, {-10, -5, 0, 5, 10}, 0);
  try {
    EstimateTilts(UnknownTilts(plane, 5), {});
    ADD_FAILURE() << "a plane accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("no relief"), std::string::npos) << e.what();
  }
  TiltEstimationOptions options;
  options.window = 2;
  EXPECT_THROW(EstimateTilts(UnknownTilts(scene, 3), options), InputError);
}

// views.csv without the tilts, but for the files of the views listed (1-based).
void DropTilts(const std::filesystem::path& table, const std::vector<int>& keep) {
  std::ifstream in(table);
  std::string line, out;
  std::getline(in, line);
  out = line + "\n";
  while (std::getline(in, line)) {
    std::istringstream cells(line);
    std::string file, tilt, rest;
    std::getline(cells, file, ',');
    std::getline(cells, tilt, ',');
    std::getline(cells, rest);
    const int view = std::stoi(file.substr(0, 3));
    const bool kept = std::find(keep.begin(), keep.end(), view) != keep.end();
    out += file + "," + (kept ? tilt : "") + "," + rest + "\n";
  }
  in.close();
  std::ofstream(table) << out;
}

// PNG exports whose views.csv gives no tilts: import estimates them, with mean zero; two
// files that do record theirs set the zero and the sign (here against the file order).
TEST(TiltEstimation, ImportEstimatesTheTiltsNoFileRecords) {
  const std::vector<double> truth = {-12, -8, -4, 0, 4, 8, 12};
  const testing::TexturedScene scene =
      testing::MakeTexturedScene(Projection::kOrthographic, 192, 144, truth, 40);
  Dataset series = scene.dataset;
  series.views.erase(series.views.begin() + static_cast<std::ptrdiff_t>(truth.size()),
                     series.views.end());
  series.manifest.um_per_unit = 1;
  testing::TempDir dir;
  VendorTiffOptions exported;
  exported.pixel_size_um = 1;
  exported.export_format = ImageFormat::kPng;
  WriteVendorTiffs(series, exported, dir / "files");
  DropTilts(dir / "files" / "views.csv", {});
  ImportOptions options;
  const std::string refused = [&] {
    try {
      ImportAcquisition(dir / "files", options, dir / "refused");
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("(no error)");
  }();
  EXPECT_NE(refused.find("tilt estimate"), std::string::npos) << refused;

  SetTilts("estimate", options);
  const ImportSummary summary = ImportAcquisition(dir / "files", options, dir / "dataset");
  ASSERT_TRUE(summary.tilts.has_value());
  EXPECT_EQ(summary.tilts->anchors, 0);
  const Dataset imported = ReadDataset(dir / "dataset");
  ASSERT_EQ(imported.views.size(), truth.size());
  for (std::size_t v = 0; v < truth.size(); ++v) {
    // The camera of the estimated tilt: its axis turned from the truth's by the tilt's error.
    const double angle =
        std::acos(std::clamp(imported.views[v].camera.ViewDirection().normalized().dot(
                                 series.views[v].camera.ViewDirection().normalized()),
                             -1.0, 1.0)) *
        180 / M_PI;
    EXPECT_LT(angle, 0.25) << "view " << v + 1;
  }
  bool said = false;
  for (const std::string& a : summary.assumptions) said |= a.find("tilt estimate") == 0;
  EXPECT_TRUE(said);

  // The files in reverse order of tilt, the first and last recording theirs.
  Dataset reversed = series;
  std::reverse(reversed.views.begin(), reversed.views.end());
  for (std::size_t v = 0; v < reversed.views.size(); ++v)
    reversed.views[v].index = static_cast<int>(v) + 1;
  WriteVendorTiffs(reversed, exported, dir / "reversed");
  DropTilts(dir / "reversed" / "views.csv", {1, 7});
  const ImportSummary anchored = ImportAcquisition(dir / "reversed", options, dir / "anchored");
  ASSERT_TRUE(anchored.tilts.has_value());
  EXPECT_EQ(anchored.tilts->anchors, 2);
  EXPECT_LT(anchored.tilts->anchor_rms_deg, 0.2);
  for (const ImportedFile& f : anchored.files)
    EXPECT_NEAR(f.tilt_deg, truth[truth.size() - f.view], 0.25) << f.path;

  // Recorded tilts the images contradict (the first and last views' at ±18°, not ±12°).
  std::string table;
  {
    std::ifstream in(dir / "reversed" / "views.csv");
    table.assign(std::istreambuf_iterator<char>(in), {});
  }
  for (const auto& [from, to] : {std::pair{",12,", ",18,"}, std::pair{",-12,", ",-18,"}})
    for (std::size_t at = table.find(from); at != std::string::npos; at = table.find(from))
      table.replace(at, std::strlen(from), to);
  std::ofstream(dir / "reversed" / "views.csv") << table;
  try {
    ImportAcquisition(dir / "reversed", options, dir / "contradicted");
    ADD_FAILURE() << "contradicting tilts accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("differ by"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace semfield
