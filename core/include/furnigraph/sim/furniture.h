// The furniture library of the simulator: the thesis' six classes (§5.3) as parametric models,
// and real meshes with their catalog sizes. Every model stands on the floor (z = 0) at the
// origin, faces -y (its front), and lists its parts with the component type each should give.
#pragma once

#include <random>
#include <string>
#include <vector>

#include "furnigraph/sim/mesh.h"

namespace fg::sim {

enum class FurnitureClass { DiningTable, Chair, Couch, CenterTable, Bed, ChestOfDrawers };
constexpr int kFurnitureClassCount = 6;

const char* className(FurnitureClass c);  ///< "dining_table", "chair", ...
bool parseClassName(const std::string& name, FurnitureClass& out);
std::vector<std::string> classNames();

/// A part of a piece of furniture, in its local frame, and the geometric component it should
/// produce (ground truth for the extraction and the graphs).
struct Part {
  std::string name;         ///< "top", "leg_0", "backrest", "front", ...
  std::string component;    ///< "horizontal", "vertical", "leg", or "" (no component expected)
  Eigen::AlignedBox3f box;  ///< local axis-aligned bounds of the part
};

struct FurnitureModel {
  std::string cls;       ///< class name ("chair", ...) or "distractor:<what>"
  std::string instance;  ///< e.g. "chair_parametric", "chair2_mesh"
  TriangleMesh mesh;     ///< local frame: base centre at the origin, z up, front towards -y
  std::vector<Part> parts;
  Eigen::Vector3f size = Eigen::Vector3f::Zero();  ///< extent along x, y, z
  /// Height of the main horizontal surface (table top, seat, mattress, chest top).
  float main_height = 0.0f;
  /// The corpus split of the piece's design: "tune" or "validation" (resources/corpus/README.md).
  /// Parametric pieces and the bundled meshes are tune.
  std::string split = "tune";
};

/// A parametric model with dimensions drawn from realistic ranges (`rng`), or, when `rng` is null,
/// every dimension at `quantile` of its range (0 = the smallest piece, 0.5 = the middle of every
/// range, 1 = the largest). Ranges: table top 0.72-0.78 m, chair seat 0.42-0.48 m, couch seat
/// 0.40-0.48 m, centre table 0.35-0.50 m, mattress 0.45-0.65 m, chest of drawers 0.70-1.20 m.
FurnitureModel makeFurniture(FurnitureClass cls, std::mt19937* rng = nullptr, float quantile = 0.5f);

/// A real mesh from the bundled Sweet Home 3D catalog (resources/meshes): `name` is the model
/// name of catalog_dimensions.tsv ("chair2", "sofa", "bookcase", ...). Its class is the catalog's
/// mapping to the six classes, or "distractor:<name>" for furniture outside them.
FurnitureModel loadCatalogFurniture(const std::string& mesh_dir, const std::string& name);

/// A piece from a mesh in the simulator's frame (base centre at the origin, front towards -y):
/// its size, and as parts the whole mesh and its main surface seen from above (the H component
/// of largest area), which gives `main_height`.
FurnitureModel meshFurniture(TriangleMesh mesh, const std::string& cls, const std::string& instance);

/// The catalog models and their classes ("" = distractor).
struct CatalogEntry {
  std::string name;
  std::string cls;
  Eigen::Vector3f size_cm;  ///< width (x), depth (z), height (y) as in the catalog
};
std::vector<CatalogEntry> readCatalog(const std::string& mesh_dir);

}  // namespace fg::sim
