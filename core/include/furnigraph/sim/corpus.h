// The furniture corpus: Sweet Home 3D catalogs (`.sh3f` zip archives of the Debian package
// sweethome3d-furniture) read in place, the committed table that maps their entries to the six
// classes or `distractor` with a fixed tune/validation split (resources/corpus/pieces.tsv), and
// the entries reserved for an independent evaluation, which are never read.
#pragma once

#include <map>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "furnigraph/sim/furniture.h"

namespace fg::sim {

/// Where Debian's sweethome3d-furniture puts its catalogs.
constexpr const char* kDefaultCatalogDir = "/usr/share/sweethome3d/furniture";

/// One entry of the corpus table.
struct CorpusPiece {
  std::string catalog;  ///< archive name without `.sh3f`: "BlendSwap-CC-0", "Scopia", ...
  int index = 0;        ///< the N of `name#N` in the catalog's PluginFurnitureCatalog.properties
  std::string name;     ///< the catalog's name ("Coffee table")
  std::string cls;      ///< one of the six class names, or "distractor"
  std::string split;    ///< "tune" or "validation"
  Eigen::Vector3f size_cm = Eigen::Vector3f::Zero();  ///< width, depth, height as the catalog gives them
  std::string category;                               ///< the catalog's category ("Living room")
  std::string id() const { return catalog + "#" + std::to_string(index); }
};

/// An entry kept for an independent evaluation.
struct ReservedEntry {
  const char* catalog;
  int index;
  const char* name;
};

/// The reserved entries (the same list as resources/corpus/reserved.tsv, compiled in so that no
/// edited file can lift the refusal).
const std::vector<ReservedEntry>& reservedEntries();
bool isReserved(const std::string& catalog, int index);

/// Reads the corpus table. InputError naming the file for a malformed row, a row of a reserved
/// entry, a duplicate, a class or split outside the allowed names.
std::vector<CorpusPiece> readCorpusTable(const std::string& path);

/// The split rule, decided once: within each class, entries ordered by the FNV-1a hash of
/// `id()` (ties by id); the first round(0.6 n) are tune (at least one of each split when n > 1).
/// readCorpusTable's rows carry the result; tests check that the table agrees with the rule.
std::map<std::string, std::string> splitByRule(const std::vector<CorpusPiece>& pieces);
std::uint32_t fnv1a(const std::string& text);

/// A catalog entry as its archive describes it.
struct CatalogRecord {
  int index = 0;
  std::string name, category, model;  ///< model: the OBJ's path inside the archive
  Eigen::Vector3f size_cm = Eigen::Vector3f::Zero();
  float elevation_cm = 0.0f;
  Eigen::Matrix3f model_rotation = Eigen::Matrix3f::Identity();  ///< applied to the OBJ before sizing
  bool door_or_window = false;
};

/// Reads `catalog_dir/CATALOG.sh3f`'s PluginFurnitureCatalog.properties (ISO-8859-1 with \uXXXX
/// escapes, as Java writes it; names come out as UTF-8). Reserved entries are left out unread.
std::map<int, CatalogRecord> readCatalogArchive(const std::string& catalog_dir, const std::string& catalog);

/// The mesh of one corpus entry, read from its archive, turned by its modelRotation, scaled to
/// its catalog size and set in the simulator's frame (base centre at the origin, z up, front
/// towards -y). Refuses a reserved entry before opening anything; InputError when the archive
/// is missing (naming the Debian package) or the entry differs from the table's (name, size).
FurnitureModel loadCorpusFurniture(const std::string& catalog_dir, const CorpusPiece& piece);

}  // namespace fg::sim
