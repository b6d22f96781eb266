#pragma once
// `semfield import` (docs/import.md): a folder of the TIFFs a microscope wrote at known
// stage tilts → a dataset in the SPEC §2 layout with nominal cameras from the files' own
// metadata, and no coarse depth yet (camera/NNN.npz holds the cameras only). PNG, JPEG and BMP
// exports (image_files.h), which carry no metadata, take theirs from views.csv.
//
// Files are grouped into views (same stage tilt and rotation, split by acquisition time when
// one position was imaged more than once; or the view column of views.csv) and channels (SE, BSE
// segments Q1..Q4, from the vendor's detector fields, else views.csv, else the file name: a token
// SE or Q1..Q4); the data bar is cropped; 16-bit images become 8-bit by one linear map for all BSE
// images (and one for the SE images), so that the segments' relative gains survive. Cameras are
// those of a eucentric single-axis stage that also rotates: world origin at the eucentric point, z
// up; R = diag(1, −1, −1)·R_x(tilt)·R_z(rotation) (core/stage.h); orthographic with the pixel size
// (µm, um_per_unit 1), or pinhole with f = WD / pixel and the centre WD away.
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "semfield/acquisition/vendor_metadata.h"
#include "semfield/coarse/tilt_estimation.h"
#include "semfield/core/camera.h"
#include "semfield/io/dataset.h"
#include "semfield/io/manifest.h"

namespace semfield {

struct ImportOptions {
  std::optional<DetectorType> detector;      // unset: 4Q if any file is a Q4, else 3Q
  std::vector<double> segment_azimuths_deg;  // empty: the detector type's SPEC §1 defaults
  Projection projection = Projection::kOrthographic;
  std::optional<int> crop_bottom;  // data bar rows, overriding the metadata
  // Stage tilts (degrees) of the views whose files record none (JEOL's do not), in the order
  // of their file names; such files form a view by their name without the channel token
  // ("a_Q1_07.tif", "a_Q2_07.tif"). Its length must be their number of views.
  std::vector<double> tilts_deg;
  // Instead, the stage tilts of the views whose files record none (in neither the metadata
  // nor views.csv) estimated from the images (coarse/tilt_estimation.h): orthographic views of
  // one stage rotation, three or more, in file-name order of ascending tilt. Views whose files
  // record a tilt set the estimate's zero (and, two or more, its sign); without any, the tilts
  // have mean 0°.
  bool estimate_tilts = false;
  // views.csv: per-file values that override or supply the metadata (docs/import.md); unset:
  // FOLDER/views.csv when it exists.
  std::optional<std::filesystem::path> views_csv;
  SpecimenClass specimen = SpecimenClass::kOther;
  // No pixel size needed: the scene is measured in the images' pixels (scene.yaml's
  // scene_unit: px, um_per_unit unknown), whatever the metadata says; every output says px.
  // Orthographic cameras only.
  bool pixel_units = false;
  std::string name;        // unset: the folder's name
  bool overwrite = false;  // the output folder contract of docs/reliability.md
  // A COLMAP text model (cameras.txt, images.txt) whose images are files of this folder
  // (matched by file name, any extension): its calibrated pinhole cameras replace the nominal
  // ones; the scale is then COLMAP's (um_per_unit unknown) and distortion is dropped.
  std::optional<std::filesystem::path> colmap_model;
  // The same from an Agisoft Metashape camera export (cameras XML), matched by camera label.
  std::optional<std::filesystem::path> metashape_cameras;
  // Depth maps Metashape exported for those cameras (32-bit float TIFFs, z-depth in the
  // chunk's units, 0 or NaN where none; LABEL.tif or LABEL_depth.tif, any resolution that
  // divides the image's): the views' coarse depth, confidence 1 where valid.
  std::optional<std::filesystem::path> metashape_depth;
  // Called with the dataset before it is written, to give its views coarse depth (the CLI's
  // --coarse-mesh renders a mesh into every view); unset: cameras only.
  std::function<void(Dataset&)> coarse_depth;

  void Check() const;  // InputError naming the setting (crop_bottom, tilt, colmap, ...)
};

// What was read from one file and what it became.
struct ImportedFile {
  std::filesystem::path path;
  std::string vendor;  // "zeiss", "fei", "tescan", or "none"
  AcquisitionMetadata metadata;
  Channel channel;
  int view = 0;                         // 1-based, in the dataset
  std::vector<std::string> from_table;  // fields views.csv supplied
  bool transposed = false;              // stored transposed relative to the vendor's size
  int cropped_rows = 0;
  // As imported (the metadata's, or views.csv's where it gives them).
  double tilt_deg = 0, rotation_deg = 0, pixel_size_um = 0;  // pixel size 0: unknown (pixel_units)
  bool tilt_estimated = false;  // from the images (ImportOptions::estimate_tilts)
  int bits = 8;
};

// How the tilts were estimated (ImportOptions::estimate_tilts).
struct ImportedTilts {
  TiltEstimate estimate;      // in its own gauge
  int anchors = 0;            // views whose files record a tilt: the zero (and sign) from them
  double anchor_rms_deg = 0;  // their tilts against the estimate's, after zero and sign
};

struct ImportSummary {
  int views = 0;
  DetectorType detector = DetectorType::k4Q;
  double pixel_size_um = 0;
  bool pixel_units = false;  // the scene is in pixels (ImportOptions::pixel_units)
  int width = 0, height = 0;
  bool se_images = false;
  bool bse_images = true;     // false: an SE-only acquisition (no file is a BSE segment)
  bool coarse_depth = false;  // the views have coarse depth (--metashape-depth, --coarse-mesh)
  std::optional<ImportedTilts> tilts;  // when estimated from the images
  std::vector<ImportedFile> files;
  std::vector<std::string> assumptions;  // what was not in the files and was assumed
  // The 8-bit maps: 8-bit = round(255 · (value − lo) / (hi − lo)).
  double bse_lo = 0, bse_hi = 255, se_lo = 0, se_hi = 255;
  std::filesystem::path source;  // the folder of files, absolute
  Projection projection = Projection::kOrthographic;

  nlohmann::json ToJson() const;  // import_report.json
  // "185 files: 37 views of 128x96 px at 0.82858 µm/px, 4Q-BSE and SE"
  std::string BriefReport() const;
};

// Reads every image of `folder` (.tif, .tiff, .png, .jpg, .jpeg, .bmp), writes the dataset into
// `output` (with import_report.json). InputError naming the file and the field for anything missing
// or inconsistent: no pixel size or tilt (with the views.csv line that would supply it), an unknown
// channel, a tilt-corrected image, a scan rotation, mixed pixel or image sizes, two images of one
// channel in one view, a view without all the segments.
ImportSummary ImportAcquisition(const std::filesystem::path& folder, const ImportOptions& options,
                                const std::filesystem::path& output);

// Whether import reads this file of a folder: an image, its sidecar (.hdr, .txt beside an image
// of its name) or views.csv; a user's notes beside them are not inputs.
bool IsImportInput(const std::filesystem::path& path);

// A tilt series as its user writes it: "-18:1:18" (first, step, last) or "-10,0,10", in
// degrees; InputError naming the setting `tilt` for anything else.
std::vector<double> ParseTiltSeries(const std::string& text);
// The setting `tilt`: "estimate" (estimate_tilts) or a tilt series (tilts_deg).
void SetTilts(const std::string& text, ImportOptions& options);

// The camera of a view at this stage tilt and rotation (degrees), for an image of
// width × height pixels of pixel_um; `working_distance_um` places a pinhole's centre.
Camera StageCamera(Projection projection, double tilt_deg, double rotation_deg, double pixel_um,
                   int width, int height, double working_distance_um);

}  // namespace semfield
