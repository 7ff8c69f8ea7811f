#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>

#include "furnigraph/error.h"
#include "furnigraph/io.h"
#include "io_detail.h"

namespace fs = std::filesystem;

namespace fg {
namespace detail {

namespace {

std::uintmax_t checkedSize(const std::string& path) {
  std::error_code ec;
  const auto st = fs::status(path, ec);
  if (ec || !fs::exists(st)) throw InputError(path, "no such file");
  if (fs::is_directory(st)) throw InputError(path, "is a directory, not a file");
  if (!fs::is_regular_file(st)) throw InputError(path, "is not a regular file");
  const auto size = fs::file_size(path, ec);
  if (ec) throw InputError(path, "cannot read its size: " + ec.message());
  if (size == 0) throw InputError(path, "empty file");
  return size;
}

}  // namespace

std::string readFilePrefix(const std::string& path, std::size_t n) {
  const std::uintmax_t size = checkedSize(path);
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path, std::string("cannot open: ") + std::strerror(errno));
  std::string bytes(std::size_t(std::min<std::uintmax_t>(size, n)), '\0');
  in.read(bytes.data(), std::streamsize(bytes.size()));
  bytes.resize(std::size_t(in.gcount()));
  return bytes;
}

std::uint64_t maxFileBytes(const LoadOptions& options) {
  // An ascii PCD of max_points points needs well under 256 bytes a point; saturated, not wrapped.
  constexpr std::uint64_t kMax = std::numeric_limits<std::uint64_t>::max();
  const std::uint64_t n = options.max_points;
  return n > (kMax - (1u << 20)) / 256u ? kMax : n * 256u + (1u << 20);
}

std::string readWholeFile(const std::string& path, const LoadOptions& options) {
  const std::uintmax_t size = checkedSize(path);
  const std::uintmax_t limit = maxFileBytes(options);
  if (size > limit)
    throw InputError(path, "the file is " + std::to_string(size >> 20) + " MiB, larger than a cloud of at most " +
                               std::to_string(options.max_points) + " points can be");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path, std::string("cannot open: ") + std::strerror(errno));
  std::string bytes(std::size_t(size), '\0');
  in.read(bytes.data(), std::streamsize(size));
  if (std::uintmax_t(in.gcount()) != size) throw InputError(path, "could not read the whole file");
  return bytes;
}

void validateLoaded(const std::string& path, const Cloud& cloud, const LoadOptions& options) {
  if (std::size_t(cloud.width) * cloud.height != cloud.size())
    throw InputError(path, "WIDTH*HEIGHT does not match the number of points");
  std::size_t finite = 0;
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    const auto& p = cloud.points[i];
    if (p.allFinite()) {
      ++finite;
    } else if (std::isinf(p.x()) || std::isinf(p.y()) || std::isinf(p.z())) {
      throw InputError(path, "point " + std::to_string(i) + " has an infinite coordinate");
    }
  }
  if (finite == 0) throw InputError(path, "no finite points (all " + std::to_string(cloud.size()) + " are NaN)");
  if (finite < options.min_finite_points)
    throw InputError(path, "only " + std::to_string(finite) + " finite point" + (finite == 1 ? "" : "s") +
                               "; at least " + std::to_string(options.min_finite_points) + " are needed");
}

void checkSavable(const Cloud& cloud, const std::string& path) {
  if (std::size_t(cloud.width) * cloud.height != cloud.size())
    throw OutputError(path, "cannot write: width*height does not match the number of points");
  if (!cloud.rgb.empty() && cloud.rgb.size() != cloud.size())
    throw OutputError(path, "cannot write: colour array size does not match the points");
  if (!cloud.label.empty() && cloud.label.size() != cloud.size())
    throw OutputError(path, "cannot write: label array size does not match the points");
}

std::string lowerExtension(const std::string& path) {
  std::string ext = fs::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return char(std::tolower(c)); });
  return ext;
}

void writeOrAdd(const std::string& path, const SaveOptions& options, const std::function<void(std::ostream&)>& write) {
  if (options.output_set)
    options.output_set->add(path, options.overwrite, write);
  else
    writeFileAtomically(path, options.overwrite, write);
}

}  // namespace detail

CloudFormat formatFromPath(const std::string& path) {
  const std::string ext = detail::lowerExtension(path);
  if (ext == ".pcd") return CloudFormat::Pcd;
  if (ext == ".ply") return CloudFormat::Ply;
  if (ext == ".png") return CloudFormat::DepthImage;
  throw InputError(path, "unknown file kind '" + ext + "' (expected .pcd, .ply or a .png depth image)");
}

Cloud loadCloud(const std::string& path, const LoadOptions& options, const DepthIntrinsics& intrinsics) {
  switch (formatFromPath(path)) {
    case CloudFormat::Pcd: return loadPcd(path, options);
    case CloudFormat::Ply: return loadPly(path, options);
    case CloudFormat::DepthImage: return loadDepthImage(path, intrinsics, {}, options);
  }
  throw InputError(path, "unknown file kind");
}

void requireUsableGeometry(const Cloud& cloud, const std::string& source) {
  if (const std::string why = geometryProblem(cloud); !why.empty()) throw InputError(source, why);
}

void saveCloud(const Cloud& cloud, const std::string& path, const SaveOptions& options) {
  const std::string ext = detail::lowerExtension(path);
  if (ext == ".pcd") return savePcd(cloud, path, options);
  if (ext == ".ply") return savePly(cloud, path, options);
  throw InputError(path, "cannot write '" + ext + "' files (use .pcd or .ply)");
}

}  // namespace fg
