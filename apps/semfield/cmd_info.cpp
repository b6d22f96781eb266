// `semfield info DATASET`: validate a dataset and print what it holds (SPEC §2, §3).
#include <algorithm>
#include <cstdio>

#include <fmt/format.h>

#include "commands.h"
#include "semfield/io/dataset.h"
#include "semfield/io/dataset_report.h"

namespace semfield::cli {
namespace {

int RunInfo(const std::string& path) {
  const Dataset dataset = ReadDataset(path);
  const DatasetReport report = InspectDataset(dataset);
  const Manifest& m = dataset.manifest;
  fmt::print("dataset      {}{}\n", path, m.name.empty() ? "" : "  (" + m.name + ")");
  if (dataset.HasBse()) {
    fmt::print("views        {} ({} with BSE, {} depth-only)\n", dataset.views.size(),
               report.bse_views, dataset.views.size() - report.bse_views);
  } else {
    const auto se = std::count_if(dataset.views.begin(), dataset.views.end(),
                                  [](const View& v) { return v.se.has_value(); });
    fmt::print("views        {} ({} with an SE image; SE only: no BSE segments)\n",
               dataset.views.size(), se);
  }
  fmt::print("image size   {} x {} px\n", dataset.Width(), dataset.Height());
  fmt::print("projection   {}", ToString(m.projection));
  if (m.projection == Projection::kOrthographic)
    fmt::print(", pixel {:.6g} scene units", dataset.views.front().camera.PixelSizeX());
  if (m.pixel_size_um) fmt::print(" = {:.6g} µm", *m.pixel_size_um);
  fmt::print("\n");
  fmt::print("scale        {}\n",
             m.um_per_unit       ? fmt::format("{:.6g} µm per scene unit", *m.um_per_unit)
             : m.scene_in_pixels ? std::string("a scene unit is a pixel (px); the pixel size is "
                                               "unknown")
                                 : std::string("unknown"));
  if (!dataset.HasBse()) {
    fmt::print("detector     none (an SE-only acquisition)\n");
  } else {
    fmt::print("detector     {}-BSE, segment azimuths", ToString(m.detector));
    for (size_t q = 0; q < m.segment_azimuths_deg.size(); ++q) {
      fmt::print(" Q{}={:.4g}°", q + 1, m.segment_azimuths_deg[q]);
      if (q < m.segment_azimuths_sigma_deg.size())
        fmt::print(" ± {:.2g}°", m.segment_azimuths_sigma_deg[q]);
    }
    switch (m.segment_azimuths_source) {
      case AzimuthSource::kGiven:
        fmt::print(" (given)\n");
        break;
      case AzimuthSource::kDefault:
        fmt::print(" (SPEC §1 defaults, assumed: semfield coarse estimates them)\n");
        break;
      case AzimuthSource::kEstimated:
        fmt::print(" (estimated from the images)\n");
        break;
    }
  }
  if (const auto& g = m.detector_guess)
    fmt::print("detector guess c {:.3f}, d {:.3f}, e {:.3f} (Φ starts here)\n",
               fmt::join(g->c, " "), fmt::join(g->d, " "), fmt::join(g->e, " "));
  fmt::print("specimen     {}\n", ToString(m.specimen));
  fmt::print("SE images    {}\n", m.se_images ? "yes" : "no");
  fmt::print("truth        {}\n", m.truth ? *m.truth : "none");
  if (report.scene_box) {
    const SceneBox& b = *report.scene_box;
    fmt::print("scene box    [{:.4g}, {:.4g}] x [{:.4g}, {:.4g}] x [{:.4g}, {:.4g}] ({})\n",
               b.lo.x(), b.hi.x(), b.lo.y(), b.hi.y(), b.lo.z(), b.hi.z(),
               report.scene_box_from_manifest ? "from scene.yaml" : "from coarse depth");
  } else {
    fmt::print("scene box    unknown (no coarse depth yet)\n");
  }
  fmt::print("\nview  BSE  SE  tilt°   depth%  conf   clipped%\n");
  for (const ViewReport& v : report.views) {
    fmt::print("{:03d}   {:3}  {:2}  {:5.1f}  {:6.1f}  {:.3f}  {:6.2f}\n", v.index,
               v.has_bse ? "yes" : "no", v.has_se ? "y" : "n", v.tilt_deg, 100 * v.depth_coverage,
               v.mean_confidence, 100 * v.saturated_fraction);
  }
  if (report.warnings.empty()) {
    fmt::print("\nnothing suspicious\n");
  } else {
    fmt::print("\n{} warning(s):\n", report.warnings.size());
    for (const std::string& w : report.warnings) fmt::print("  - {}\n", w);
  }
  return 0;
}

}  // namespace

Command AddInfoCommand(CLI::App& app) {
  auto path = std::make_shared<std::string>();
  CLI::App* cmd = app.add_subcommand("info", "Validate a dataset and print what it holds");
  cmd->add_option("dataset", *path, "Dataset folder (camera/, Q1..Q4/, optional scene.yaml)")
      ->required();
  return {cmd, [path] { return RunInfo(*path); }};
}

}  // namespace semfield::cli
