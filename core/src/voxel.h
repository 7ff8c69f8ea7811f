// Hash keys of voxels (internal to core).
#pragma once

#include <cmath>
#include <cstdint>

#include <Eigen/Core>

namespace fg::detail {

/// std::int64_t(std::floor(v)) for every v whose floor an int64 holds, without std::floor: the
/// build targets plain x86-64 (no SSE4.1 `roundss`), where std::floor is a dozen instructions and
/// the voxel keys of the graphs' adjacency test spent a third of their time in it. Truncation
/// rounds towards zero; a negative non-integer is one above its floor. (|v| >= 2^23 is an integer
/// as a float, so the conversion back is exact where it matters.)
inline std::int64_t floorToInt64(float v) {
  const auto i = std::int64_t(v);
  return i - std::int64_t(float(i) > v);
}

/// The key of the voxel (edge 1 / inv) holding `p`, shifted by (dx, dy, dz) voxels; 21 bits per axis.
inline std::int64_t voxelKey(const Eigen::Vector3f& p, float inv, int dx, int dy, int dz) {
  const auto x = floorToInt64(p.x() * inv) + dx, y = floorToInt64(p.y() * inv) + dy, z = floorToInt64(p.z() * inv) + dz;
  return (x & 0x1FFFFF) | ((y & 0x1FFFFF) << 21) | ((z & 0x1FFFFF) << 42);
}

}  // namespace fg::detail
