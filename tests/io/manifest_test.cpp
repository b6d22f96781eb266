#include "semfield/io/manifest.h"

#include <fstream>

#include <gtest/gtest.h>

#include "semfield/core/error.h"
#include "support/temp_dir.h"

namespace semfield {
namespace {

TEST(Manifest, RoundTrip) {
  testing::TempDir dir;
  Manifest m;
  m.name = "terrace";
  m.projection = Projection::kOrthographic;
  m.pixel_size_um = 0.0625;
  m.um_per_unit = 1.0;
  m.detector = DetectorType::k3Q;
  m.segment_azimuths_deg = {80, 200, 320};
  m.specimen = SpecimenClass::kPollen;
  m.se_images = true;
  m.truth = "truth";
  m.scene_box = SceneBox{{-1, -2, -3}, {1, 2, 0.1}};
  m.detector_guess = DetectorGuess{{0.3, 0.31, 0.29}, {0.2, 0.21, 0.19}, {0.1, 0.11, 0.09}};
  m.bse_intensity_scale = 1.1751152073732718;
  WriteManifest(dir / "scene.yaml", m);
  const Manifest r = ReadManifest(dir / "scene.yaml");
  EXPECT_EQ(r.name, m.name);
  EXPECT_EQ(r.projection, m.projection);
  EXPECT_EQ(r.pixel_size_um, m.pixel_size_um);
  EXPECT_EQ(r.detector, m.detector);
  EXPECT_EQ(r.segment_azimuths_deg, m.segment_azimuths_deg);
  EXPECT_EQ(r.specimen, m.specimen);
  EXPECT_EQ(r.truth, m.truth);
  ASSERT_TRUE(r.scene_box);
  EXPECT_EQ(r.scene_box->hi, m.scene_box->hi);
  ASSERT_TRUE(r.detector_guess);
  EXPECT_EQ(r.detector_guess->c, m.detector_guess->c);
  EXPECT_EQ(r.detector_guess->d, m.detector_guess->d);
  EXPECT_EQ(r.detector_guess->e, m.detector_guess->e);
  EXPECT_EQ(r.bse_intensity_scale, m.bse_intensity_scale);
}

TEST(Manifest, JsonIsAccepted) {
  testing::TempDir dir;
  std::ofstream(dir / "scene.json")
      << R"({"projection": "pinhole", "detector": "3Q", "um_per_unit": 2.5})";
  const Manifest m = ReadManifest(dir / "scene.json");
  EXPECT_EQ(m.detector, DetectorType::k3Q);
  EXPECT_EQ(m.segment_azimuths_deg.size(), 3u);
  EXPECT_EQ(m.um_per_unit, 2.5);
}

std::string Error(const std::string& text) {
  testing::TempDir dir;
  std::ofstream(dir / "scene.yaml") << text;
  try {
    ReadManifest(dir / "scene.yaml");
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

// A scene in pixels (import --pixel-units): kept through a round trip, named px by the
// outputs, and refused next to a known scale.
TEST(Manifest, ASceneInPixelsSaysSo) {
  testing::TempDir dir;
  Manifest m;
  m.projection = Projection::kOrthographic;
  m.scene_in_pixels = true;
  WriteManifest(dir / "scene.yaml", m);
  const Manifest r = ReadManifest(dir / "scene.yaml");
  EXPECT_TRUE(r.scene_in_pixels);
  EXPECT_FALSE(r.um_per_unit);
  EXPECT_EQ(LengthUnit(r), "px");
  m.scene_in_pixels = false;
  EXPECT_EQ(LengthUnit(m), "scene units");
  m.um_per_unit = 0.5;
  EXPECT_EQ(LengthUnit(m), "µm");
  m.scene_in_pixels = true;
  EXPECT_THROW(m.Check(), InputError);
}

TEST(Manifest, BadValuesNameTheKey) {
  EXPECT_NE(Error("scene_unit: mm\n").find("scene_unit"), std::string::npos);
  EXPECT_NE(Error("scene_unit: px\num_per_unit: 1\n").find("scene_unit"), std::string::npos);
  EXPECT_NE(Error("projection: fisheye\n").find("fisheye"), std::string::npos);
  EXPECT_NE(Error("colour: red\n").find("'colour'"), std::string::npos);
  EXPECT_NE(Error("detector: 4Q\nsegment_azimuths_deg: [1, 2]\n").find("segment_azimuths_deg"),
            std::string::npos);
  EXPECT_NE(Error("um_per_unit: -1\n").find("um_per_unit"), std::string::npos);
  EXPECT_NE(Error("um_per_unit: lots\n").find("um_per_unit"), std::string::npos);
  EXPECT_NE(Error("scene_box: {lo: [0, 0], hi: [1, 1, 1]}\n").find("scene_box"), std::string::npos);
  EXPECT_NE(Error("[unbalanced\n").find("scene.yaml"), std::string::npos);
  EXPECT_NE(
      Error("detector_guess: {c: [0.5, 0.5], d: [0, 0], e: [0, 0]}\n").find("detector_guess.c"),
      std::string::npos);
  EXPECT_NE(
      Error("detector_guess: {c: [0.5, 0.5, 0.5, 0.5], d: [0, 0, 0, 0]}\n").find("detector_guess"),
      std::string::npos);
  EXPECT_NE(Error("specimen_class: rock\n").find("TPL, pollen, SiC, other"), std::string::npos);
  EXPECT_NE(Error("bse_intensity_scale: 0\n").find("bse_intensity_scale"), std::string::npos);
}

// The "billion laughs": nine levels of aliases to nine aliases each expand to 9^9 nodes from
// a few hundred bytes. It is refused after a bounded walk (it used to take gigabytes).
std::string AliasBomb(const std::string& key) {
  std::string text = "a0: &a0 [x, x, x, x, x, x, x, x, x]\n";
  for (int level = 1; level <= 9; ++level) {
    const std::string previous = "*a" + std::to_string(level - 1);
    text += "a" + std::to_string(level) + ": &a" + std::to_string(level) + " [";
    for (int i = 0; i < 9; ++i) text += (i ? ", " : "") + previous;
    text += "]\n";
  }
  return text + key + ": *a9\n";
}

TEST(Manifest, AliasExpansionIsBounded) {
  try {
    ParseManifest(AliasBomb("name"), "bomb.yaml");
    FAIL() << "an alias bomb was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("bomb.yaml: more than 100000 YAML nodes"),
              std::string::npos)
        << e.what();
  }
  // Aliases within the bound are YAML as usual.
  const Manifest m = ParseManifest(
      "detector: 3Q\nsegment_azimuths_deg: &s [80, 200, 320]\n"
      "name: n\n",
      "small.yaml");
  EXPECT_EQ(m.segment_azimuths_deg, (std::vector<double>{80, 200, 320}));
  testing::TempDir dir;
  std::ofstream(dir / "big.yaml") << "name: " << std::string(2 << 20, 'x') << "\n";
  try {
    ReadManifest(dir / "big.yaml");
    FAIL() << "a 2 MB manifest was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("more than a settings file holds"), std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace semfield
