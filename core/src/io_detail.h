// Helpers shared by the readers and writers (not installed).
#pragma once

#include <cmath>
#include <cstdint>
#include <functional>
#include <iosfwd>
#include <limits>
#include <ostream>
#include <string>

#include "furnigraph/cloud.h"
#include "furnigraph/io.h"

namespace fg::detail {

/// Reads a whole regular file; InputError for a missing file, a directory, an unreadable or
/// empty file, or one far larger than `options.max_points` could need.
std::string readWholeFile(const std::string& path, const LoadOptions& options);
/// The largest file (and decoded data) a cloud within `options` may have: 256 bytes a point and 1 MiB,
/// saturated instead of wrapping for any max_points.
std::uint64_t maxFileBytes(const LoadOptions& options);

/// The first `n` bytes (or the whole file when shorter), with readWholeFile's checks of the path:
/// the readers look at the header before they read (and allocate for) the data.
std::string readFilePrefix(const std::string& path, std::size_t n);

/// Calls f(begin, end) for each token of the ascii line [p, eol): tokens are separated by spaces,
/// tabs and carriage returns (the PCD and PLY readers' data lines).
template <class F>
void forEachToken(const char* p, const char* eol, F&& f) {
  while (p < eol) {
    while (p < eol && (*p == ' ' || *p == '\t' || *p == '\r')) ++p;
    if (p >= eol) break;
    const char* b = p;
    while (p < eol && *p != ' ' && *p != '\t' && *p != '\r') ++p;
    f(b, p);
  }
}

/// A double read from a file as a float, without undefined behaviour: beyond the float range it is
/// ±infinity (which validateLoaded refuses), NaN stays NaN.
inline float toFloat(double d) {
  if (d > 3.4028234663852886e38) return std::numeric_limits<float>::infinity();
  if (d < -3.4028234663852886e38) return -std::numeric_limits<float>::infinity();
  return float(d);  // NaN converts to NaN
}

/// A double read from a file as an unsigned 32-bit value (labels, colours): clamped to [0, 2^32-1],
/// NaN is 0.
inline std::uint32_t toUint32(double d) {
  if (!(d > 0)) return 0;
  if (d >= 4294967295.0) return 0xFFFFFFFFu;
  return std::uint32_t(d);
}

/// True for a number the readers take into a float: finite and within ±1e30 (beyond, it would be
/// infinite, or square to it). The bound is on the float it becomes, so what a writer writes back
/// (the float, widened: 1e30 is 1.0000000150474662e30) reads again.
inline bool sensibleFloat(double v) {
  return std::isfinite(v) && std::abs(float(v)) <= 1e30f;
}

/// A VIEWPOINT (tx ty tz qw qx qy qz) as a Pose: "" or why it is none (a value not sensibleFloat, a
/// zero quaternion). The quaternion is normalised in double, so huge values stay finite.
inline std::string poseFrom(const double v[7], Pose& out) {
  for (int i = 0; i < 7; ++i)
    if (!sensibleFloat(v[i])) return "a value that is not a finite number of sensible size (at most 1e30)";
  const double norm = std::sqrt(v[3] * v[3] + v[4] * v[4] + v[5] * v[5] + v[6] * v[6]);
  if (!(norm > 1e-6)) return "a zero quaternion";
  out.translation = Eigen::Vector3f(float(v[0]), float(v[1]), float(v[2]));
  out.rotation = Eigen::Quaternionf(float(v[3] / norm), float(v[4] / norm), float(v[5] / norm), float(v[6] / norm));
  return {};
}

/// Checks what every reader guarantees: no infinite coordinate, enough finite points, the grid
/// size matches, colour/label arrays are empty or full.
/// Writes `v` as ASCII PCD and PLY do: "nan" for NaN (which streams would write as "-nan" or "nan"
/// by platform), else the stream's default float form.
inline void writeAsciiFloat(std::ostream& os, float v) {
  if (std::isnan(v))
    os << "nan";
  else
    os << v;
}

void validateLoaded(const std::string& path, const Cloud& cloud, const LoadOptions& options);

/// OutputError when the cloud cannot be written consistently (grid size, array sizes).
void checkSavable(const Cloud& cloud, const std::string& path);

std::string lowerExtension(const std::string& path);

/// Into options.output_set when there is one, else writeFileAtomically.
void writeOrAdd(const std::string& path, const SaveOptions& options, const std::function<void(std::ostream&)>& write);

}  // namespace fg::detail
