#include <limits>

#include "furnigraph/cloud.h"

namespace fg {

Eigen::Isometry3f Pose::matrix() const {
  Eigen::Isometry3f m = Eigen::Isometry3f::Identity();
  m.linear() = rotation.normalized().toRotationMatrix();
  m.translation() = translation;
  return m;
}

Pose Pose::fromMatrix(const Eigen::Isometry3f& m) {
  Pose p;
  p.translation = m.translation();
  p.rotation = Eigen::Quaternionf(m.rotation()).normalized();
  return p;
}

bool Pose::isIdentity(float tolerance) const {
  // q and -q are the same rotation.
  const float w = std::abs(rotation.normalized().w());
  return translation.norm() <= tolerance && 1.0f - w <= tolerance;
}

CloudStats computeStats(const Cloud& cloud) {
  CloudStats s;
  s.points = cloud.size();
  Eigen::Vector3f lo = Eigen::Vector3f::Constant(std::numeric_limits<float>::max());
  Eigen::Vector3f hi = -lo;
  for (const auto& p : cloud.points) {
    if (!p.allFinite()) continue;
    ++s.finite;
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  if (s.finite) {
    s.min = lo;
    s.max = hi;
  }
  return s;
}

void transformPoints(Cloud& cloud, const Eigen::Isometry3f& t) {
  for (auto& p : cloud.points)
    if (p.allFinite()) p = t * p;
}

Eigen::Isometry3f applyViewpoint(Cloud& cloud) {
  const Eigen::Isometry3f t = cloud.viewpoint.matrix();
  if (!cloud.viewpoint.isIdentity()) transformPoints(cloud, t);
  cloud.viewpoint = Pose{};
  return t;
}

Cloud finitePoints(const Cloud& cloud) {
  Cloud out;
  out.viewpoint = cloud.viewpoint;
  out.fields = cloud.fields;
  out.points.reserve(cloud.size());
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    if (!cloud.points[i].allFinite()) continue;
    out.points.push_back(cloud.points[i]);
    if (cloud.hasColor()) out.rgb.push_back(cloud.rgb[i]);
    if (cloud.hasLabel()) out.label.push_back(cloud.label[i]);
  }
  out.width = std::uint32_t(out.points.size());
  out.height = 1;
  return out;
}

}  // namespace fg
