#pragma once
// What a person opens after a reconstruction (docs/outputs.md): figures as PNG and one
// self-contained HTML page, OUT/report/index.html, that shows them with an interactive 3D
// viewer of the mesh, the metrics when a simulated dataset's truth is known, the learned
// detector model, and the run's settings and timings. Written from the files the run left
// in OUT (docs/reconstruction.md), so `semfield report OUT` redraws it at any time.
#include <cstddef>
#include <filesystem>
#include <string>
#include <vector>

#include "semfield/io/dataset.h"
#include "semfield/pipeline/result_folder.h"

namespace semfield {

struct ReportOptions {
  // 1-based views drawn one by one (observed and predicted BSE, ψ̂, mask, depth, normals);
  // empty: the view looking most nearly straight down.
  std::vector<int> views;
  int render_width = 720;  // px of each shaded rendering (4:3)
  // The page's 3D viewer shows the mesh coarsened to at most this many triangles (vertex
  // clustering), which keeps the page a few MB and smooth to turn.
  std::size_t viewer_triangles = 300000;
  // Other results of the same dataset (a baseline's folder) whose metrics.json the page
  // tabulates beside this one's, e.g. the coarse geometry's TSDF fusion.
  std::vector<std::filesystem::path> compare;

  void Check(const Dataset& dataset) const;  // InputError naming the setting
};

struct ReportSummary {
  std::filesystem::path page;                  // OUT/report/index.html
  std::vector<std::filesystem::path> figures;  // the PNGs, in the page's order
};

// Reads the opened result's mesh.ply (scene units), loss_history.csv, bse_parameters.json,
// views/NNN.npz, config.yaml, run.json and metrics.json where they exist (a figure whose
// inputs are missing is left out, saying so), and writes its report/. InputError naming the
// file for a missing mesh or a corrupt input.
ReportSummary WriteReport(const ResultFolder& result, const ReportOptions& options = {});
// The same for the files of `result` made from `dataset` (its images and cameras), not
// checked against each other.
ReportSummary WriteReport(const std::filesystem::path& result, const Dataset& dataset,
                          const ReportOptions& options = {});

// The (1-based) view looking most nearly straight down, the top view of height maps.
int StraightDownView(const Dataset& dataset);

}  // namespace semfield
