// Reading and writing point clouds: PCD (ascii, binary, binary_compressed), PLY (ascii and
// binary), and depth images (16-bit PNG, TUM convention). All readers validate the whole file
// before they allocate for its points, and throw InputError naming the file and the problem.
// All writers are atomic (temporary file in the same folder, flush, rename) and never replace an
// existing file unless asked to.
#pragma once

#include <cstddef>
#include <functional>
#include <iosfwd>
#include <string>
#include <vector>

#include "furnigraph/cloud.h"

namespace fg {

struct LoadOptions {
  /// Clouds with more points are refused before anything is allocated for them (docs/RELIABILITY.md).
  std::size_t max_points = 20'000'000;
  /// Fewer finite points than this is refused: nothing of the method works on so few.
  std::size_t min_finite_points = 3;
};

/// Pinhole intrinsics and depth scale of a depth image (defaults: Kinect v1 / TUM RGB-D).
struct DepthIntrinsics {
  double fx = 525.0;            ///< [px] focal length x
  double fy = 525.0;            ///< [px] focal length y
  double cx = 319.5;            ///< [px] principal point x
  double cy = 239.5;            ///< [px] principal point y
  double depth_scale = 5000.0;  ///< [units per metre] TUM: 5000, raw Kinect mm: 1000
  double max_depth = 10.0;      ///< [m] farther readings are treated as missing
};

enum class PcdEncoding { Ascii, Binary, BinaryCompressed };

/// The file kinds loadCloud() knows, by extension (.pcd, .ply, .png).
enum class CloudFormat { Pcd, Ply, DepthImage };
CloudFormat formatFromPath(const std::string& path);  ///< throws InputError for unknown extensions

Cloud loadPcd(const std::string& path, const LoadOptions& options = {});
Cloud loadPly(const std::string& path, const LoadOptions& options = {});
/// `color_path` may be empty; when given it must have the depth image's size.
Cloud loadDepthImage(const std::string& depth_path, const DepthIntrinsics& intrinsics = {},
                     const std::string& color_path = {}, const LoadOptions& options = {});
/// The readers' parsers, on bytes already in memory (`source` names them in messages). The same
/// checks as loadPcd/loadPly, which are readWholeFile + these; the fuzz targets call them directly.
Cloud parsePcd(const std::string& bytes, const std::string& source, const LoadOptions& options = {});
Cloud parsePly(const std::string& bytes, const std::string& source, const LoadOptions& options = {});
/// InputError(source, geometryProblem(cloud)) when the cloud is of no use to the method (one spot,
/// line or plane; millimetres; far outliers). Every command and the GUI's open paths call it after
/// loading; estimateLevel calls it too.
void requireUsableGeometry(const Cloud& cloud, const std::string& source);
/// Loads by extension; depth images use `intrinsics`.
Cloud loadCloud(const std::string& path, const LoadOptions& options = {}, const DepthIntrinsics& intrinsics = {});

/// Files written together, all or none (docs/RELIABILITY.md "Never lose work"): add() writes each to a
/// temporary file beside its target at once (flushed and synced; an existing target is refused unless
/// `overwrite`), commit() renames them all into place. When anything fails before commit(), or the set
/// is destroyed without it, no target has been touched and every temporary file is removed.
class OutputSet {
 public:
  OutputSet() = default;
  OutputSet(const OutputSet&) = delete;
  OutputSet& operator=(const OutputSet&) = delete;
  ~OutputSet();
  /// InputError when `path` exists and !overwrite, or is already in the set; OutputError when writing fails.
  void add(const std::string& path, bool overwrite, const std::function<void(std::ostream&)>& write);
  /// Renames every file into place (in the order added). OutputError when a rename fails.
  void commit();
  bool empty() const { return entries_.empty(); }

 private:
  struct Entry {
    std::string target, tmp;
  };
  std::vector<Entry> entries_;
};

struct SaveOptions {
  bool overwrite = false;  ///< replace an existing file (else InputError "exists")
  PcdEncoding pcd_encoding = PcdEncoding::Binary;
  bool ply_binary = true;
  /// When set, the file joins this set (written now, put in place by its commit()) instead of being
  /// put in place at once.
  OutputSet* output_set = nullptr;
};

void savePcd(const Cloud& cloud, const std::string& path, const SaveOptions& options = {});
void savePly(const Cloud& cloud, const std::string& path, const SaveOptions& options = {});
/// Saves by extension (.pcd or .ply).
void saveCloud(const Cloud& cloud, const std::string& path, const SaveOptions& options = {});

/// Writes a file atomically: `write` fills a stream that goes to a temporary file beside `path`,
/// which is flushed, synced and renamed over `path` only when everything succeeded. Throws
/// InputError when `path` exists and !overwrite, OutputError when writing fails (nothing is left).
void writeFileAtomically(const std::string& path, bool overwrite, const std::function<void(std::ostream&)>& write);

}  // namespace fg
