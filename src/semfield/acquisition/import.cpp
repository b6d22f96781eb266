#include "semfield/acquisition/import.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <fstream>
#include <iterator>
#include <limits>
#include <map>
#include <sstream>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "semfield/acquisition/calibrated_cameras.h"
#include "semfield/acquisition/image_files.h"
#include "semfield/acquisition/tiff_file.h"
#include "semfield/core/error.h"
#include "semfield/core/stage.h"
#include "semfield/core/text.h"
#include "semfield/io/atomic_file.h"
#include "semfield/io/dataset.h"
#include "semfield/io/output_folder.h"

namespace semfield {
namespace {

namespace fs = std::filesystem;

// The files beside an image that may hold its metadata (TESCAN, Hitachi, JEOL).
constexpr const char* kSidecarExtensions[] = {".hdr", ".txt"};
// How far the tilts estimated from the images may stray from those files record (rms, °):
// a stage's reading is good to a few tenths of a degree.
constexpr double kMaxAnchorRmsDeg = 1.0;

// views.csv: a header naming the columns, then one line per file. `file` is required; the
// other columns supply or override the metadata.
const std::vector<std::string> kTableColumns = {"file",
                                                "view",
                                                "channel",
                                                "tilt_deg",
                                                "rotation_deg",
                                                "pixel_size_um",
                                                "working_distance_mm",
                                                "crop_bottom"};

struct TableRow {
  int line = 0;
  std::map<std::string, std::string> values;  // non-empty cells by column
};

std::map<std::string, TableRow> ReadViewsTable(const fs::path& path) {
  if (fs::is_directory(path)) ThrowFileError(path, "is a folder, not a table of files");
  std::ifstream in(path);
  if (!in) ThrowFileError(path, "cannot open for reading");
  std::map<std::string, TableRow> rows;
  std::vector<std::string> columns;
  std::string text;
  for (int line = 1; std::getline(in, text); ++line) {
    // Excel's "CSV UTF-8" begins with a byte-order mark.
    if (line == 1 && text.starts_with("\xEF\xBB\xBF")) text.erase(0, 3);
    text = std::string(Trim(text));
    if (text.empty() || text[0] == '#') continue;
    std::vector<std::string> cells;
    std::stringstream cells_in(text);
    for (std::string cell; std::getline(cells_in, cell, ',');) cells.emplace_back(Trim(cell));
    if (columns.empty()) {
      for (const std::string& c : cells) {
        if (std::find(kTableColumns.begin(), kTableColumns.end(), Lower(c)) == kTableColumns.end())
          ThrowFileError(path, fmt::format("line {}: unknown column '{}' (columns: {})", line, c,
                                           fmt::join(kTableColumns, ", ")));
        columns.push_back(Lower(c));
      }
      if (std::find(columns.begin(), columns.end(), "file") == columns.end())
        ThrowFileError(path, "the header names no 'file' column");
      continue;
    }
    if (cells.size() > columns.size())
      ThrowFileError(path, fmt::format("line {}: {} cells, the header names {} columns", line,
                                       cells.size(), columns.size()));
    TableRow row{line, {}};
    for (std::size_t i = 0; i < cells.size(); ++i)
      if (!cells[i].empty()) row.values[columns[i]] = cells[i];
    if (!row.values.count("file")) ThrowFileError(path, fmt::format("line {}: no file", line));
    const std::string file = row.values["file"];
    if (rows.count(file))
      ThrowFileError(path,
                     fmt::format("line {}: {} is also on line {}", line, file, rows[file].line));
    rows.emplace(file, std::move(row));
  }
  return rows;
}

double TableNumber(const TableRow& row, const std::string& column, const fs::path& table) {
  const std::string& text = row.values.at(column);
  char* end = nullptr;
  const double v = std::strtod(text.c_str(), &end);
  if (end == text.c_str() || *end != '\0' || !std::isfinite(v))
    ThrowFileError(table, fmt::format("line {}: {} '{}' is not a number", row.line, column, text));
  return v;
}

// A whole number of the table in [lo, hi] (a view's number, rows to crop).
int TableCount(const TableRow& row, const std::string& column, const fs::path& table, int lo,
               int hi) {
  const double v = TableNumber(row, column, table);
  if (v != std::floor(v) || v < lo || v > hi)
    ThrowFileError(table, fmt::format("line {}: {} '{}' is not a whole number in [{}, {}]",
                                      row.line, column, row.values.at(column), lo, hi));
  return static_cast<int>(v);
}

// The ranges a microscope's values can have; anything else is a corrupt file or a typing
// mistake, named with the file and where the value came from.
void CheckPlausible(const fs::path& path, const AcquisitionMetadata& m,
                    const std::vector<std::string>& from_table) {
  auto check = [&](const std::optional<double>& value, const std::string& column, const char* what,
                   bool plausible, const char* range) {
    if (!value || plausible) return;
    const bool table = std::find(from_table.begin(), from_table.end(), column) != from_table.end();
    ThrowFileError(path, fmt::format("{} {} ({}) is {}", what, *value,
                                     table ? "views.csv's " + column : "in the metadata", range));
  };
  check(m.tilt_deg, "tilt_deg", "stage tilt", std::abs(m.tilt_deg.value_or(0)) <= 90,
        "not within ±90°");
  check(m.rotation_deg, "rotation_deg", "stage rotation",
        std::abs(m.rotation_deg.value_or(0)) <= 360, "not within ±360°");
  const double pixel = m.pixel_size_um.value_or(1), wd = m.working_distance_mm.value_or(1);
  check(m.pixel_size_um, "pixel_size_um", "pixel size", pixel > 0 && pixel <= 1e4,
        "not in (0, 10000] µm");
  check(m.working_distance_mm, "working_distance_mm", "working distance", wd > 0 && wd <= 1e3,
        "not in (0, 1000] mm");
}

// A token SE or Q1..Q4 of the file name ("pollen_Q3_010.tif").
std::optional<Channel> ChannelFromName(const fs::path& path) {
  std::string stem = path.stem().string(), token;
  std::optional<Channel> found;
  for (std::size_t i = 0; i <= stem.size(); ++i) {
    if (i < stem.size() && std::isalnum(static_cast<unsigned char>(stem[i]))) {
      token += stem[i];
      continue;
    }
    if (auto c = ParseChannel(token)) found = c;
    token.clear();
  }
  return found;
}

// The file's stem without its channel token, lower case: the files of one view share it.
std::string NameWithoutChannel(const fs::path& path) {
  std::string stem = path.stem().string(), out, token;
  for (std::size_t i = 0; i <= stem.size(); ++i) {
    if (i < stem.size() && std::isalnum(static_cast<unsigned char>(stem[i]))) {
      token += stem[i];
      continue;
    }
    if (!ParseChannel(token)) out += Lower(token);
    if (i < stem.size()) out += stem[i];
    token.clear();
  }
  return out;
}

// Natural order of file names: "view_2" before "view_10".
bool NaturalLess(const std::string& a, const std::string& b) {
  std::size_t i = 0, j = 0;
  while (i < a.size() && j < b.size()) {
    if (std::isdigit(static_cast<unsigned char>(a[i])) &&
        std::isdigit(static_cast<unsigned char>(b[j]))) {
      std::size_t ie = i, je = j;
      while (ie < a.size() && std::isdigit(static_cast<unsigned char>(a[ie]))) ++ie;
      while (je < b.size() && std::isdigit(static_cast<unsigned char>(b[je]))) ++je;
      std::string x = a.substr(i, ie - i), y = b.substr(j, je - j);
      x.erase(0, std::min(x.find_first_not_of('0'), x.size()));
      y.erase(0, std::min(y.find_first_not_of('0'), y.size()));
      if (x.size() != y.size()) return x.size() < y.size();
      if (x != y) return x < y;
      i = ie;
      j = je;
    } else {
      if (a[i] != b[j]) return a[i] < b[j];
      ++i;
      ++j;
    }
  }
  return a.size() - i < b.size() - j;
}

// The views.csv line that would supply `field` for this file, for error messages.
std::string SuggestedLine(const fs::path& file, const std::string& field, const char* example) {
  return fmt::format("add it to views.csv, e.g. the header 'file,{}' and the line '{},{}'", field,
                     file.filename().string(), example);
}

struct LoadedFile {
  ImportedFile info;
  TiffImage image;  // cropped, transposed back
  double tilt = 0, rotation = 0, pixel = 0;
  std::optional<double> working_distance_um;
  std::string group;  // the view it belongs to
  bool tilt_from_option = false;
  bool tilt_estimated = false;    // none recorded: estimated from the images
  bool view_from_table = false;   // views.csv's view column put it in its view
  std::optional<double> seconds;  // acquisition time
};

LoadedFile LoadFile(const fs::path& path, const std::map<std::string, TableRow>& table,
                    const fs::path& table_path, const ImportOptions& options,
                    std::vector<std::string>& assumptions) {
  LoadedFile f;
  f.info.path = path;
  f.image = ReadImageFile(path);
  // The vendor by its tag; TESCAN may also write a sidecar .hdr.
  std::optional<Vendor> vendor;
  std::string text;
  for (const auto& [tag, v] :
       {std::pair{kZeissTag, Vendor::kZeiss}, std::pair{kThermoFisherTag, Vendor::kThermoFisher},
        std::pair{kTescanTag, Vendor::kTescan}}) {
    if (!vendor && f.image.texts.count(tag)) {
      vendor = v;
      text = f.image.texts.at(tag);
    }
  }
  // Else a sidecar: TESCAN's .hdr, Hitachi's or JEOL's .txt, told apart by their text.
  for (const char* extension : kSidecarExtensions) {
    const fs::path sidecar = fs::path(path).replace_extension(extension);
    if (vendor || !fs::exists(sidecar)) continue;
    std::ifstream in(sidecar, std::ios::binary);
    std::string sidecar_text((std::istreambuf_iterator<char>(in)), {});
    if (const auto v = SidecarVendor(sidecar_text)) {
      vendor = v;
      text = std::move(sidecar_text);
    }
  }
  AcquisitionMetadata& m = f.info.metadata;
  if (vendor) {
    m = ParseMetadata(*vendor, text, path.string());
    f.info.vendor = std::string(ToString(*vendor));
  } else {
    f.info.vendor = "none";
  }
  // views.csv first, then the metadata, then the file name.
  const auto row_it = table.find(path.filename().string());
  const TableRow* row = row_it == table.end() ? nullptr : &row_it->second;
  auto from_table = [&](const char* column) -> bool {
    if (!row || !row->values.count(column)) return false;
    f.info.from_table.push_back(column);
    return true;
  };
  if (from_table("tilt_deg")) m.tilt_deg = TableNumber(*row, "tilt_deg", table_path);
  if (from_table("rotation_deg")) m.rotation_deg = TableNumber(*row, "rotation_deg", table_path);
  if (from_table("pixel_size_um")) m.pixel_size_um = TableNumber(*row, "pixel_size_um", table_path);
  if (from_table("working_distance_mm"))
    m.working_distance_mm = TableNumber(*row, "working_distance_mm", table_path);
  if (from_table("channel")) {
    m.channel = ParseChannel(row->values.at("channel"));
    if (!m.channel)
      ThrowFileError(table_path, fmt::format("line {}: channel '{}' is not SE or Q1..Q4", row->line,
                                             row->values.at("channel")));
  } else if (!m.channel_conflict.empty())
    ThrowFileError(path, m.channel_conflict +
                             " in the metadata: which signal this image is, is "
                             "ambiguous; " +
                             SuggestedLine(path, "channel", "Q1"));
  if (!m.channel) m.channel = ChannelFromName(path);
  if (!m.channel)
    ThrowFileError(path,
                   "which detector signal this is (SE, Q1..Q4) is in neither the metadata nor "
                   "the file name; " +
                       SuggestedLine(path, "channel", "Q1"));
  f.info.channel = *m.channel;
  if (!m.pixel_size_um && !options.pixel_units)
    ThrowFileError(path, "no pixel size in the metadata; " +
                             SuggestedLine(path, "pixel_size_um", "0.05") +
                             " (or import with pixel_units, --pixel-units: lengths in pixels)");
  // Only a pinhole camera uses the working distance: a nonsense one in a file imported
  // orthographically is dropped, not fatal.
  const double wd = m.working_distance_mm.value_or(1);
  if (options.projection != Projection::kPinhole && !(wd > 0 && wd <= 1e3)) {
    assumptions.push_back(
        fmt::format("{}: working distance {} mm ignored (not plausible, and an "
                    "orthographic camera does not use it)",
                    path.filename().string(), wd));
    m.working_distance_mm.reset();
  }
  // --tilt overrides the metadata (not views.csv), by view, once all files are read.
  f.tilt_from_option = !options.tilts_deg.empty() &&
                       std::find(f.info.from_table.begin(), f.info.from_table.end(), "tilt_deg") ==
                           f.info.from_table.end();
  if (f.tilt_from_option) m.tilt_deg.reset();  // unused: not checked
  CheckPlausible(path, m, f.info.from_table);
  f.tilt_estimated = options.estimate_tilts && !m.tilt_deg;
  if (!m.tilt_deg && options.tilts_deg.empty() && !options.estimate_tilts)
    ThrowFileError(path,
                   "no stage tilt in the metadata; give the tilt series (tilt), estimate it from "
                   "the images (tilt estimate), or " +
                       SuggestedLine(path, "tilt_deg", "10"));
  if (!m.rotation_deg) {
    m.rotation_deg = 0;
    assumptions.push_back(path.filename().string() + ": no stage rotation; 0° assumed");
  }
  if (m.tilt_correction.value_or(false))
    ThrowFileError(path,
                   "was taken with tilt correction on (the scan is stretched to undo the "
                   "tilt's foreshortening): the camera model needs the raw scan");
  if (std::abs(m.scan_rotation_deg.value_or(0)) > 1e-9)
    ThrowFileError(path, fmt::format("scan rotation {}°: not supported (it turns the image against "
                                     "the BSE segments); acquire with scan rotation 0",
                                     *m.scan_rotation_deg));
  f.tilt = m.tilt_deg.value_or(0);
  f.rotation = *m.rotation_deg;
  f.pixel = options.pixel_units ? 1.0 : *m.pixel_size_um;
  if (m.working_distance_mm) f.working_distance_um = *m.working_distance_mm * 1e3;

  // A file re-saved by another program may hold the image transposed against the size the
  // microscope recorded.
  TiffImage& image = f.image;
  // (The data bar, below the image, then lies to its right: the width may exceed the height
  // the microscope recorded.)
  if (m.image_width && m.image_height && *m.image_width != *m.image_height &&
      image.height == *m.image_width && image.width >= *m.image_height &&
      image.width != *m.image_width) {
    TiffImage t = image;
    std::swap(t.width, t.height);
    for (int r = 0; r < t.height; ++r)
      for (int c = 0; c < t.width; ++c)
        t.pixels[static_cast<std::size_t>(r) * t.width + c] = image.at(c, r);
    image = std::move(t);
    f.info.transposed = true;
  }
  int rows = image.height;
  if (options.crop_bottom || (row && row->values.count("crop_bottom"))) {
    const int crop = row && row->values.count("crop_bottom")
                         ? TableCount(*row, "crop_bottom", table_path, 0, 65535)
                         : *options.crop_bottom;
    rows = image.height - crop;
  } else if (m.image_height && *m.image_height > image.height) {
    ThrowFileError(path, fmt::format("the metadata's image is {} rows tall, the file only {}: "
                                     "not the file the microscope wrote? Give the data bar's "
                                     "rows with crop_bottom",
                                     *m.image_height, image.height));
  } else if (m.image_height && *m.image_height < image.height) {
    rows = *m.image_height;
  } else if (m.data_bar_rows && *m.data_bar_rows > 0) {
    rows = image.height - *m.data_bar_rows;
  }
  if (rows < 1 || rows > image.height)
    ThrowFileError(path,
                   fmt::format("cropping the data bar leaves {} of {} rows", rows, image.height));
  f.info.cropped_rows = image.height - rows;
  image.height = rows;
  image.pixels.resize(static_cast<std::size_t>(rows) * image.width);

  if (row && row->values.count("view")) {
    f.group = fmt::format("view {} of views.csv", TableCount(*row, "view", table_path, 1, 100000));
    f.info.from_table.push_back("view");
    f.view_from_table = true;
  } else if (f.tilt_from_option || f.tilt_estimated) {
    f.group = "files " + NameWithoutChannel(path);
  } else {
    // To the 0.001° the stage reports; −0 and +0 are one position.
    auto position = [](double deg) { return std::round(deg * 1e3) / 1e3 + 0.0; };
    f.group = fmt::format("tilt {:.3f}°, rotation {:.3f}°", position(f.tilt), position(f.rotation));
  }
  f.seconds = AcquisitionSeconds(m.acquired);
  return f;
}

// One stage position imaged more than once (a repeated view) holds a channel twice: split
// its files at the largest gaps in acquisition time, into as many views as the most
// repeated channel needs. Groups without repeats, or files without times, stay as they are.
void SplitRepeatedPositions(std::vector<LoadedFile>& files) {
  std::map<std::string, std::vector<LoadedFile*>> groups;
  for (LoadedFile& f : files) groups[f.group].push_back(&f);
  for (auto& [name, group] : groups) {
    std::vector<LoadedFile*>& members = group;  // clang 14 cannot capture a structured binding
    std::map<std::string, int> count;
    int most = 1;
    bool timed = true;
    for (const LoadedFile* f : members) {
      most = std::max(most, ++count[f->info.channel.Name()]);
      timed &= f->seconds.has_value() && !f->view_from_table;  // the user's views stay whole
    }
    if (most == 1 || !timed) continue;
    std::stable_sort(members.begin(), members.end(), [](const LoadedFile* a, const LoadedFile* b) {
      return *a->seconds < *b->seconds;
    });
    std::vector<std::size_t> cuts(members.size() - 1);
    for (std::size_t i = 0; i + 1 < members.size(); ++i) cuts[i] = i + 1;
    std::stable_sort(cuts.begin(), cuts.end(), [&](std::size_t a, std::size_t b) {
      return *members[a]->seconds - *members[a - 1]->seconds >
             *members[b]->seconds - *members[b - 1]->seconds;
    });
    cuts.resize(static_cast<std::size_t>(most) - 1);
    std::sort(cuts.begin(), cuts.end());
    int part = 0;
    for (std::size_t i = 0; i < members.size(); ++i) {
      if (part < most - 1 && i == cuts[part]) ++part;
      if (part > 0)
        members[i]->group = fmt::format("{}, acquired from {}", name,
                                        members[cuts[part - 1]]->info.metadata.acquired);
    }
  }
}

// The linear map of a set of images to 8 bits: [lo, hi] of their values, or [0, hi] when
// `keep_zero` (the BSE segments: their offsets, like their gains, are the detector's physics
// that the reconstruction and photometric stereo rely on, and a stretch from the darkest pixel
// would move them).
std::pair<double, double> Range(const std::vector<const TiffImage*>& images, bool keep_zero) {
  if (images.empty()) return {0, 255};
  std::uint16_t lo = 65535, hi = 0;
  bool sixteen = false;
  for (const TiffImage* image : images) {
    sixteen |= image->bits == 16;
    for (std::uint16_t v : image->pixels) {
      lo = std::min(lo, v);
      hi = std::max(hi, v);
    }
  }
  if (!sixteen) return {0, 255};  // 8-bit images stay as they are
  if (keep_zero) lo = 0;
  return {lo, std::max<double>(hi, lo + 1)};
}

ByteImage To8Bit(const TiffImage& image, std::pair<double, double> range) {
  ByteImage out(image.height, image.width);
  const auto [lo, hi] = range;
  for (int r = 0; r < image.height; ++r)
    for (int c = 0; c < image.width; ++c)
      out(r, c) = static_cast<std::uint8_t>(
          std::clamp(std::lround(255.0 * (image.at(r, c) - lo) / (hi - lo)), 0L, 255L));
  return out;
}

// Calibrated cameras (a COLMAP model's, a Metashape export's) in place of the nominal ones,
// by the file names of each view; `source` is the file that listed them. Returns each view's
// camera and its name there.
struct MatchedCamera {
  std::string name;
  const CalibratedCamera* camera = nullptr;
};
std::vector<MatchedCamera> UseCalibratedCameras(
    const std::map<std::string, CalibratedCamera>& images, const fs::path& source,
    const std::vector<std::string>& order,
    const std::map<std::string, std::vector<LoadedFile*>>& groups, Dataset& dataset,
    ImportSummary& summary) {
  std::map<std::string, MatchedCamera> by_stem;
  for (const auto& [name, image] : images) by_stem[fs::path(name).stem().string()] = {name, &image};
  std::vector<MatchedCamera> matched;
  bool distortion = false;
  for (std::size_t v = 0; v < order.size(); ++v) {
    const CalibratedCamera* found = nullptr;
    for (const LoadedFile* f : groups.at(order[v])) {
      const auto it = by_stem.find(f->info.path.stem().string());
      if (it != by_stem.end() && !found) {
        found = it->second.camera;
        matched.push_back(it->second);
      }
    }
    const LoadedFile& lead = *groups.at(order[v]).front();
    if (!found)
      ThrowFileError(source, fmt::format("registers none of the files of {} ({}, ...)", order[v],
                                         lead.info.path.filename().string()));
    View& view = dataset.views[v];
    if (found->width != view.camera.width() || found->height != view.camera.height())
      ThrowFileError(source,
                     fmt::format("{}'s camera is {}x{}, the image (without the data bar) {}x{}",
                                 lead.info.path.filename().string(), found->width, found->height,
                                 view.camera.width(), view.camera.height()));
    view.camera =
        Camera(Projection::kPinhole, found->K, found->R, found->t, found->width, found->height);
    distortion |= found->has_distortion;
  }
  dataset.manifest.projection = Projection::kPinhole;
  dataset.manifest.pixel_size_um.reset();
  dataset.manifest.um_per_unit.reset();
  summary.assumptions.push_back("cameras from " + source.string() +
                                ": scene units are its own (µm per unit unknown)");
  if (distortion)
    summary.assumptions.push_back(
        "the calibrated cameras' lens distortion is dropped (semfield "
        "models none)");
  return matched;
}

// Depth maps a photogrammetry program exported for the matched cameras, as coarse depth:
// NAME.tif or NAME_depth.tif in `folder`, at the image's resolution or an integer fraction of
// it (nearest sample), times the camera's depth scale; 0, negative or NaN: no depth.
void UseDepthMaps(const fs::path& folder, const std::vector<MatchedCamera>& cameras,
                  Dataset& dataset) {
  if (!fs::is_directory(folder)) ThrowFileError(folder, "is not a folder of depth maps");
  for (std::size_t v = 0; v < cameras.size(); ++v) {
    const std::string stem = fs::path(cameras[v].name).stem().string();
    fs::path path;
    for (const char* suffix : {".tif", ".tiff", "_depth.tif", "_depth.tiff"})
      if (path.empty() && fs::exists(folder / (stem + suffix))) path = folder / (stem + suffix);
    if (path.empty())
      ThrowFileError(folder, fmt::format("holds no depth map of camera '{}' ({}.tif or "
                                         "{}_depth.tif)",
                                         cameras[v].name, stem, stem));
    const FloatImage map = ReadFloatTiff(path);
    View& view = dataset.views[v];
    const int width = view.camera.width(), height = view.camera.height();
    const int k = width / static_cast<int>(map.cols());
    if (k < 1 || map.cols() * k != width || map.rows() * k != height)
      ThrowFileError(path, fmt::format("depth map is {}x{}; the image is {}x{} (a depth map must "
                                       "be the image's size or an integer fraction of it)",
                                       map.cols(), map.rows(), width, height));
    view.depth.resize(height, width);
    view.confidence.resize(height, width);
    const float scale = static_cast<float>(cameras[v].camera->depth_scale);
    int valid = 0;
    for (int r = 0; r < height; ++r) {
      for (int c = 0; c < width; ++c) {
        const float d = map(r / k, c / k);
        const bool ok = std::isfinite(d) && d > 0;
        view.depth(r, c) = ok ? d * scale : std::numeric_limits<float>::quiet_NaN();
        view.confidence(r, c) = ok ? 1.0f : 0.0f;
        valid += ok;
      }
    }
    if (valid == 0) ThrowFileError(path, "holds no valid depth (all 0 or NaN)");
  }
}

// The tilts of the views whose files record none, from the images (ImportOptions::
// estimate_tilts); the views with a recorded tilt set the estimate's zero and sign. Their
// files and cameras take the estimated tilts.
std::optional<ImportedTilts> EstimateViewTilts(
    const std::vector<std::string>& order, std::map<std::string, std::vector<LoadedFile*>>& groups,
    Projection projection, const LoadedFile& first, Dataset& dataset,
    std::vector<std::string>& assumptions) {
  const int n = static_cast<int>(order.size());
  // A view is an anchor when one of its files records its tilt (views.csv's view column may
  // put such a file with others that do not): its files take that tilt.
  std::vector<int> anchors, unknown;
  for (int v = 0; v < n; ++v) {
    const LoadedFile* recorded = nullptr;
    for (const LoadedFile* f : groups[order[v]])
      if (!f->tilt_estimated && !recorded) recorded = f;
    if (recorded)
      for (LoadedFile* f : groups[order[v]])
        if (f->tilt_estimated) {
          f->tilt = recorded->tilt;
          f->tilt_estimated = false;
        }
    (recorded ? anchors : unknown).push_back(v);
  }
  if (unknown.empty()) {
    assumptions.push_back("tilt estimate: every view records its tilt; none estimated");
    return std::nullopt;
  }
  // Every view enters the estimate, the anchors too: one series, at one rotation.
  const LoadedFile& lead0 = *groups[order[0]].front();
  for (int v = 1; v < n; ++v) {
    const LoadedFile& lead = *groups[order[v]].front();
    if (std::abs(lead.rotation - lead0.rotation) > 1e-3)
      ThrowFileError(
          lead.info.path,
          fmt::format("is at stage rotation {}°, {} at {}°: tilts are estimated for "
                      "a series at one rotation; import each rotation's files apart, "
                      "or give every tilt",
                      lead.rotation, lead0.info.path.filename().string(), lead0.rotation));
  }
  ImportedTilts out;
  out.estimate = EstimateTilts(dataset, {});
  const std::vector<double>& e = out.estimate.tilts_deg;
  out.anchors = static_cast<int>(anchors.size());
  // tilt = sign·e + zero, by least squares on the anchors; the sign by the better fit when
  // two anchors differ (else the file order's: ascending).
  const auto recorded_tilt = [&](int v) { return groups[order[v]].front()->tilt; };
  double sign = 1, zero = 0;
  if (!anchors.empty()) {
    double best = std::numeric_limits<double>::infinity();
    double spread = 0;
    for (const int v : anchors)
      spread = std::max(spread, std::abs(recorded_tilt(v) - recorded_tilt(anchors[0])));
    for (const double s : spread > 0.5 ? std::vector<double>{1, -1} : std::vector<double>{1}) {
      double mean = 0;
      for (const int v : anchors) mean += recorded_tilt(v) - s * e[v];
      mean /= static_cast<double>(anchors.size());
      double sum = 0;
      for (const int v : anchors) {
        const double r = recorded_tilt(v) - s * e[v] - mean;
        sum += r * r;
      }
      if (sum < best) {
        best = sum;
        sign = s;
        zero = mean;
      }
    }
    out.anchor_rms_deg = std::sqrt(best / static_cast<double>(anchors.size()));
    // The estimate's steps must be the recorded ones where both are known.
    if (spread > 0.5 && out.anchor_rms_deg > kMaxAnchorRmsDeg)
      ThrowFileError(groups[order[anchors[0]]].front()->info.path,
                     fmt::format("the tilts the files of {} views record and those estimated from "
                                 "the images differ by {:.2f}° rms (beyond {}°): give every tilt, "
                                 "or none",
                                 anchors.size(), out.anchor_rms_deg, kMaxAnchorRmsDeg));
  }
  for (const int v : unknown) {
    const double tilt = sign * e[v] + zero;
    const LoadedFile& lead = *groups[order[v]].front();
    if (!(std::abs(tilt) <= 90))
      ThrowFileError(lead.info.path,
                     fmt::format("its tilt estimated from the images is {:.1f}°, beyond ±90°: "
                                 "the recorded tilts of the other views and the estimate disagree",
                                 tilt));
    for (LoadedFile* f : groups[order[v]]) f->tilt = tilt;
    dataset.views[v].camera =
        StageCamera(projection, tilt, lead.rotation, first.pixel, first.image.width,
                    first.image.height, lead.working_distance_um.value_or(0));
  }
  assumptions.push_back(fmt::format(
      "tilt estimate: the tilts of {} views from the images ({} tracks, {:.2f} px), {}",
      unknown.size(), out.estimate.tracks, out.estimate.rms_px,
      anchors.empty() ? std::string("their zero at their mean, increasing in file-name order "
                                    "(the images cannot tell either)")
      : anchors.size() == 1
          ? std::string("their zero from the view whose files record a tilt, increasing in "
                        "file-name order")
          : fmt::format("their zero and sign from the {} views whose files record a tilt "
                        "({:.2f}° off)",
                        anchors.size(), out.anchor_rms_deg)));
  if (out.estimate.axis_spread_px > 1)
    assumptions.push_back(fmt::format(
        "tilt estimate: the tracks move along the image x axis too ({:.1f} px): is the tilt "
        "axis not the image x axis, or the scan distorted?",
        out.estimate.axis_spread_px));
  return out;
}

}  // namespace

bool IsImportInput(const fs::path& path) {
  if (FormatOfName(path) || path.filename() == "views.csv") return true;
  const std::string ext = Lower(path.extension().string());
  if (std::none_of(std::begin(kSidecarExtensions), std::end(kSidecarExtensions),
                   [&](const char* sidecar) { return ext == sidecar; }))
    return false;
  for (const char* image : {".tif", ".tiff", ".png", ".jpg", ".jpeg", ".bmp"})
    for (const std::string& e : {std::string(image), Upper(image)})
      if (fs::exists(fs::path(path).replace_extension(e))) return true;
  return false;
}

std::vector<double> ParseTiltSeries(const std::string& text) {
  std::vector<double> values;
  const char separator = text.find(':') != std::string::npos ? ':' : ',';
  std::size_t start = 0;
  while (start <= text.size()) {
    const std::size_t end = std::min(text.find(separator, start), text.size());
    const std::string part = text.substr(start, end - start);
    char* stop = nullptr;
    const double v = std::strtod(part.c_str(), &stop);
    if (part.empty() || *stop != '\0' || !std::isfinite(v))
      ThrowSettingError("tilt", "'" + part + "' in '" + text + "' is not a number");
    values.push_back(v);
    start = end + 1;
  }
  if (separator == ',') return values;
  if (values.size() != 3 || values[1] == 0 || (values[2] - values[0]) / values[1] < 0 ||
      (values[2] - values[0]) / values[1] > 10000)
    ThrowSettingError("tilt", "'" + text + "' is not FIRST:STEP:LAST with a step towards LAST");
  std::vector<double> series;
  const int steps = static_cast<int>(std::floor((values[2] - values[0]) / values[1] + 1e-9));
  for (int i = 0; i <= steps; ++i) series.push_back(values[0] + i * values[1]);
  return series;
}

void SetTilts(const std::string& text, ImportOptions& options) {
  if (text == "estimate") {
    options.estimate_tilts = true;
    options.tilts_deg.clear();
  } else {
    options.tilts_deg = ParseTiltSeries(text);
    options.estimate_tilts = false;
  }
}

void ImportOptions::Check() const {
  if (crop_bottom && *crop_bottom < 0) ThrowSettingError("crop_bottom", "must be >= 0 rows");
  for (const double tilt : tilts_deg)
    if (!(std::abs(tilt) <= 90))
      ThrowSettingError("tilt", fmt::format("holds {}°, not a stage tilt within ±90°", tilt));
  if (estimate_tilts && !tilts_deg.empty())
    ThrowSettingError("tilt", "is estimated or given, not both");
  if (estimate_tilts && projection == Projection::kPinhole)
    ThrowSettingError("tilt", "can be estimated for orthographic views only, not pinhole ones");
  if (colmap_model && metashape_cameras)
    throw InputError("colmap and metashape exclude each other (one source of cameras)");
  if (metashape_depth && !metashape_cameras)
    throw InputError("metashape_depth needs the cameras it belongs to (metashape)");
  if (metashape_depth && coarse_depth)
    throw InputError("metashape_depth and coarse_mesh exclude each other (one coarse depth)");
  if (pixel_units && (projection == Projection::kPinhole || colmap_model || metashape_cameras))
    throw InputError(
        "pixel_units is for orthographic cameras of the stage (a pinhole camera, COLMAP's or "
        "Metashape's, has units of its own)");
}

std::string ImportSummary::BriefReport() const {
  return fmt::format("{} files: {} views of {}x{} px {}, {}", files.size(), views, width, height,
                     pixel_units ? std::string("in pixels (pixel size unknown)")
                                 : fmt::format("at {:.5g} µm/px", pixel_size_um),
                     !bse_images ? std::string("SE only")
                     : se_images ? fmt::format("{}-BSE and SE", ToString(detector))
                                 : fmt::format("{}-BSE", ToString(detector)));
}

nlohmann::json ImportSummary::ToJson() const {
  nlohmann::json report;
  report["format"] = "semfield-import/1";
  report["source"] = AsUtf8(source.string());
  report["views"] = views;
  report["detector"] = bse_images ? nlohmann::json(std::string(ToString(detector))) : nullptr;
  report["projection"] = std::string(ToString(projection));
  report["pixel_size_um"] = pixel_units ? nlohmann::json(nullptr) : nlohmann::json(pixel_size_um);
  report["scene_unit"] = pixel_units ? "px" : "µm";
  report["image_size"] = {width, height};
  report["bse_8bit_map"] = {{"lo", bse_lo}, {"hi", bse_hi}};
  report["se_8bit_map"] = {{"lo", se_lo}, {"hi", se_hi}};
  if (tilts) {
    const TiltEstimate& e = tilts->estimate;
    report["tilt_estimate"] = {{"tracks", e.tracks},
                               {"observations", e.observations},
                               {"outliers", e.outliers},
                               {"rms_px", e.rms_px},
                               {"axis_spread_px", e.axis_spread_px},
                               {"converged", e.converged},
                               {"anchors", tilts->anchors},
                               {"anchor_rms_deg", tilts->anchor_rms_deg}};
  }
  report["assumptions"] = nlohmann::json::array();
  for (const std::string& a : assumptions) report["assumptions"].push_back(AsUtf8(a));
  for (const ImportedFile& f : files) {
    const AcquisitionMetadata& m = f.metadata;
    nlohmann::json entry = {
        {"file", AsUtf8(f.path.filename().string())},
        {"vendor", f.vendor},
        {"view", f.view},
        {"channel", f.channel.Name()},
        {"tilt_deg", f.tilt_deg},
        {"rotation_deg", f.rotation_deg},
        {"pixel_size_um", f.pixel_size_um > 0 ? nlohmann::json(f.pixel_size_um) : nullptr},
        {"cropped_rows", f.cropped_rows},
        {"transposed", f.transposed},
        {"from_views_csv", f.from_table},
        {"bits", f.bits},
        {"detector", AsUtf8(m.detector)},
        {"acquired", AsUtf8(m.acquired)}};
    if (f.tilt_estimated) entry["tilt_estimated"] = true;
    if (m.working_distance_mm) entry["working_distance_mm"] = *m.working_distance_mm;
    if (m.voltage_kv) entry["voltage_kv"] = *m.voltage_kv;
    if (m.magnification) entry["magnification"] = *m.magnification;
    nlohmann::json fields = nlohmann::json::object();
    for (const auto& [key, value] : m.fields) fields[AsUtf8(key)] = AsUtf8(value);
    entry["metadata"] = std::move(fields);
    report["files"].push_back(std::move(entry));
  }
  return report;
}

Camera StageCamera(Projection projection, double tilt_deg, double rotation_deg, double pixel_um,
                   int width, int height, double working_distance_um) {
  const Eigen::Matrix3d R = SingleAxisStageRotation(tilt_deg, rotation_deg);
  Eigen::Matrix3d K = OrthographicIntrinsics(pixel_um, width, height);
  double distance = 2 * std::hypot(width, height) * pixel_um;  // clear of any specimen in view
  if (projection == Projection::kPinhole) {
    distance = working_distance_um;
    K(0, 0) = K(1, 1) = working_distance_um / pixel_um;
  }
  return Camera(projection, K, R, Eigen::Vector3d(0, 0, distance), width, height);
}

ImportSummary ImportAcquisition(const fs::path& folder, const ImportOptions& options,
                                const fs::path& output) {
  options.Check();
  if (!fs::is_directory(folder)) ThrowFileError(folder, "is not a folder of TIFF files");
  std::vector<std::string> outputs = DatasetEntries();
  outputs.push_back("import_report.json");
  CheckInputOutside(folder, output, outputs, "the folder of files it reads");
  std::vector<fs::path> paths;
  for (const auto& entry : fs::directory_iterator(folder)) {
    if (entry.is_regular_file() && FormatOfName(entry.path())) paths.push_back(entry.path());
  }
  std::sort(paths.begin(), paths.end(), [](const fs::path& a, const fs::path& b) {
    return NaturalLess(a.filename().string(), b.filename().string());
  });
  if (paths.empty())
    ThrowFileError(folder, "holds no images (.tif, .tiff, .png, .jpg, .jpeg or .bmp files)");
  const fs::path table_path = options.views_csv.value_or(folder / "views.csv");
  std::map<std::string, TableRow> table;
  if (options.views_csv || fs::exists(table_path)) table = ReadViewsTable(table_path);
  for (const auto& [file, row] : table)
    if (!fs::exists(folder / file))
      ThrowFileError(table_path,
                     fmt::format("line {}: {} is not in {}", row.line, file, folder.string()));

  ImportSummary summary;
  std::vector<LoadedFile> files;
  for (const fs::path& path : paths)
    files.push_back(LoadFile(path, table, table_path, options, summary.assumptions));
  if (!options.tilts_deg.empty()) {
    std::vector<std::string> named;  // the views the tilt series is for, in file-name order
    for (const LoadedFile& f : files)
      if (f.tilt_from_option && std::find(named.begin(), named.end(), f.group) == named.end())
        named.push_back(f.group);
    if (named.size() != options.tilts_deg.size())
      ThrowSettingError("tilt", fmt::format("gives {} tilts, but the files without a tilt in "
                                            "views.csv form {} views (by name without the "
                                            "channel token, from {})",
                                            options.tilts_deg.size(), named.size(),
                                            named.empty() ? "none" : named.front()));
    for (LoadedFile& f : files) {
      if (!f.tilt_from_option) continue;
      const auto v = std::find(named.begin(), named.end(), f.group) - named.begin();
      f.tilt = options.tilts_deg[static_cast<std::size_t>(v)];
      f.info.metadata.tilt_deg = f.tilt;
    }
  }
  SplitRepeatedPositions(files);

  // One pixel size and image size for the dataset.
  const LoadedFile& first = files.front();
  for (const LoadedFile& f : files) {
    if (std::abs(f.pixel - first.pixel) > 1e-6 * first.pixel)
      ThrowFileError(f.info.path,
                     fmt::format("pixel size {:.6g} µm, but {} has {:.6g} µm: one "
                                 "dataset needs one magnification",
                                 f.pixel, first.info.path.filename().string(), first.pixel));
    if (f.image.bits != first.image.bits)
      ThrowFileError(f.info.path, fmt::format("{}-bit, but {} is {}-bit: one dataset needs one bit "
                                              "depth (one 8-bit map for all)",
                                              f.image.bits, first.info.path.filename().string(),
                                              first.image.bits));
    if (f.image.width != first.image.width || f.image.height != first.image.height)
      ThrowFileError(f.info.path,
                     fmt::format("image is {}x{} (without the data bar), but {} is {}x{}",
                                 f.image.width, f.image.height, first.info.path.filename().string(),
                                 first.image.width, first.image.height));
  }
  int highest = 0;
  for (const LoadedFile& f : files) highest = std::max(highest, f.info.channel.segment);
  const DetectorType detector =
      options.detector.value_or(highest == 4 ? DetectorType::k4Q : DetectorType::k3Q);
  // No segment at all: an SE-only acquisition (a tilt series of the secondary-electron
  // detector), which coarse geometry and stereo work from.
  const bool se_only = highest == 0;
  if (se_only && options.detector)
    ThrowSettingError("detector", fmt::format("is {}, but no file of {} is a BSE segment (all are "
                                              "SE images)",
                                              ToString(*options.detector), folder.string()));
  if (se_only && !options.segment_azimuths_deg.empty())
    ThrowSettingError("azimuths", "are given, but no file of " + folder.string() +
                                      " is a BSE segment (all are SE images)");
  const int segments = se_only ? 0 : SegmentCount(detector);
  summary.bse_images = !se_only;

  // Views in the order of their first file.
  std::vector<std::string> order;
  std::map<std::string, std::vector<LoadedFile*>> groups;
  for (LoadedFile& f : files) {
    if (!groups.count(f.group)) order.push_back(f.group);
    groups[f.group].push_back(&f);
  }
  std::vector<const TiffImage*> bse_images, se_images;
  for (const LoadedFile& f : files)
    (f.info.channel.se ? se_images : bse_images).push_back(&f.image);
  const auto bse_range = Range(bse_images, true), se_range = Range(se_images, false);
  summary.bse_lo = bse_range.first;
  summary.bse_hi = bse_range.second;
  summary.se_lo = se_range.first;
  summary.se_hi = se_range.second;

  Dataset dataset;
  dataset.manifest.name = options.name.empty() ? folder.filename().string() : options.name;
  dataset.manifest.projection = options.projection;
  if (options.pixel_units) {
    dataset.manifest.scene_in_pixels = true;
    summary.assumptions.push_back(
        "pixel_units: lengths are in pixels of the images (px), the pixel size unknown; no "
        "output is in µm");
  } else {
    dataset.manifest.um_per_unit = 1.0;
    if (options.projection == Projection::kOrthographic)
      dataset.manifest.pixel_size_um = first.pixel;
  }
  if (first.working_distance_um)
    dataset.manifest.working_distance_mm = *first.working_distance_um / 1e3;
  if (std::any_of(bse_images.begin(), bse_images.end(),
                  [](const TiffImage* image) { return image->bits == 16; }))
    dataset.manifest.bse_intensity_scale = 65535.0 / (bse_range.second - bse_range.first);
  dataset.manifest.detector = detector;
  dataset.manifest.segment_azimuths_deg = options.segment_azimuths_deg.empty()
                                              ? DefaultSegmentAzimuthsDeg(detector)
                                              : options.segment_azimuths_deg;
  dataset.manifest.segment_azimuths_source =
      options.segment_azimuths_deg.empty() ? AzimuthSource::kDefault : AzimuthSource::kGiven;
  if (options.segment_azimuths_deg.empty() && !se_only)
    summary.assumptions.push_back(
        fmt::format("segment azimuths: the {} defaults of SPEC §1", ToString(detector)));
  dataset.manifest.specimen = options.specimen;
  for (std::size_t v = 0; v < order.size(); ++v) {
    const std::vector<LoadedFile*>& members = groups[order[v]];
    const LoadedFile& lead = *members.front();
    std::vector<const LoadedFile*> by_segment(segments + 1, nullptr);
    const LoadedFile* se = nullptr;
    for (LoadedFile* f : members) {
      f->info.view = static_cast<int>(v) + 1;
      if (std::abs(f->tilt - lead.tilt) > 1e-3 || std::abs(f->rotation - lead.rotation) > 1e-3)
        ThrowFileError(f->info.path,
                       fmt::format("in {} with {}, but at tilt {}°, rotation {}° against {}°, {}°",
                                   order[v], lead.info.path.filename().string(), f->tilt,
                                   f->rotation, lead.tilt, lead.rotation));
      const Channel c = f->info.channel;
      if (c.segment > segments)
        ThrowFileError(f->info.path,
                       fmt::format("is segment Q{}, but the detector is {} ({} segments)",
                                   c.segment, ToString(detector), segments));
      const LoadedFile*& slot = c.se ? se : by_segment[c.segment];
      if (slot)
        ThrowFileError(f->info.path,
                       fmt::format("{} of {} again (also {}): {}", c.Name(), order[v],
                                   slot->info.path.filename().string(),
                                   f->view_from_table ? "views.csv puts both in one view"
                                                      : "give views.csv a view column"));
      slot = f;
    }
    if (options.projection == Projection::kPinhole && !lead.working_distance_um)
      ThrowFileError(lead.info.path,
                     "no working distance in the metadata (a pinhole camera's distance); " +
                         SuggestedLine(lead.info.path, "working_distance_mm", "8.5"));
    View view{
        static_cast<int>(v) + 1,
        StageCamera(options.projection, lead.tilt, lead.rotation, first.pixel, first.image.width,
                    first.image.height, lead.working_distance_um.value_or(0)),
        {},
        {},
        {},
        std::nullopt};
    for (int q = 1; q <= segments; ++q) {
      if (!by_segment[q]) {
        ThrowFileError(lead.info.path,
                       fmt::format("{} has no Q{} image (a {} detector has {} segments; "
                                   "files of this view: {})",
                                   order[v], q, ToString(detector), segments, members.size()));
      }
      view.segments.push_back(To8Bit(by_segment[q]->image, bse_range));
    }
    if (se) view.se = To8Bit(se->image, se_range);
    summary.se_images |= se != nullptr;
    dataset.views.push_back(std::move(view));
  }

  if (options.estimate_tilts)
    summary.tilts =
        EstimateViewTilts(order, groups, options.projection, first, dataset, summary.assumptions);

  if (options.colmap_model)
    UseCalibratedCameras(ReadColmapModel(*options.colmap_model),
                         *options.colmap_model / "images.txt", order, groups, dataset, summary);
  if (options.metashape_cameras) {
    const std::map<std::string, CalibratedCamera> cameras =
        ReadMetashapeCameras(*options.metashape_cameras);
    const std::vector<MatchedCamera> matched =
        UseCalibratedCameras(cameras, *options.metashape_cameras, order, groups, dataset, summary);
    if (options.metashape_depth) UseDepthMaps(*options.metashape_depth, matched, dataset);
  }
  if (options.coarse_depth) options.coarse_depth(dataset);
  OutputFolder out(output, "import");
  const fs::path staging = out.StartStaged(outputs, options.overwrite);
  WriteDataset(dataset, staging);

  summary.views = static_cast<int>(dataset.views.size());
  summary.coarse_depth = dataset.HasCoarseDepth();
  summary.detector = detector;
  summary.pixel_size_um = options.pixel_units ? 0.0 : first.pixel;  // 0: unknown
  summary.pixel_units = options.pixel_units;
  summary.width = first.image.width;
  summary.height = first.image.height;
  summary.source = fs::absolute(folder);
  summary.projection = options.projection;
  for (const LoadedFile& f : files) {
    ImportedFile& info = summary.files.emplace_back(f.info);
    info.tilt_deg = f.tilt;
    info.rotation_deg = f.rotation;
    info.tilt_estimated = f.tilt_estimated;
    info.pixel_size_um = options.pixel_units ? 0.0 : f.pixel;  // 0: unknown
    info.bits = f.image.bits;
  }
  WriteTextAtomically(staging / "import_report.json", summary.ToJson().dump(2) + "\n");
  out.Commit();
  return summary;
}

}  // namespace semfield
