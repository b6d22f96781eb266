#include "semfield/acquisition/import.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>

#include <fmt/format.h>
#include <gtest/gtest.h>
#include <Eigen/Geometry>
#include <nlohmann/json.hpp>

#include "sample_dataset.h"
#include "semfield/acquisition/image_files.h"
#include "semfield/acquisition/tiff_file.h"
#include "semfield/acquisition/vendor_tiffs.h"
#include "semfield/core/error.h"
#include "semfield/core/text.h"
#include "semfield/io/dataset.h"
#include "semfield/io/image_file.h"
#include "support/temp_dir.h"

namespace semfield {
namespace {

namespace fs = std::filesystem;

// A small analytic acquisition on a single-axis stage (tilts −10°…10° about x), in µm.
Dataset Acquisition(Projection projection, DetectorType detector) {
  testing::SampleOptions o;
  o.projection = projection;
  o.detector = detector;
  Dataset dataset = testing::MakeSampleDataset(o);
  dataset.manifest.um_per_unit = 1;
  return dataset;
}

std::string ErrorOf(const std::function<void()>& run) {
  try {
    run();
  } catch (const InputError& e) {
    return e.what();
  }
  return "(no error)";
}

bool Has(const std::string& text, const std::string& part) {
  return text.find(part) != std::string::npos;
}

// The 8-bit map of import for 16-bit files of 8-bit × 257: the BSE images' range stretched.
std::uint8_t Mapped(int v8, int lo8, int hi8) {
  return static_cast<std::uint8_t>(std::lround(255.0 * (v8 - lo8) / (hi8 - lo8)));
}

void ExpectSameCameras(const Dataset& truth, const Dataset& imported) {
  ASSERT_EQ(imported.views.size(), truth.views.size());
  for (std::size_t v = 0; v < truth.views.size(); ++v) {
    const Camera& a = truth.views[v].camera;
    const Camera& b = imported.views[v].camera;
    SCOPED_TRACE("view " + std::to_string(v + 1));
    EXPECT_LT((a.R() - b.R()).cwiseAbs().maxCoeff(), 1e-9);
    EXPECT_LT(((a.K() - b.K()).array() / a.K().array().abs().max(1.0)).abs().maxCoeff(), 1e-9);
    // Both are eucentric about the world origin; an orthographic camera's ray origins may lie
    // on another plane along the beam.
    EXPECT_LT(std::abs(a.t().x() - b.t().x()) + std::abs(a.t().y() - b.t().y()), 1e-9);
    if (a.projection() == Projection::kPinhole) EXPECT_NEAR(a.t().z(), b.t().z(), 1e-9);
    EXPECT_EQ(b.width(), a.width());
    EXPECT_EQ(b.height(), a.height());
  }
}

// simulate → vendor TIFFs (16-bit, a data bar) → import: the cameras equal the simulator's and
// the images are the simulator's under import's one linear 8-bit map, for each vendor, both
// projections and both detector layouts.
TEST(Import, VendorTiffsRoundTrip) {
  for (const Vendor vendor :
       {Vendor::kZeiss, Vendor::kThermoFisher, Vendor::kTescan, Vendor::kHitachi, Vendor::kJeol}) {
    for (const Projection projection : {Projection::kOrthographic, Projection::kPinhole}) {
      for (const DetectorType detector : {DetectorType::k4Q, DetectorType::k3Q}) {
        SCOPED_TRACE(std::string(ToString(vendor)) + " " + std::string(ToString(projection)) + " " +
                     std::string(ToString(detector)));
        testing::TempDir dir;
        const Dataset truth = Acquisition(projection, detector);
        VendorTiffOptions tiff;
        tiff.vendor = vendor;
        tiff.pixel_size_um = 4.0 / truth.Width();  // MakeSampleDataset's pixel
        WriteVendorTiffs(truth, tiff, dir / "tiff");
        ImportOptions options;
        options.projection = projection;
        const ImportSummary summary = ImportAcquisition(dir / "tiff", options, dir / "dataset");
        EXPECT_EQ(summary.detector, detector);
        EXPECT_TRUE(summary.se_images);
        const Dataset imported = ReadDataset(dir / "dataset");
        EXPECT_FALSE(imported.HasCoarseDepth());
        ExpectSameCameras(truth, imported);
        // BSE: [0, max] → [0, 255], the dark level kept; the manifest says by how much, for a
        // truth's Φ̄ and ψ̄ (the 16-bit files hold the 8-bit values × 257).
        int lo = 0, hi = 0;
        for (const View& view : truth.views)
          for (const ByteImage& s : view.segments) hi = std::max<int>(hi, s.maxCoeff());
        ASSERT_TRUE(imported.manifest.bse_intensity_scale);
        EXPECT_NEAR(*imported.manifest.bse_intensity_scale, 255.0 / hi, 1e-12);
        for (std::size_t v = 0; v < truth.views.size(); ++v)
          for (std::size_t q = 0; q < truth.views[v].segments.size(); ++q) {
            const ByteImage& a = truth.views[v].segments[q];
            const ByteImage& b = imported.views[v].segments[q];
            ASSERT_EQ(b.rows(), a.rows());
            for (Eigen::Index i = 0; i < a.size(); ++i)
              ASSERT_EQ(b.data()[i], Mapped(a.data()[i], lo, hi))
                  << "view " << v + 1 << " Q" << q + 1;
          }
        EXPECT_TRUE(fs::exists(dir / "dataset" / "import_report.json"));
      }
    }
  }
}

// A COLMAP text model of the files (in COLMAP's own frame: here the cameras moved by a
// similarity) replaces the nominal cameras, view by view, by file name.
TEST(Import, ColmapCamerasReplaceTheNominalOnes) {
  testing::TempDir dir;
  const Dataset truth = Acquisition(Projection::kOrthographic, DetectorType::k4Q);
  VendorTiffOptions tiff;
  tiff.vendor = Vendor::kThermoFisher;
  tiff.pixel_size_um = 4.0 / truth.Width();
  WriteVendorTiffs(truth, tiff, dir / "tiff");
  // COLMAP's frame: world rotated by 30° about z, scaled by 3, shifted.
  const Eigen::Matrix3d W = Eigen::AngleAxisd(0.5236, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  const double scale = 3;
  const Eigen::Vector3d shift(1, -2, 0.5);
  std::vector<Camera> expected;
  fs::create_directories(dir / "colmap");
  std::ofstream cameras(dir / "colmap" / "cameras.txt"), images(dir / "colmap" / "images.txt");
  cameras << "# Camera list with one line of data per camera:\n";
  images << "# Image list with two lines of data per image:\n";
  for (const View& view : truth.views) {
    // Points x_c = 3·W·x − shift of COLMAP's world, a pinhole of 5000 px focal length.
    Eigen::Matrix3d K;
    K << 5000, 0, 12.25, 0, 5001, 8.5, 0, 0, 1;
    const Eigen::Matrix3d R = view.camera.R() * W.transpose();
    const Eigen::Vector3d t = scale * view.camera.t() + R * shift;
    expected.emplace_back(Projection::kPinhole, K, R, t, truth.Width(), truth.Height());
    const Eigen::Quaterniond q(R);
    cameras << view.index << " PINHOLE " << truth.Width() << " " << truth.Height()
            << " 5000 5001 12.25 8.5\n";
    images.precision(17);
    images << view.index << " " << q.w() << " " << q.x() << " " << q.y() << " " << q.z() << " "
           << t.x() << " " << t.y() << " " << t.z() << " " << view.index << " "
           << ViewFileStem(view.index) << "_Q1.png\n\n";
  }
  cameras.close();
  images.close();
  ImportOptions options;
  options.colmap_model = dir / "colmap";
  ImportAcquisition(dir / "tiff", options, dir / "dataset");
  const Dataset imported = ReadDataset(dir / "dataset");
  EXPECT_EQ(imported.manifest.projection, Projection::kPinhole);
  EXPECT_FALSE(imported.manifest.um_per_unit);
  for (std::size_t v = 0; v < expected.size(); ++v) {
    EXPECT_LT((imported.views[v].camera.R() - expected[v].R()).cwiseAbs().maxCoeff(), 1e-12);
    EXPECT_LT((imported.views[v].camera.t() - expected[v].t()).cwiseAbs().maxCoeff(), 1e-9);
    EXPECT_EQ(imported.views[v].camera.K(), expected[v].K());
  }
  // A model that lacks a view is refused, naming it.
  std::ofstream(dir / "colmap" / "images.txt") << "1 1 0 0 0 0 0 1 1 001_SE.png\n\n";
  const std::string error =
      ErrorOf([&] { ImportAcquisition(dir / "tiff", options, dir / "dataset"); });
  EXPECT_TRUE(Has(error, "images.txt: registers none of the files of tilt")) << error;
}

// An Agisoft Metashape camera export (a chunk transform with rotation, translation and scale;
// camera-to-chunk transforms; a sensor whose principal point is an offset from the centre)
// gives each view its camera, by label.
TEST(Import, MetashapeCamerasReplaceTheNominalOnes) {
  testing::TempDir dir;
  const Dataset truth = Acquisition(Projection::kPinhole, DetectorType::k4Q);
  VendorTiffOptions tiff;
  tiff.pixel_size_um = 4.0 / truth.Width();
  WriteVendorTiffs(truth, tiff, dir / "tiff");
  const Eigen::Matrix3d Rc =
      Eigen::AngleAxisd(0.3, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  const Eigen::Vector3d tc(5, -1, 2);
  const double sc = 2.5;
  const double f = 20.0 / tiff.pixel_size_um, cx = 0.75, cy = -0.5;
  std::ostringstream xml;
  xml.precision(17);
  xml << "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<document version=\"1.5.0\">\n <chunk>\n"
      << "  <sensors><sensor id=\"0\" label=\"sem\" type=\"frame\"><resolution width=\""
      << truth.Width() << "\" height=\"" << truth.Height() << "\"/><calibration type=\"frame\" "
      << "class=\"adjusted\"><resolution width=\"" << truth.Width() << "\" height=\""
      << truth.Height() << "\"/><f>" << f << "</f><cx>" << cx << "</cx><cy>" << cy
      << "</cy></calibration></sensor></sensors>\n  <cameras>\n";
  for (const View& view : truth.views) {
    // R = R_camᵀR_cᵀ and t = −R·t_c − s·R_camᵀ·t_cam, solved for the camera's transform.
    const Eigen::Matrix3d R_cam = Rc.transpose() * view.camera.R().transpose();
    const Eigen::Vector3d t_cam = -R_cam * (view.camera.t() + view.camera.R() * tc) / sc;
    xml << "   <camera id=\"" << view.index << "\" sensor_id=\"0\" label=\""
        << ViewFileStem(view.index) << "_SE\"><transform>";
    for (int r = 0; r < 3; ++r)
      xml << R_cam(r, 0) << " " << R_cam(r, 1) << " " << R_cam(r, 2) << " " << t_cam[r] << " ";
    xml << "0 0 0 1</transform></camera>\n";
  }
  xml << "   <camera id=\"99\" sensor_id=\"0\" label=\"not_aligned\"/>\n  </cameras>\n"
      << "  <transform><rotation>";
  for (int r = 0; r < 3; ++r) xml << Rc(r, 0) << " " << Rc(r, 1) << " " << Rc(r, 2) << " ";
  xml << "</rotation><translation>" << tc.x() << " " << tc.y() << " " << tc.z()
      << "</translation><scale>" << sc << "</scale></transform>\n </chunk>\n</document>\n";
  std::ofstream(dir / "cameras.xml") << xml.str();
  // Its depth maps, in chunk units, at half the image's resolution (every other pixel).
  for (const View& view : truth.views) {
    FloatImage depth(truth.Height() / 2, truth.Width() / 2);
    for (int r = 0; r < depth.rows(); ++r)
      for (int c = 0; c < depth.cols(); ++c) {
        const float d = view.depth(2 * r, 2 * c);
        depth(r, c) = std::isfinite(d) ? static_cast<float>(d / sc) : 0.0f;
      }
    WriteFloatTiff(dir / "depth" / (ViewFileStem(view.index) + "_SE.tif"), depth);
  }
  ImportOptions options;
  options.metashape_cameras = dir / "cameras.xml";
  options.metashape_depth = dir / "depth";
  const ImportSummary summary = ImportAcquisition(dir / "tiff", options, dir / "dataset");
  EXPECT_TRUE(summary.coarse_depth);
  const Dataset imported = ReadDataset(dir / "dataset");
  for (std::size_t v = 0; v < truth.views.size(); ++v) {
    const FloatImage& a = truth.views[v].depth;
    const FloatImage& b = imported.views[v].depth;
    ASSERT_EQ(b.rows(), a.rows());
    int valid = 0;
    for (int r = 0; r < a.rows(); ++r)
      for (int c = 0; c < a.cols(); ++c) {
        const float d = a(r / 2 * 2, c / 2 * 2);
        ASSERT_EQ(std::isfinite(b(r, c)), std::isfinite(d)) << r << "," << c;
        if (!std::isfinite(d)) continue;
        ASSERT_NEAR(b(r, c), d, 1e-5 * std::abs(d));
        EXPECT_EQ(imported.views[v].confidence(r, c), 1.0f);
        ++valid;
      }
    EXPECT_GT(valid, a.size() / 4);
  }
  for (std::size_t v = 0; v < truth.views.size(); ++v) {
    const Camera& a = truth.views[v].camera;
    const Camera& b = imported.views[v].camera;
    EXPECT_LT((a.R() - b.R()).cwiseAbs().maxCoeff(), 1e-12);
    EXPECT_LT((a.t() - b.t()).cwiseAbs().maxCoeff(), 1e-9);
    EXPECT_NEAR(b.K()(0, 0), f, 1e-9);
    EXPECT_NEAR(b.K()(0, 2), 0.5 * truth.Width() + cx, 1e-12);
    EXPECT_NEAR(b.K()(1, 2), 0.5 * truth.Height() + cy, 1e-12);
  }
  // A depth map of another size is refused by name.
  WriteFloatTiff(dir / "depth" / "003_SE.tif", FloatImage::Ones(5, 7));
  const std::string size_error =
      ErrorOf([&] { ImportAcquisition(dir / "tiff", options, dir / "other"); });
  EXPECT_TRUE(Has(size_error, "003_SE.tif: depth map is 7x5")) << size_error;
  options.metashape_depth.reset();
  std::ofstream(dir / "broken.xml") << "<document><chunk><sensors>";
  options.metashape_cameras = dir / "broken.xml";
  const std::string error =
      ErrorOf([&] { ImportAcquisition(dir / "tiff", options, dir / "dataset"); });
  EXPECT_TRUE(Has(error, "broken.xml: not readable XML")) << error;
}

class ImportProblems : public ::testing::Test {
 protected:
  void SetUp() override {
    truth_ = Acquisition(Projection::kOrthographic, DetectorType::k4Q);
    VendorTiffOptions tiff;
    tiff.vendor = Vendor::kZeiss;
    tiff.pixel_size_um = truth_.views[0].camera.PixelSizeX();
    WriteVendorTiffs(truth_, tiff, dir_ / "tiff");
  }
  // Rewrites one file through `edit`.
  void Edit(const std::string& name, const std::function<void(TiffImage&)>& edit) {
    TiffImage image = ReadTiff(dir_ / "tiff" / name);
    edit(image);
    WriteTiff(dir_ / "tiff" / name, image);
  }
  std::string& Text(TiffImage& image) { return image.texts.at(kZeissTag); }
  ImportSummary Import(const ImportOptions& options = {}) {
    return ImportAcquisition(dir_ / "tiff", options, dir_ / "dataset");
  }

  testing::TempDir dir_;
  Dataset truth_;
};

// A file without a stage tilt names the file and the field, with the views.csv line that
// would supply it; that line then does.
TEST_F(ImportProblems, AMissingTiltIsNamedAndViewsCsvSuppliesIt) {
  double tilt = 0;
  Edit("002_Q1.tif", [&](TiffImage& image) {
    std::string& text = Text(image);
    const auto at = text.find("AP_STAGE_AT_T");
    const auto value = text.find(" = ", at) + 3;
    tilt = std::stod(text.substr(value));
    text.erase(at, text.find("\r\n", text.find("\r\n", at) + 2) + 2 - at);
  });
  const std::string error = ErrorOf([&] { Import(); });
  EXPECT_TRUE(Has(error, "002_Q1.tif: no stage tilt in the metadata")) << error;
  EXPECT_TRUE(Has(error, "'file,tilt_deg' and the line '002_Q1.tif,10'")) << error;
  std::ofstream(dir_ / "tiff" / "views.csv") << "file,tilt_deg\n002_Q1.tif," << tilt << "\n";
  const ImportSummary summary = Import();
  EXPECT_EQ(summary.views, 5);
  ExpectSameCameras(truth_, ReadDataset(dir_ / "dataset"));
}

// One stage position imaged twice (the same tilt, ten minutes later) is two views, told apart
// by the acquisition times.
TEST_F(ImportProblems, ARepeatedPositionIsSplitByAcquisitionTime) {
  for (const char* channel : {"SE", "Q1", "Q2", "Q3", "Q4"}) {
    const std::string name = std::string("003_") + channel + ".tif";
    TiffImage image = ReadTiff(dir_ / "tiff" / name);
    std::string& text = Text(image);
    const auto at = text.find("Time :") + 6;
    text.replace(at, text.find("\r\n", at) - at,
                 std::string("2026-12-17 11:00:") + (channel[0] == 'S' ? "20" : "00"));
    WriteTiff(dir_ / "tiff" / (std::string("003b_") + channel + ".tif"), image);
  }
  const ImportSummary summary = Import();
  EXPECT_EQ(summary.views, 6);
  for (const ImportedFile& f : summary.files) {
    const std::string name = f.path.filename().string();
    if (name.rfind("003_", 0) == 0) EXPECT_EQ(f.view, 3) << name;
    if (name.rfind("003b_", 0) == 0) EXPECT_EQ(f.view, 4) << name;
    if (name.rfind("005_", 0) == 0) EXPECT_EQ(f.view, 6) << name;
  }
  const Dataset imported = ReadDataset(dir_ / "dataset");
  EXPECT_TRUE(imported.views[3].camera.R().isApprox(truth_.views[2].camera.R(), 1e-12));
  EXPECT_EQ(imported.views[3].segments[0], imported.views[2].segments[0]);
}

// JEOL's text records no tilt: --tilt gives the series in file-name order instead of
// views.csv; a series of the wrong length names the setting.
TEST(Import, TiltSeriesFromTheCommandLine) {
  testing::TempDir dir;
  const Dataset truth = Acquisition(Projection::kOrthographic, DetectorType::k4Q);
  VendorTiffOptions tiff;
  tiff.vendor = Vendor::kJeol;
  tiff.pixel_size_um = 4.0 / truth.Width();
  WriteVendorTiffs(truth, tiff, dir / "tiff");
  const ImportSummary with_table = ImportAcquisition(dir / "tiff", {}, dir / "reference");
  fs::remove(dir / "tiff" / "views.csv");
  ImportOptions options;
  for (int v = 1; v <= with_table.views; ++v)
    for (const ImportedFile& f : with_table.files)
      if (f.view == v && f.channel.segment == 1) options.tilts_deg.push_back(*f.metadata.tilt_deg);
  ASSERT_EQ(static_cast<int>(options.tilts_deg.size()), with_table.views);
  ImportAcquisition(dir / "tiff", options, dir / "dataset");
  ExpectSameCameras(truth, ReadDataset(dir / "dataset"));
  options.tilts_deg.pop_back();
  const std::string error =
      ErrorOf([&] { ImportAcquisition(dir / "tiff", options, dir / "other"); });
  EXPECT_TRUE(Has(error, "setting 'tilt'")) << error;
  EXPECT_TRUE(Has(error, "gives 4 tilts, but")) << error;
}

// A file another program re-saved transposed is turned back, and said so.
TEST_F(ImportProblems, ATransposedFileIsTurnedBack) {
  Edit("003_Q2.tif", [](TiffImage& image) {
    TiffImage t = image;
    std::swap(t.width, t.height);
    for (int r = 0; r < t.height; ++r)
      for (int c = 0; c < t.width; ++c) t.pixels[r * t.width + c] = image.at(c, r);
    image = t;
  });
  const ImportSummary summary = Import();
  bool said = false;
  for (const ImportedFile& f : summary.files)
    said |= f.transposed && f.path.filename() == "003_Q2.tif";
  EXPECT_TRUE(said);
  const Dataset imported = ReadDataset(dir_ / "dataset");
  const Dataset reference = [&] {
    testing::TempDir other;
    VendorTiffOptions tiff;
    tiff.pixel_size_um = truth_.views[0].camera.PixelSizeX();
    WriteVendorTiffs(truth_, tiff, other / "tiff");
    ImportAcquisition(other / "tiff", {}, other / "dataset");
    return ReadDataset(other / "dataset");
  }();
  EXPECT_EQ(imported.views[2].segments[1], reference.views[2].segments[1]);
}

// --crop-bottom crops a data bar the metadata does not describe.
TEST_F(ImportProblems, CropBottomOverridesTheMetadata) {
  ImportOptions options;
  options.crop_bottom = 10;
  const ImportSummary summary = Import(options);
  EXPECT_EQ(summary.height, truth_.Height() + truth_.Height() / 12 - 10);
}

TEST_F(ImportProblems, InconsistentAcquisitionsAreRefusedNamingTheFiles) {
  auto expect = [&](const std::string& mention) {
    const std::string error = ErrorOf([&] { Import(); });
    EXPECT_TRUE(Has(error, mention)) << error;
  };
  // Another magnification.
  Edit("004_SE.tif", [&](TiffImage& image) {
    std::string& text = Text(image);
    text.replace(text.find("Image Pixel Size = ") + 19, 1, "9");
  });
  expect("004_SE.tif: pixel size");
  fs::remove(dir_ / "tiff" / "004_SE.tif");
  // Tilt correction on.
  Edit("001_SE.tif", [&](TiffImage& image) {
    std::string& text = Text(image);
    text.replace(text.find("Tilt Corrn. = Off"), 17, "Tilt Corrn. = On");
  });
  expect("001_SE.tif: was taken with tilt correction on");
  fs::remove(dir_ / "tiff" / "001_SE.tif");
  // Two Q1 images of one view.
  fs::copy_file(dir_ / "tiff" / "002_Q1.tif", dir_ / "tiff" / "002_Q1_again.tif");
  expect("Q1 of tilt");
  fs::remove(dir_ / "tiff" / "002_Q1_again.tif");
  // A view without one of its segments.
  fs::remove(dir_ / "tiff" / "005_Q3.tif");
  expect("has no Q3 image");
}

// A byte that is not UTF-8 in a vendor's field (Latin-1, as its software writes) is decoded:
// the import report is valid UTF-8 JSON (it was an internal error, after the earlier dataset
// in the folder had been removed).
TEST_F(ImportProblems, LatinOneMetadataKeepsTheReportValid) {
  Import();
  const std::string earlier = testing::Slurp(dir_ / "dataset" / "import_report.json");
  Edit("002_Q1.tif", [&](TiffImage& image) {
    std::string& text = Text(image);
    text.insert(text.find("\r\n", text.find("Signal A = ")), " D\xe9tecteur");
  });
  Import();
  const std::string report = testing::Slurp(dir_ / "dataset" / "import_report.json");
  ASSERT_TRUE(IsUtf8(report));
  const nlohmann::json j = nlohmann::json::parse(report);
  bool found = false;
  for (const nlohmann::json& f : j["files"])
    if (f["file"] == "002_Q1.tif") found = f["detector"] == "4QBSD D\xc3\xa9tecteur";
  EXPECT_TRUE(found) << report.substr(0, 2000);
  EXPECT_NE(report, earlier);
}

// views.csv's view column holds view numbers; the views it gives stay whole (a channel twice
// in one is refused, not split by acquisition time or silently chosen).
TEST_F(ImportProblems, ViewsCsvViewNumbersAreCheckedAndKept) {
  for (const char* bad : {"x", "-3", "1.5"}) {
    std::ofstream(dir_ / "tiff" / "views.csv") << "file,view\n001_Q1.tif," << bad << "\n";
    const std::string error = ErrorOf([&] { Import(); });
    EXPECT_TRUE(Has(error, "views.csv: line 2: view '" + std::string(bad) + "' is not")) << error;
  }
  std::ofstream table(dir_ / "tiff" / "views.csv");
  // (With a byte-order mark, as Excel writes it.)
  table << "\xEF\xBB\xBF"
           "file,view,tilt_deg,rotation_deg\n";
  for (const auto& entry : fs::directory_iterator(dir_ / "tiff"))
    if (entry.path().extension() == ".tif") table << entry.path().filename().string() << ",1,0,0\n";
  table.close();
  const std::string error = ErrorOf([&] { Import(); });
  EXPECT_TRUE(Has(error, "of view 1 of views.csv again")) << error;
  EXPECT_TRUE(Has(error, "views.csv puts both in one view")) << error;
}

// A stage that reports −0° is at 0°: the files of one view stay one view.
TEST_F(ImportProblems, MinusZeroIsZero) {
  Edit("002_Q2.tif", [&](TiffImage& image) {
    std::string& text = Text(image);
    const auto at = text.find("Stage at R = ") + 13;
    ASSERT_EQ(text[at], '0');
    text.insert(at, "-");
  });
  EXPECT_EQ(Import().views, 5);
  // The simulator writes none.
  for (const auto& entry : fs::directory_iterator(dir_ / "tiff"))
    if (entry.path().filename() != "002_Q2.tif" && entry.path().extension() == ".tif") {
      TiffImage image = ReadTiff(entry.path());
      EXPECT_FALSE(Has(Text(image), "= -0 ")) << entry.path();
    }
}

// Values no microscope writes are refused naming the file and where they came from.
TEST_F(ImportProblems, ImplausibleMetadataIsRefusedByName) {
  auto set = [&](const std::string& label, const std::string& value) {
    Edit("003_SE.tif", [&](TiffImage& image) {
      std::string& text = Text(image);
      const auto at = text.find(label) + label.size();
      text.replace(at, text.find(' ', at) - at, value);
    });
  };
  const std::string tilt = [&] {
    std::string t;
    Edit("003_SE.tif", [&](TiffImage& image) {
      const std::string& text = Text(image);
      const auto at = text.find("Stage at T = ") + 13;
      t = text.substr(at, text.find(' ', at) - at);
    });
    return t;
  }();
  set("Stage at T = ", "1e308");
  std::string error = ErrorOf([&] { Import(); });
  EXPECT_TRUE(Has(error, "003_SE.tif: stage tilt 1e+308 (in the metadata) is not within ±90°"))
      << error;
  set("Stage at T = ", "370");
  EXPECT_TRUE(Has(ErrorOf([&] { Import(); }), "stage tilt 370 (in the metadata)"));
  set("Stage at T = ", tilt);
  std::ofstream(dir_ / "tiff" / "views.csv") << "file,working_distance_mm\n003_SE.tif,-1\n";
  ImportOptions pinhole;
  pinhole.projection = Projection::kPinhole;
  error = ErrorOf([&] { Import(pinhole); });
  EXPECT_TRUE(Has(error, "003_SE.tif: working distance -1 (views.csv's working_distance_mm)"))
      << error;
  // An orthographic camera does not use it: dropped, and said.
  const ImportSummary orthographic = Import();
  EXPECT_TRUE(std::any_of(orthographic.assumptions.begin(), orthographic.assumptions.end(),
                          [](const std::string& a) { return Has(a, "working distance -1 mm"); }));
  fs::remove(dir_ / "tiff" / "views.csv");
  ImportOptions options;
  options.tilts_deg = {0, 1e308};
  EXPECT_TRUE(Has(ErrorOf([&] { Import(options); }), "setting 'tilt'"));
  // A stored size taller than the file: the data bar cannot be found.
  Edit("003_SE.tif", [&](TiffImage& image) {
    std::string& text = Text(image);
    const auto at = text.find("Store resolution = ");
    text.replace(at, text.find("\r\n", at) - at,
                 fmt::format("Store resolution = {} * {}", image.width, image.height + 5));
  });
  error = ErrorOf([&] { Import(); });
  EXPECT_TRUE(Has(error, "003_SE.tif: the metadata's image is")) << error;
  fs::remove(dir_ / "tiff" / "003_SE.tif");
  // Two segments On.
  Edit("003_Q1.tif", [&](TiffImage& image) {
    std::string& text = Text(image);
    text.replace(text.find("Q2 = Off"), 8, "Q2 = On");
  });
  error = ErrorOf([&] { Import(); });
  EXPECT_TRUE(Has(error, "003_Q1.tif: DP_4QBSD_Q1, DP_4QBSD_Q2 are all On")) << error;
  EXPECT_TRUE(Has(error, "'file,channel'")) << error;
}

// A folder named views.csv, a negative crop: said, not ignored.
TEST_F(ImportProblems, MistakesInTheSettingsAreSaid) {
  fs::create_directories(dir_ / "tiff" / "views.csv");
  EXPECT_TRUE(Has(ErrorOf([&] { Import(); }), "views.csv: is a folder"));
  fs::remove(dir_ / "tiff" / "views.csv");
  ImportOptions options;
  options.crop_bottom = -3;
  EXPECT_TRUE(Has(ErrorOf([&] { Import(options); }), "setting 'crop_bottom'"));
  EXPECT_TRUE(Has(ErrorOf([&] { ImportAcquisition(dir_ / "tiff", {}, dir_ / "tiff"); }),
                  "is the folder of files it reads"));
}

// PNG, JPEG and BMP exports carry no metadata: views.csv gives the tilts and the pixel size,
// the file names the channels; the cameras are the simulator's, the images its own (JPEG: up
// to its compression).
TEST(Import, ExportsWithoutMetadataTakeViewsCsv) {
  const Dataset truth = Acquisition(Projection::kOrthographic, DetectorType::k4Q);
  for (const ImageFormat format : {ImageFormat::kPng, ImageFormat::kJpeg, ImageFormat::kBmp}) {
    SCOPED_TRACE(std::string(ToString(format)));
    testing::TempDir dir;
    VendorTiffOptions exported;
    exported.pixel_size_um = truth.views[0].camera.PixelSizeX();
    exported.export_format = format;
    WriteVendorTiffs(truth, exported, dir / "files");
    const ImportSummary summary = ImportAcquisition(dir / "files", {}, dir / "dataset");
    EXPECT_EQ(summary.views, static_cast<int>(truth.views.size()));
    const Dataset imported = ReadDataset(dir / "dataset");
    ExpectSameCameras(truth, imported);
    double worst = 0;
    for (std::size_t v = 0; v < truth.views.size(); ++v)
      for (std::size_t q = 0; q < truth.views[v].segments.size(); ++q)
        worst = std::max(worst, (truth.views[v].segments[q].cast<double>() -
                                 imported.views[v].segments[q].cast<double>())
                                    .cwiseAbs()
                                    .mean());
    EXPECT_LE(worst, format == ImageFormat::kJpeg ? 3.0 : 0.0);
    // Without the table there is nothing to say the pixel size.
    fs::remove(dir / "files" / "views.csv");
    const std::string error = ErrorOf([&] { ImportAcquisition(dir / "files", {}, dir / "other"); });
    EXPECT_TRUE(Has(error, "no pixel size in the metadata; add it to views.csv")) << error;
  }
}

// A tilt series of SE images alone (ZEISS TIFFs without segments): imported as an SE-only
// dataset, its working distance kept; a detector asked for is refused by name.
TEST(Import, AnSeOnlyTiltSeriesIsADatasetWithoutSegments) {
  testing::TempDir dir;
  Dataset truth = Acquisition(Projection::kOrthographic, DetectorType::k4Q);
  for (View& view : truth.views) view.segments.clear();
  truth.manifest.working_distance_mm = 6.5;
  VendorTiffOptions tiff;
  tiff.pixel_size_um = truth.views[0].camera.PixelSizeX();
  WriteVendorTiffs(truth, tiff, dir / "tiff");
  const ImportSummary summary = ImportAcquisition(dir / "tiff", {}, dir / "dataset");
  EXPECT_FALSE(summary.bse_images);
  EXPECT_TRUE(Has(summary.BriefReport(), "SE only")) << summary.BriefReport();
  for (const std::string& assumption : summary.assumptions)
    EXPECT_FALSE(Has(assumption, "azimuths")) << assumption;
  const Dataset imported = ReadDataset(dir / "dataset");
  EXPECT_FALSE(imported.HasBse());
  EXPECT_EQ(imported.views.size(), truth.views.size());
  EXPECT_TRUE(imported.views[2].se.has_value());
  EXPECT_EQ(imported.manifest.working_distance_mm, 6.5);
  ExpectSameCameras(truth, imported);
  ImportOptions options;
  options.detector = DetectorType::k4Q;
  const std::string error =
      ErrorOf([&] { ImportAcquisition(dir / "tiff", options, dir / "other"); });
  EXPECT_TRUE(Has(error, "setting 'detector'") && Has(error, "no file")) << error;
}

TiffImage UniformGrey(int width, int height, std::uint16_t value) {
  TiffImage image;
  image.width = width;
  image.height = height;
  image.pixels.assign(static_cast<std::size_t>(width) * height, value);
  return image;
}

// A file is read by what its first bytes say: a JPEG named .tif (a lossy re-save), a colour
// image, something else named .png are refused by name.
TEST(Import, AnImageIsWhatItsBytesSay) {
  testing::TempDir dir;
  const TiffImage grey = UniformGrey(6, 4, 90);
  WriteExportedImage(dir / "a.jpg", ImageFormat::kJpeg, grey);
  fs::copy_file(dir / "a.jpg", dir / "a_Q1.tif");
  EXPECT_TRUE(Has(ErrorOf([&] { ReadImageFile(dir / "a_Q1.tif"); }), "is a jpeg image named .tif"));
  EXPECT_EQ(ReadImageFile(dir / "a.jpg").pixels, grey.pixels);
  std::vector<std::uint8_t> rgb(6 * 4 * 3, 90);
  rgb[3 * 5] = 200;  // pixel (5, 0) red
  WriteRgbImage(dir / "c.png", 6, 4, rgb);
  EXPECT_TRUE(Has(ErrorOf([&] { ReadImageFile(dir / "c.png"); }), "pixel 5,0 is not grey"));
  std::ofstream(dir / "d.png") << "not an image";
  EXPECT_TRUE(Has(ErrorOf([&] { ReadImageFile(dir / "d.png"); }), "is not a TIFF, PNG, JPEG"));
  fs::create_directories(dir / "empty");
  std::ofstream(dir / "empty" / "notes.txt") << "x";
  EXPECT_TRUE(
      Has(ErrorOf([&] { ImportAcquisition(dir / "empty", {}, dir / "out"); }), "holds no images"));
}

// The size an export's header declares is checked before a decoder allocates it: a PNG or BMP
// beyond 65536 pixels a side, a JPEG beyond the memory, are refused by name.
TEST(Import, AnExportDeclaringAHugeImageIsRefusedBeforeDecoding) {
  testing::TempDir dir;
  const TiffImage grey = UniformGrey(6, 4, 90);
  auto patched = [&](ImageFormat format, const std::string& name, auto&& patch) {
    WriteExportedImage(dir / name, format, grey);
    std::string bytes = testing::Slurp(dir / name);
    patch(bytes);
    std::ofstream(dir / name, std::ios::binary) << bytes;
    return ErrorOf([&] { ReadImageFile(dir / name); });
  };
  const std::string png = patched(ImageFormat::kPng, "a.png", [](std::string& b) {
    b[16] = 0, b[17] = 0x10, b[18] = 0, b[19] = 0;  // IHDR width 1048576
  });
  EXPECT_TRUE(Has(png, "a.png") && Has(png, "declares 1048576x4 pixels")) << png;
  const std::string bmp = patched(ImageFormat::kBmp, "a.bmp", [](std::string& b) {
    b[18] = static_cast<char>(0xa0), b[19] = static_cast<char>(0x86), b[20] = 1;  // 100000
  });
  EXPECT_TRUE(Has(bmp, "a.bmp") && Has(bmp, "declares 100000x4 pixels")) << bmp;
  const std::string jpeg = patched(ImageFormat::kJpeg, "a.jpg", [](std::string& b) {
    const std::size_t sof = b.find("\xff\xc0");
    ASSERT_NE(sof, std::string::npos);
    for (int k = 5; k < 9; ++k) b[sof + k] = static_cast<char>(0xff);  // 65535 × 65535
  });
  EXPECT_TRUE(Has(jpeg, "a.jpg")) << jpeg;  // too large for the memory, or not decodable
}

}  // namespace
}  // namespace semfield
