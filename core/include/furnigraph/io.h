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
/// loadDepthImage on the depth PNG's bytes (`source` names them); the colour image, if any, is read from `color_path`.
Cloud parseDepthImage(const std::string& bytes, const std::string& source, const DepthIntrinsics& intrinsics = {},
                      const std::string& color_path = {}, const LoadOptions& options = {});
/// InputError(source, geometryProblem(cloud)) when the cloud is of no use to the method (one spot,
/// line or plane; millimetres; far outliers). Every command and the GUI's open paths call it after
/// loading; estimateLevel calls it too.
void requireUsableGeometry(const Cloud& cloud, const std::string& source);
/// Loads by extension; depth images use `intrinsics`.
Cloud loadCloud(const std::string& path, const LoadOptions& options = {}, const DepthIntrinsics& intrinsics = {});

/// Where an output may be written (docs/RELIABILITY.md "Never lose work"). checkOutputPath refuses
/// (InputError) what cannot be written as asked: an existing file or symbolic link without
/// `overwrite`; a folder, a device, a FIFO or a socket even with it; a symbolic link to nothing; a file
/// given to protectInput(). With `overwrite`, a symbolic link to a regular file is followed (the link
/// stays, the file it names is replaced). OutputError when the path cannot be looked at.
struct OutputTarget {
  std::string path;     ///< the file to write (a symbolic link resolved)
  bool exists = false;  ///< a regular file that will be replaced
  unsigned mode = 0;    ///< its permission bits, which the new file keeps
};
OutputTarget checkOutputPath(const std::string& path, bool overwrite);

/// Marks a file as an input of this run: no output may replace it, --force or not (an author run
/// whose model cloud NAME.pcd is one of its own views). Files that do not exist are ignored.
void protectInput(const std::string& path);

/// Files written together, all or none: add() checks the target (checkOutputPath) and writes the
/// file at once to a new temporary file beside it (created exclusively, flushed and synced; the name
/// fits NAME_MAX); commit() puts them all in place. A target that did not exist is put in place only
/// if it still does not (renameat2 RENAME_NOREPLACE): a file another program made meanwhile is never
/// replaced. When anything fails before commit(), or the set is destroyed without it, no target has
/// been touched and every temporary file is removed; when commit() fails, the new files it had put in
/// place are removed again (a file it had replaced with `overwrite` stays replaced). A signal that
/// ends the process waits for a commit in progress (removeUnfinishedOutputs).
class OutputSet {
 public:
  OutputSet() = default;
  OutputSet(const OutputSet&) = delete;
  OutputSet& operator=(const OutputSet&) = delete;
  ~OutputSet();
  /// InputError when checkOutputPath refuses `path` or it is already in the set; OutputError when writing fails.
  void add(const std::string& path, bool overwrite, const std::function<void(std::ostream&)>& write);
  /// Puts every file in place (in the order added). InputError when a target was made meanwhile,
  /// OutputError when a rename fails; then the files this set had already put in place are removed.
  void commit();
  bool empty() const { return entries_.empty(); }

 private:
  struct Entry {
    std::string shown, target, tmp;
    bool overwrite = false;
  };
  std::vector<Entry> entries_;
};

/// An output folder: made when missing (every missing level), and removed again unless keep() is
/// called, so that a command that fails leaves no folder it made. Only empty folders are removed:
/// files another program put there meanwhile stay. Declare it before the OutputSet that writes into
/// it: the set's temporaries are removed first, then the folder.
class OutputFolder {
 public:
  explicit OutputFolder(const std::string& path);
  OutputFolder(const OutputFolder&) = delete;
  OutputFolder& operator=(const OutputFolder&) = delete;
  ~OutputFolder();
  void keep();

 private:
  void removeMade() noexcept;
  std::vector<std::string> made_;
};

/// Removes the temporary files of every OutputSet not yet committed and the folders OutputFolder made
/// that are empty and hold no committed output: what an interrupted run leaves
/// (furnigraph-cli calls it on SIGINT, SIGTERM and SIGHUP, then exits with 130). Safe to call from
/// any thread; waits for a commit in progress, and leaves the lock taken, so nothing is made after
/// it: call it only right before the process exits. Returns whether a commit of this process had put
/// outputs in place.
bool removeUnfinishedOutputs() noexcept;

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
