#pragma once
// The optional scene manifest `scene.yaml` / `scene.json` of SPEC §2. Without one, the
// NFH-SEM defaults apply (pinhole cameras from Metashape, 4Q-BSE at the ZEISS angles).
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "semfield/core/camera.h"
#include "semfield/core/enum_names.h"
#include "semfield/core/scene_box.h"

namespace semfield {

enum class DetectorType { k4Q, k3Q };
enum class SpecimenClass { kTPL, kPollen, kSiC, kOther };

template <>
struct EnumNames<DetectorType> {
  static constexpr std::string_view kWhat = "detector type";
  static constexpr EnumName<DetectorType> kNames[] = {{DetectorType::k4Q, "4Q"},
                                                      {DetectorType::k3Q, "3Q"}};
};
template <>
struct EnumNames<SpecimenClass> {
  static constexpr std::string_view kWhat = "specimen class";
  static constexpr EnumName<SpecimenClass> kNames[] = {{SpecimenClass::kTPL, "TPL"},
                                                       {SpecimenClass::kPollen, "pollen"},
                                                       {SpecimenClass::kSiC, "SiC"},
                                                       {SpecimenClass::kOther, "other"}};
};

// Where a dataset's segment azimuths come from: given by the user (they win), SPEC §1's
// defaults (an assumption), or estimated from the images by `semfield coarse`.
enum class AzimuthSource { kGiven, kDefault, kEstimated };
template <>
struct EnumNames<AzimuthSource> {
  static constexpr std::string_view kWhat = "azimuth source";
  static constexpr EnumName<AzimuthSource> kNames[] = {{AzimuthSource::kGiven, "given"},
                                                       {AzimuthSource::kDefault, "default"},
                                                       {AzimuthSource::kEstimated, "estimated"}};
};

int SegmentCount(DetectorType type);
// SPEC §1 defaults, degrees, counter-clockwise from image x with image y up:
// 4Q: Q1 −65°, Q2 205°, Q3 115°, Q4 25°; 3Q: 90°, 210°, 330°.
std::vector<double> DefaultSegmentAzimuthsDeg(DetectorType type);

// The detector's first guess: SPEC §6 Φ at g ≡ 1 (p = 0) per segment, fitted with the
// azimuths by `semfield coarse`. The trainer starts from it instead of SPEC's c = 0.5,
// d = e = 0 (train.detector_guess); it belongs to the azimuths it was fitted at.
struct DetectorGuess {
  std::vector<double> c, d, e;
};

struct Manifest {
  std::string name;
  Projection projection = Projection::kPinhole;
  std::optional<double> pixel_size_um;  // µm per pixel (orthographic datasets)
  std::optional<double> um_per_unit;    // µm per scene unit; unknown for Metashape units
  // No pixel size was known (`semfield import --pixel-units`): a scene unit is a pixel of the
  // images, and um_per_unit is unknown. scene.yaml's `scene_unit: px`.
  bool scene_in_pixels = false;
  // The microscope's working distance (mm), from the files' metadata: it sets the polar range
  // the BSE detector's segments span, and so the slope scale of single-view photometric
  // stereo (baseline/photometric_stereo.h). Unknown: the default detector geometry's.
  std::optional<double> working_distance_mm;
  DetectorType detector = DetectorType::k4Q;
  std::vector<double> segment_azimuths_deg = DefaultSegmentAzimuthsDeg(DetectorType::k4Q);
  // scene.yaml's segment_azimuths_source; without it, "given" when it lists the azimuths.
  AzimuthSource segment_azimuths_source = AzimuthSource::kDefault;
  std::vector<double> segment_azimuths_sigma_deg;  // standard errors of an estimate
  std::optional<DetectorGuess> detector_guess;     // scene.yaml's detector_guess: {c, d, e}
  // The factor from the acquisition's own BSE intensity (a fraction of its files' full range)
  // to the images' [0, 1]: the import's stretch of 16-bit segments to 8 bits, 65535 over the
  // brightest value. A simulated truth's Φ̄ and ψ̄ are in the acquisition's intensity, so
  // `semfield eval` scales them by this before comparing (E_BSE, S_shadow). Unset: 1.
  std::optional<double> bse_intensity_scale;
  SpecimenClass specimen = SpecimenClass::kOther;
  bool se_images = false;             // SE/NNN.png present
  std::optional<std::string> truth;   // folder with ground truth, relative to the dataset
  std::optional<SceneBox> scene_box;  // user override of the computed box, scene units

  void Check() const;  // InputError naming the key
};

// The unit of a length in scene units as outputs name it: "µm" where um_per_unit is known
// (outputs in µm are converted), "px" for a scene in pixels, else "scene units".
std::string LengthUnit(const Manifest& manifest);

// scene.yaml, else scene.json, in `dataset`; nullopt when neither exists.
std::optional<std::filesystem::path> FindManifest(const std::filesystem::path& dataset);

// Unknown keys and bad values are InputErrors naming the file and the key. JSON is read
// with the same parser (JSON documents are YAML).
Manifest ReadManifest(const std::filesystem::path& path);
// The same from a document in memory; `what` names it in messages.
Manifest ParseManifest(std::string_view text, const std::string& what);
void WriteManifest(const std::filesystem::path& path, const Manifest& manifest);  // YAML, atomic

}  // namespace semfield
