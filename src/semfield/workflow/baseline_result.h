#pragma once
// `semfield baseline` as one call: a non-neural baseline of SPEC §11 (docs/baselines.md)
// written as a result folder (ResultFolder) that eval, report, heightmap and profile read
// like a reconstruction's: mesh.ply, mesh_um.ply (and .obj, .stl), dataset.json, and
// baseline.json with the settings and timings.
#include <filesystem>
#include <optional>
#include <string>

#include <nlohmann/json_fwd.hpp>

#include "semfield/baseline/photometric_stereo.h"
#include "semfield/baseline/se_shading.h"
#include "semfield/baseline/tsdf_fusion.h"
#include "semfield/core/enum_names.h"

namespace semfield {

enum class BaselineMethod {
  kTsdf,         // coarse geometry alone: the depth maps fused into a TSDF and meshed
  kPhotometric,  // single-view BSE photometric stereo (baseline/photometric_stereo.h)
  kSeShading,    // kTsdf's mesh refined by the SE images' shading (baseline/se_shading.h)
};
template <>
struct EnumNames<BaselineMethod> {
  static constexpr std::string_view kWhat = "baseline";
  static constexpr EnumName<BaselineMethod> kNames[] = {
      {BaselineMethod::kTsdf, "tsdf"},
      {BaselineMethod::kPhotometric, "photometric"},
      {BaselineMethod::kSeShading, "se-shading"}};
};

struct BaselineOptions {
  BaselineMethod method = BaselineMethod::kTsdf;
  TsdfOptions tsdf;                      // for kTsdf and kSeShading
  SeShadingOptions se_shading;           // for kSeShading
  PhotometricStereoOptions photometric;  // for kPhotometric
  // For kPhotometric: the detector model of an earlier reconstruction of the same detector
  // (its bse_parameters.json) instead of the image's own calibration; empty: none.
  std::filesystem::path calibration;
  bool overwrite = false;  // the output folder contract of docs/reliability.md

  void Check() const;  // InputError naming the setting (tsdf.voxel_size, photometric.view, ...)
};

struct BaselineSummary {
  BaselineOptions options;
  std::filesystem::path dataset, output;  // absolute
  int views = 0, segments = 0;
  std::size_t vertices = 0, triangles = 0;
  std::optional<double> um_per_unit;
  std::string length_unit;        // of mesh.ply: LengthUnit of the dataset (µm, px, scene units)
  std::optional<TsdfStats> tsdf;  // what the fusion used and found
  std::optional<SeShadingStats> se_shading;            // what the SE refinement learned
  std::optional<PhotometricStereoResult> photometric;  // its numbers (the mesh moved out)
  double seconds_reading = 0, seconds_writing = 0, seconds = 0;

  nlohmann::json ToJson() const;  // baseline.json
  std::string BriefReport() const;
};

// InputError naming the file or setting: an unreadable dataset, no surface, another
// command's folder without `overwrite`.
BaselineSummary RunBaseline(const std::filesystem::path& dataset,
                            const std::filesystem::path& output, const BaselineOptions& options);

}  // namespace semfield
