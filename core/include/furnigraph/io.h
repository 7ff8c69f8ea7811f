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
/// Loads by extension; depth images use `intrinsics`.
Cloud loadCloud(const std::string& path, const LoadOptions& options = {}, const DepthIntrinsics& intrinsics = {});

struct SaveOptions {
  bool overwrite = false;  ///< replace an existing file (else InputError "exists")
  PcdEncoding pcd_encoding = PcdEncoding::Binary;
  bool ply_binary = true;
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
