#pragma once
// The files a reconstruction writes into its output folder (SPEC §8; docs/reconstruction.md).
// Each is written under a temporary name and renamed into place, except the loss history,
// which grows by one row per step.
#include <array>
#include <filesystem>
#include <fstream>
#include <optional>
#include <string>
#include <vector>

#include "semfield/core/triangle_mesh.h"
#include "semfield/geometry/surface_support.h"
#include "semfield/io/dataset.h"
#include "semfield/io/mesh_io.h"
#include "semfield/pipeline/result_folder.h"
#include "semfield/train/model.h"
#include "semfield/train/trainer.h"

namespace semfield {

// loss_history.csv: one row per step of StepStats (the header and the row format live
// together in its .cpp). Opening for a resumed run keeps the rows before `first_step` and
// drops the rest, so that the history continues seamlessly.
class LossHistory {
 public:
  LossHistory(const std::filesystem::path& path, int first_step);
  void Append(const StepStats& step);
  void Flush();

 private:
  std::filesystem::path path_;
  std::ofstream out_;
};

// loss_history.csv back, by column name (step, loss, depth, ..., s, bse_kept); a cell that is
// no number is NaN. InputError naming the file when it cannot be opened.
struct LossHistoryTable {
  std::vector<std::string> columns;
  std::vector<std::vector<double>> rows;

  std::vector<double> Column(const std::string& name) const;  // empty if there is none
};
LossHistoryTable ReadLossHistory(const std::filesystem::path& path);

// A surface (scene units) as the mesh files keep it (extract.keep): its support by the
// dataset's views, and with SurfaceKeep::kSupported only its supported triangles.
struct KeptSurface {
  TriangleMesh mesh;
  SurfaceSupport support;
  // Per vertex: its depth in its best view (SurfaceSupport::best_view) less the coarse depth
  // of that pixel, in µm (scene units without a µm scale), positive behind the coarse
  // surface: how far the field moved off its start there. NaN where no view sees the vertex
  // or that view has no coarse depth there.
  std::vector<float> coarse_offset_um;
};
KeptSurface KeepSurface(TriangleMesh mesh, const Dataset& dataset, SurfaceKeep keep);
// The support as PLY vertex properties: `support` (views that see the vertex first within the
// BSE model's range), `incidence_deg` (the best of any view that sees it first; −1: none),
// `supported` (1 or 0) and `coarse_offset_um`.
std::vector<VertexProperty> SupportProperties(const KeptSurface& surface);

// ResultFolder::MeshFiles: mesh.ply and mesh.obj in scene units; mesh_um.ply, mesh_um.obj and
// mesh_um.stl when µm per scene unit is known (MeshLab, ParaView, CAD and printing tools).
// The PLY files carry `properties` (SupportProperties) per vertex.
void WriteMeshes(const TriangleMesh& mesh, std::optional<double> um_per_unit,
                 const std::filesystem::path& folder,
                 const std::vector<VertexProperty>& properties = {});

// bse_parameters.json (Φ̂ and the segment azimuths) and bse_curves.csv (F_i(θ, φ_i; Φ̂) for
// θ = 0…59°).
void WriteBseOutputs(const Model& model, const ResultFolder& result);

// bse_parameters.json back; `azimuths_deg` (optional) receives its segment azimuths. Also
// reads a simulated dataset's truth/bse_parameters.json (Φ̄), which has the same keys.
// InputError naming the file for a missing or malformed file or parameters that fail
// BseParameters::Check.
BseParameters ReadBseParameters(const std::filesystem::path& path,
                                std::vector<double>* azimuths_deg = nullptr);

// A simulated view's truth (truth/NNN.npz, sim/simulate.h): its z-depth and world normals.
struct TruthViewSurface {
  FloatImage z_depth;
  std::array<FloatImage, 3> normal;
};
TruthViewSurface ReadTruthViewSurface(const std::filesystem::path& path);

// views/NNN.npz (the maps as arrays) and NNN_*.png (as pictures) of one view.
void WriteViewMaps(const ViewMaps& maps, const ResultFolder& result);
// A views/NNN.npz back (InputError naming the file for missing or misshapen arrays).
ViewMaps ReadViewMaps(const std::filesystem::path& path, int index);

}  // namespace semfield
