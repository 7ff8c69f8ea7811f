// Hash keys of voxels (internal to core).
#pragma once

#include <cmath>
#include <cstdint>

#include <Eigen/Core>

namespace fg::detail {

/// The key of the voxel (edge 1 / inv) holding `p`, shifted by (dx, dy, dz) voxels; 21 bits per axis.
inline std::int64_t voxelKey(const Eigen::Vector3f& p, float inv, int dx, int dy, int dz) {
  const auto x = std::int64_t(std::floor(p.x() * inv)) + dx, y = std::int64_t(std::floor(p.y() * inv)) + dy,
             z = std::int64_t(std::floor(p.z() * inv)) + dz;
  return (x & 0x1FFFFF) | ((y & 0x1FFFFF) << 21) | ((z & 0x1FFFFF) << 42);
}

}  // namespace fg::detail
