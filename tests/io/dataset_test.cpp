#include "semfield/io/dataset.h"

#include <fstream>

#include <gtest/gtest.h>

#include "sample_dataset.h"
#include "semfield/core/error.h"
#include "semfield/io/dataset_report.h"
#include "semfield/io/image_file.h"
#include "semfield/io/npz.h"
#include "support/temp_dir.h"

namespace semfield {
namespace {

namespace fs = std::filesystem;
using testing::MakeSampleDataset;
using testing::SampleOptions;
using testing::TempDir;

// Runs ReadDataset and returns the error message ("" if it read fine).
std::string ReadError(const fs::path& root) {
  try {
    ReadDataset(root);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

#define EXPECT_ERROR_MENTIONS(root, ...)                             \
  do {                                                               \
    const std::string message = ReadError(root);                     \
    ASSERT_FALSE(message.empty()) << "the bad dataset was accepted"; \
    for (const char* part : {__VA_ARGS__})                           \
      EXPECT_NE(message.find(part), std::string::npos) << message;   \
  } while (0)

TEST(Dataset, RoundTripIsBitIdentical) {
  for (const Projection projection : {Projection::kOrthographic, Projection::kPinhole}) {
    TempDir dir;
    SampleOptions options;
    options.projection = projection;
    const Dataset written = MakeSampleDataset(options);
    WriteDataset(written, dir.path());
    const Dataset read = ReadDataset(dir.path());
    ASSERT_EQ(read.views.size(), written.views.size());
    EXPECT_EQ(read.manifest.projection, projection);
    EXPECT_EQ(read.manifest.um_per_unit, written.manifest.um_per_unit);
    EXPECT_EQ(read.manifest.specimen, SpecimenClass::kTPL);
    EXPECT_TRUE(read.manifest.se_images);
    for (size_t v = 0; v < read.views.size(); ++v) {
      const View& a = written.views[v];
      const View& b = read.views[v];
      EXPECT_EQ(b.index, a.index);
      EXPECT_EQ(b.camera.K(), a.camera.K());
      EXPECT_EQ(b.camera.Extrinsic(), a.camera.Extrinsic());
      EXPECT_EQ(0, std::memcmp(a.depth.data(), b.depth.data(), sizeof(float) * a.depth.size()));
      EXPECT_EQ(b.confidence, a.confidence);
      ASSERT_EQ(b.segments.size(), 4u);
      for (size_t q = 0; q < 4; ++q) EXPECT_EQ(b.segments[q], a.segments[q]);
      ASSERT_TRUE(b.se);
      EXPECT_EQ(*b.se, *a.se);
    }
  }
}

TEST(Dataset, ThreeSegmentsAndDepthOnlyViews) {
  TempDir dir;
  SampleOptions options;
  options.detector = DetectorType::k3Q;
  options.se = false;
  Dataset dataset = MakeSampleDataset(options);
  dataset.views[3].segments.clear();  // a virtual view: camera + depth only
  WriteDataset(dataset, dir.path());
  fs::remove(dir / "scene.yaml");  // the folders alone must say 3Q
  const Dataset read = ReadDataset(dir.path());
  EXPECT_EQ(read.manifest.detector, DetectorType::k3Q);
  EXPECT_EQ(read.manifest.segment_azimuths_deg, (std::vector<double>{90, 210, 330}));
  EXPECT_EQ(read.manifest.projection, Projection::kPinhole);  // NFH-SEM default, no manifest
  EXPECT_TRUE(read.views[2].HasBse());
  EXPECT_FALSE(read.views[3].HasBse());
  EXPECT_EQ(read.views[0].segments.size(), 3u);
}

// An SE-only acquisition: no Q folders, SE images; a view without one is depth-only.
TEST(Dataset, AnSeOnlyAcquisitionHasNoSegmentFolders) {
  TempDir dir;
  Dataset dataset = MakeSampleDataset();
  for (View& view : dataset.views) view.segments.clear();
  dataset.views[4].se.reset();
  WriteDataset(dataset, dir.path());
  EXPECT_FALSE(fs::exists(dir / "Q1"));
  const Dataset read = ReadDataset(dir.path());
  EXPECT_FALSE(read.HasBse());
  EXPECT_TRUE(read.views[0].HasImages());
  EXPECT_FALSE(read.views[4].HasImages());
  EXPECT_EQ(*read.views[1].se, *dataset.views[1].se);
  fs::remove_all(dir / "SE");
  EXPECT_ERROR_MENTIONS(dir.path(), "no image folders", "SE");
}

class BadDataset : public ::testing::Test {
 protected:
  void SetUp() override { WriteDataset(MakeSampleDataset(), dir.path()); }
  fs::path npz(int view) const { return dir / "camera" / (ViewFileStem(view) + ".npz"); }
  void Rewrite(int view, const std::function<void(NpzArchive&)>& edit) {
    NpzArchive archive = ReadNpz(npz(view));
    edit(archive);
    WriteNpz(npz(view), archive);
  }
  TempDir dir;
};

TEST_F(BadDataset, MissingFolders) {
  EXPECT_ERROR_MENTIONS(dir / "nope", "does not exist");
  fs::remove_all(dir / "Q3");
  EXPECT_ERROR_MENTIONS(dir.path(), "Q3", "missing segment folder");
  fs::remove_all(dir / "camera");
  EXPECT_ERROR_MENTIONS(dir.path(), "camera", "missing camera folder");
}

TEST_F(BadDataset, MissingSegmentImage) {
  fs::remove(dir / "Q2" / "003.png");
  EXPECT_ERROR_MENTIONS(dir.path(), "Q2/003.png", "missing");
}

TEST_F(BadDataset, NumberingGap) {
  fs::remove(npz(3));
  EXPECT_ERROR_MENTIONS(dir.path(), "camera/003.npz", "without gaps");
}

TEST_F(BadDataset, ImageWithoutCamera) {
  fs::copy_file(dir / "Q1" / "001.png", dir / "Q1" / "009.png");
  EXPECT_ERROR_MENTIONS(dir.path(), "Q1/009.png", "no camera file");
}

TEST_F(BadDataset, ImageSizeDiffersFromCamera) {
  WriteGreyImage(dir / "Q4" / "002.png", ByteImage::Constant(16, 20, 100));
  EXPECT_ERROR_MENTIONS(dir.path(), "Q4/002.png", "20x16", "24x16");
}

TEST_F(BadDataset, CorruptImage) {
  std::ofstream(dir / "Q1" / "004.png") << "this is not a png";
  EXPECT_ERROR_MENTIONS(dir.path(), "Q1/004.png", "is not a PNG file");
}

TEST_F(BadDataset, TruncatedNpz) {
  fs::resize_file(npz(2), fs::file_size(npz(2)) / 3);
  EXPECT_ERROR_MENTIONS(dir.path(), "camera/002.npz");
}

TEST_F(BadDataset, WrongShapeOfIntrinsics) {
  Rewrite(1,
          [](NpzArchive& a) { a["intrinsic_mat"] = FromMatrix(Eigen::MatrixXd::Identity(3, 4)); });
  EXPECT_ERROR_MENTIONS(dir.path(), "camera/001.npz", "intrinsic_mat", "(3, 4)", "(3, 3)");
}

TEST_F(BadDataset, WrongRankOfDepth) {
  Rewrite(2, [](NpzArchive& a) {
    NpyArray& d = a["depth_map"];
    d.shape = {1, d.shape[0], d.shape[1]};
  });
  EXPECT_ERROR_MENTIONS(dir.path(), "camera/002.npz", "depth_map", "2-D");
}

TEST_F(BadDataset, WrongDtype) {
  Rewrite(2, [](NpzArchive& a) {
    NpyArray& d = a["conf_map"];
    d.type = NpyType::kInt32;  // same byte count as float32
  });
  EXPECT_ERROR_MENTIONS(dir.path(), "camera/002.npz", "conf_map", "<i4");
}

TEST_F(BadDataset, MissingArray) {
  Rewrite(5, [](NpzArchive& a) { a.erase("conf_map"); });
  EXPECT_ERROR_MENTIONS(dir.path(), "camera/005.npz", "conf_map");
}

TEST_F(BadDataset, AllNanDepth) {
  Rewrite(4, [](NpzArchive& a) {
    a["depth_map"] = FromFloatImage(FloatImage::Constant(16, 24, std::nanf("")));
  });
  EXPECT_ERROR_MENTIONS(dir.path(), "camera/004.npz", "all NaN");
}

TEST_F(BadDataset, NonFiniteExtrinsics) {
  Rewrite(3, [](NpzArchive& a) {
    Eigen::MatrixXd Rt = ToMatrix(a["extrinsic_mat"], "", 3, 4);
    Rt(0, 3) = std::numeric_limits<double>::infinity();
    a["extrinsic_mat"] = FromMatrix(Rt);
  });
  EXPECT_ERROR_MENTIONS(dir.path(), "camera/003.npz", "non-finite");
}

TEST_F(BadDataset, ConfidenceOutOfRange) {
  Rewrite(1, [](NpzArchive& a) {
    FloatImage c = ToFloatImage(a["conf_map"], "");
    c(5, 5) = 3.0f;
    a["conf_map"] = FromFloatImage(c);
  });
  EXPECT_ERROR_MENTIONS(dir.path(), "camera/001.npz", "outside [0, 1]");
}

TEST_F(BadDataset, ManifestDisagreesWithFolders) {
  std::ofstream(dir / "scene.yaml") << "detector: 3Q\n";
  EXPECT_ERROR_MENTIONS(dir.path(), "Q4", "3Q");
}

TEST(DepthConversion, PinholeRayDistance) {
  Eigen::Matrix3d K;
  K << 100, 0, 2, 0, 100, 1, 0, 0, 1;
  const Camera camera(Projection::kPinhole, K, Eigen::Matrix3d::Identity(), Eigen::Vector3d::Zero(),
                      4, 2);
  FloatImage z = FloatImage::Constant(2, 4, 10.0f);
  z(1, 1) = std::nanf("");
  const FloatImage d = RayDistanceDepth(camera, z);
  // Pixel (0, 0) centre (0.5, 0.5): K⁻¹[u v 1] = (−0.015, −0.005, 1).
  EXPECT_NEAR(d(0, 0), 10 * std::sqrt(1 + 0.015 * 0.015 + 0.005 * 0.005), 1e-5);
  EXPECT_TRUE(std::isnan(d(1, 1)));
  const Camera ortho(Projection::kOrthographic, OrthographicIntrinsics(0.1, 4, 2),
                     Eigen::Matrix3d::Identity(), Eigen::Vector3d::Zero(), 4, 2);
  EXPECT_EQ(RayDistanceDepth(ortho, z)(0, 3), 10.0f);
}

// `info` tells of depth that cannot be a surface in the box (it used to pass silently and
// train to a loss of 1e27): per view, with the count.
TEST(DatasetReport, DepthOutsideTheSceneBoxIsReportedPerView) {
  Dataset dataset = testing::MakeSampleDataset();
  const DatasetReport clean = InspectDataset(dataset);
  dataset.views[1].depth(2, 3) = -1e30f;
  dataset.views[1].depth(5, 7) = 1e30f;
  const DatasetReport report = InspectDataset(dataset);
  EXPECT_EQ(report.views[1].depth_outside_box, clean.views[1].depth_outside_box + 2);
  EXPECT_EQ(report.views[0].depth_outside_box, clean.views[0].depth_outside_box);
  bool warned = false;
  for (const std::string& w : report.warnings)
    warned |= w.find("view 002: " + std::to_string(report.views[1].depth_outside_box) +
                     " coarse depth pixels") != std::string::npos;
  EXPECT_TRUE(warned);

  // A box from the manifest away from every depth point: info says reconstruct will refuse.
  const SceneBox box = *report.scene_box;
  const Eigen::Vector3d shift(10 * (box.hi - box.lo).maxCoeff(), 0, 0);
  dataset.manifest.scene_box = SceneBox{box.lo + shift, box.hi + shift};
  bool refused = false;
  for (const std::string& w : InspectDataset(dataset).warnings)
    refused |= w.find("reconstruct will refuse it") != std::string::npos;
  EXPECT_TRUE(refused);
}

TEST(Dataset, SceneBoxContainsTheSpecimen) {
  const Dataset dataset = MakeSampleDataset();
  const SceneBox box = DatasetSceneBox(dataset);
  EXPECT_TRUE(box.Contains({0, 0, 1}));  // the hemisphere's top
  EXPECT_TRUE(box.Contains({0, 0, 0}));
  EXPECT_LT(box.hi.z(), 2.0);
}

}  // namespace
}  // namespace semfield
