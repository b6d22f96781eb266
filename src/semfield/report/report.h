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

// Reads OUT/mesh.ply (scene units), loss_history.csv, bse_parameters.json, views/NNN.npz,
// config.yaml, run.json and metrics.json where they exist (a figure whose inputs are
// missing is left out, saying so), and writes OUT/report/. `dataset` is the one the result
// was made from (its images and cameras). InputError naming the file for a missing mesh
// or a corrupt input.
ReportSummary WriteReport(const std::filesystem::path& result, const Dataset& dataset,
                          const ReportOptions& options = {});

// The view looking most nearly straight down (0-based), the top view of height maps.
int TopViewIndex(const Dataset& dataset);

}  // namespace semfield
