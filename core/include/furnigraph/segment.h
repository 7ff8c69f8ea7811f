// Segmenting one piece of furniture out of a levelled view (thesis §3.4: "the object was
// segmented with a clustering algorithm that eliminates the floor, walls, or other objects").
#pragma once

#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "furnigraph/cloud.h"
#include "furnigraph/params.h"
#include "furnigraph/progress.h"

namespace fg {

struct SegmentParams {
  float floor_threshold = 0.03f;    ///< [m] points below are floor
  float wall_min_height = 1.0f;     ///< [m] a vertical structure this tall (visible height) ...
  float wall_min_length = 2.4f;     ///< [m] ... and this long is a wall
  float wall_tall = 1.6f;           ///< [m] ... or this tall, whatever its length
  float wall_top = 1.35f;           ///< [m] ... or wall_min_height tall reaching this high (above the furniture)
  float cluster_tolerance = 0.05f;  ///< [m] points closer than this are one cluster
  float cluster_floor = 0.08f;      ///< [m] clusters are formed above this height (far floor noise would join
                                    ///< everything); the chosen cluster then takes back its low points
  int min_cluster_points = 300;     ///< smaller clusters are clutter
  float min_object_height = 0.2f;   ///< [m] clusters whose top is lower are clutter or far floor noise

  static std::vector<ParamSpec> describe();
};

struct SegmentResult {
  std::vector<int> object;  ///< indices of the object's points in the input cloud
  std::size_t floor_points = 0, wall_points = 0, other_points = 0, small_points = 0;
  std::size_t clusters = 0;  ///< clusters large enough to be an object
  std::size_t joined = 0;    ///< clusters that joined the chosen one (inside `extent`)
  Eigen::Vector3f object_center = Eigen::Vector3f::Zero();
  std::string summary;  ///< what was removed and why, one sentence
};

/// The object of a levelled view (z up, floor at z = 0): floor and walls removed, the rest
/// clustered, and the cluster nearest `focus` (distance in xy) kept; with `roi`, the points inside
/// it instead. With `extent` (where the other views see the object, in xy), every other large
/// cluster with most of its points inside it joins the chosen one: seen from behind a bed, the
/// mattress's far end (over the headboard) is nearest the focus, the headboard a cluster apart.
/// Throws InputError (naming `source`) when nothing is left.
SegmentResult segmentObject(const Cloud& world, const Eigen::Vector3f& focus, const SegmentParams& params = {},
                            const Eigen::AlignedBox3f* roi = nullptr, const std::string& source = {},
                            const Eigen::AlignedBox2f* extent = nullptr);

/// The point all the sensors look at: the least-squares intersection of their optical axes
/// (z of their optical frames). With one pose, the axis' point nearest to `fallback_height`.
Eigen::Vector3f focusOfViews(const std::vector<Eigen::Isometry3f>& sensor_poses, float fallback_height = 0.5f);

}  // namespace fg
