#pragma once
// Procedural specimens like the paper's (SPEC §1, §9), as triangle meshes in µm resting on
// the substrate plane z = 0 (+z up). Each is a union of closed, outward-oriented surfaces;
// parts may overlap each other and reach slightly below z = 0 (into the substrate), which
// ray casting and the coarse geometry's inside test handle.
#include <cstdint>
#include <string_view>

#include <Eigen/Geometry>

#include "semfield/core/enum_names.h"
#include "semfield/core/triangle_mesh.h"
#include "semfield/io/manifest.h"

namespace semfield {

enum class ProceduralSpecimen {
  kTerrace,   // TPL print: a dome built from 0.5 µm layers (terraces), ~60 µm across
  kWoodpile,  // TPL woodpile lattice in a walled frame: overhangs, deep self-shadowing, ~48 µm
  kPollen,    // pollen grain: sphere (~40 µm) with dense spines and reticulate ridges
  kSiC,       // faceted SiC particle (~45 µm) with curved fracture steps on some facets
  // A Vickers hardness imprint (a square pyramid pit, faces 22° from the surface) in a pad
  // with 20° sides, ~80 µm: every face within the BSE model's range (θ < 60°), no shadows;
  // what single-view photometric stereo must get right, a pit as well as a rise.
  kIndent,
  // Shapes that test thin, interlaced and overhanging structure (prints, TPL defaults):
  kKnot,      // a trefoil knot of a 3.5 µm tube, strands crossing over each other, ~50 µm
  kMushroom,  // a domed cap 28 µm across on a thin stem: an overhang no view sees under
  kBridge,    // a deck on two piers with an open span under it
  kWall,      // two walls 1.2 µm thin, 14 µm tall, in an L
  kPlate,     // a plate on four legs with a square hole through it
};

template <>
struct EnumNames<ProceduralSpecimen> {
  static constexpr std::string_view kWhat = "specimen";
  static constexpr EnumName<ProceduralSpecimen> kNames[] = {
      {ProceduralSpecimen::kTerrace, "terrace"},   {ProceduralSpecimen::kWoodpile, "woodpile"},
      {ProceduralSpecimen::kPollen, "pollen"},     {ProceduralSpecimen::kSiC, "sic"},
      {ProceduralSpecimen::kIndent, "indent"},     {ProceduralSpecimen::kKnot, "knot"},
      {ProceduralSpecimen::kMushroom, "mushroom"}, {ProceduralSpecimen::kBridge, "bridge"},
      {ProceduralSpecimen::kWall, "wall"},         {ProceduralSpecimen::kPlate, "plate"}};
};
SpecimenClass ClassOf(ProceduralSpecimen specimen);  // picks the loss defaults (SPEC §7)

struct SpecimenOptions {
  double scale = 1.0;            // multiplies every length of the built-in design
  double layer_height_um = 0.5;  // terrace: TPL layer step
  int sphere_subdivisions = 7;   // pollen, SiC: icosphere level (7: ~0.19 µm edges at 40 µm)
  int azimuth_segments = 512;    // terrace: segments around the axis
  std::uint64_t seed = 1;        // spine, ridge and facet placement

  void Check(std::string_view prefix = {}) const;  // InputError naming the setting
};

TriangleMesh MakeSpecimen(ProceduralSpecimen specimen, const SpecimenOptions& options);

// A mesh file's specimen placed on the substrate: converted to µm (um_per_mesh_unit),
// centred on the z axis and lowered so that its lowest point lies just below z = 0 (so that
// no face coincides with the substrate plane). InputError if the result is implausibly
// small or large for an SEM specimen (0.05 µm … 5 mm): the usual sign of a wrong unit.
TriangleMesh PlaceOnSubstrate(TriangleMesh mesh, double um_per_mesh_unit, const std::string& what);

// The visible part's bounds (z clamped to the substrate) and its centre: the stage's
// rotation centre, which the compucentric stage keeps in the image centre.
Eigen::AlignedBox3d SpecimenBounds(const TriangleMesh& specimen);

}  // namespace semfield
