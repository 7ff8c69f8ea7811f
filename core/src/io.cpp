#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>

#include <fcntl.h>
#include <unistd.h>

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

std::string readWholeFile(const std::string& path, const LoadOptions& options) {
  const std::uintmax_t size = checkedSize(path);
  // An ascii PCD of max_points points needs well under 256 bytes a point.
  const std::uintmax_t limit = std::uintmax_t(options.max_points) * 256u + (1u << 20);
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
  if (options.output_set) options.output_set->add(path, options.overwrite, write);
  else writeFileAtomically(path, options.overwrite, write);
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

OutputSet::~OutputSet() {
  std::error_code ec;
  for (const Entry& e : entries_) fs::remove(e.tmp, ec);
}

void OutputSet::add(const std::string& path, bool overwrite, const std::function<void(std::ostream&)>& write) {
  std::error_code ec;
  const fs::path target(path);
  if (fs::is_directory(target, ec)) throw InputError(path, "is a directory; give a file name to write");
  if (!overwrite && fs::exists(target, ec)) throw InputError(path, "already exists (use --force to replace it)");
  for (const Entry& e : entries_)
    if (fs::path(e.target).lexically_normal() == target.lexically_normal())
      throw InputError(path, "is written twice by the same command");
  const fs::path dir = target.has_parent_path() ? target.parent_path() : fs::path(".");
  if (!fs::is_directory(dir, ec)) throw OutputError(path, "cannot write: folder '" + dir.string() + "' does not exist");
  std::random_device rd;
  const fs::path tmp = dir / ("." + target.filename().string() + ".tmp" + std::to_string(rd() % 1000000u));
  try {
    {
      std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
      if (!out) throw OutputError(path, std::string("cannot write: ") + std::strerror(errno));
      write(out);
      out.flush();
      if (!out) throw OutputError(path, "writing failed (disk full?)");
    }
    // fsync so that a crash after the rename cannot leave an empty file behind.
    const int fd = ::open(tmp.c_str(), O_RDONLY);
    if (fd < 0 || ::fsync(fd) != 0) {
      const std::string why = std::strerror(errno);
      if (fd >= 0) ::close(fd);
      throw OutputError(path, "writing failed: " + why);
    }
    ::close(fd);
  } catch (...) {
    fs::remove(tmp, ec);
    throw;
  }
  entries_.push_back({path, tmp.string()});
}

void OutputSet::commit() {
  std::error_code ec;
  for (std::size_t k = 0; k < entries_.size(); ++k) {
    fs::rename(entries_[k].tmp, entries_[k].target, ec);
    if (ec) {
      const std::string why = ec.message();
      for (std::size_t j = k; j < entries_.size(); ++j) fs::remove(entries_[j].tmp, ec);
      const std::string target = entries_[k].target;
      entries_.clear();
      throw OutputError(target, "cannot replace the file: " + why);
    }
  }
  entries_.clear();
}

void writeFileAtomically(const std::string& path, bool overwrite, const std::function<void(std::ostream&)>& write) {
  OutputSet set;
  set.add(path, overwrite, write);
  set.commit();
}

}  // namespace fg
