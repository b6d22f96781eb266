#pragma once
// The report's HTML page (internal to the report module): what report.cpp gathers, and the
// writer that lays it out with the embedded viewer.
#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "semfield/core/triangle_mesh.h"

namespace semfield::report_detail {

struct Figure {
  std::filesystem::path file;  // a PNG in the report folder
  std::string title, caption;
};

struct PageContent {
  std::string title;
  nlohmann::json dataset;  // a summary of the dataset (views, size, detector, scale)
  nlohmann::json run;      // run.json, or null
  nlohmann::json metrics;  // [{"name", "metrics"}]: this result's and the compared ones'
  nlohmann::json detector;  // {"learned": …, "truth": …}: Φ̂ and Φ̄ as in bse_parameters.json
  std::string settings;     // config.yaml as written
  std::vector<Figure> figures;
  std::vector<std::string> notes;  // what could not be drawn, and why
  TriangleMesh viewer_mesh;        // coarsened, in `viewer_unit`
  std::string viewer_unit;
};

// Self-contained: the figures as data URIs, the mesh as base64, the viewer script inline.
void WriteReportPage(const std::filesystem::path& path, const PageContent& content);

}  // namespace semfield::report_detail
