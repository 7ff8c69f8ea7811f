// Registration of the partial views of one piece of furniture into one cloud (thesis §3.4: "the
// views were registered with ICP"; METHOD.md "Frames"): the VIEWPOINT poses from the robot's
// localisation are a few centimetres and degrees off; PCL ICP refines them.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "furnigraph/cloud.h"
#include "furnigraph/params.h"
#include "furnigraph/progress.h"

namespace fg {

enum class IcpMethod {
  PointToPlane,  ///< pcl::IterativeClosestPointWithNormals (linear least squares point-to-plane)
  PointToPoint   ///< pcl::IterativeClosestPoint (SVD), the plain baseline
};

struct RegistrationParams {
  IcpMethod method = IcpMethod::PointToPlane;  ///< ICP variant
  float voxel = 0.01f;                         ///< [m] leaf of the voxel copies ICP runs on
  bool skewed_grid = true;    ///< the voxel copies' grid turned, its body diagonal vertical: no vertical or horizontal
                              ///< face lies along its planes (an axis-aligned grid aliases with them)
  int max_points = 8000;      ///< a view's object copy is made coarser until it has at most this many points
  float floor_voxel = 0.05f;  ///< [m] leaf of the floor points (they only hold z, roll, pitch)
  float normal_radius = 0.045f;  ///< [m] neighbourhood of the normals (point-to-plane)
  float floor_margin =
      0.3f;  ///< [m] floor points within this xy distance of the object join it (they fix z, roll, pitch)
  float floor_height = 0.03f;          ///< [m] points below are floor
  float coarse_distance = 0.08f;       ///< [m] correspondence distance of the first ICP stage
  float fine_distance = 0.025f;        ///< [m] correspondence distance of the second stage
  float max_normal_angle_deg = 60.0f;  ///< [deg] point-to-plane: matched normals (facing their sensors) differ by less
  bool reverse_pairs = true;    ///< point-to-plane: also match each target point to its nearest source point (residual
                                ///< along the source's normal)
  bool reverse_coarse = false;  ///< reverse pairs in the coarse stage too (more accurate on the bed, 1.5 times slower;
                                ///< default: the fine stage only)
  float reverse_max_curvature =
      0.1f;  ///< reverse pairs only at source points whose neighbourhood is this flat (surface variation, 0-1/3)
  float boundary_offset = 0.25f;  ///< [share of normal-radius] a point whose neighbours' centroid lies further along
                                  ///< the surface is on its view's boundary: no reverse pairs
  bool edges = true;  ///< point-to-plane: an organized view's occluding edges join its copy, their normal the edge's
                      ///< outward direction
  float edge_jump =
      0.1f;  ///< [m] a pixel is on an occluding edge when the pixels beyond it are this much farther (or missing)
  float edge_max_ray_cos = 0.7f;        ///< edges only where |cos| of the angle between their outward direction and the
                                        ///< sensor's ray is at most this
  int max_iterations = 40;              ///< ICP iterations per stage
  float inlier_distance = 0.02f;        ///< [m] an object point this close to the model, its nearest point's normal
                                        ///< within max_normal_angle_deg, overlaps it (fitness, RMSE)
  float min_fitness = 0.25f;            ///< share of a view's object points that must overlap the others (final check)
  float min_fitness_sequential = 0.1f;  ///< the same while the model is still growing (first pass)
  float max_rmse = 0.012f;              ///< [m] inlier RMSE above this rejects the view
  float max_translation = 0.2f;         ///< [m] a larger correction means ICP diverged
  float max_rotation_deg = 15.0f;       ///< [deg] idem for the rotation
  int global_rounds = 1;                ///< passes re-registering every view against all the others
  int joint_iterations = 15;  ///< point-to-plane, x/y/yaw: Gauss-Newton steps of the joint refinement (every view at
                              ///< once, on every pair of views; 0 = none)
  bool joint_skip_creases = true;  ///< joint refinement: points on a crease (normal neither within 17.5 deg of
                                   ///< horizontal nor 26 deg of vertical) are not matched as sources
  bool remove_gauge = true;        ///< take out the mean x, y, yaw correction (the views' errors average out)
  float merge_voxel = 0.005f;      ///< [m] leaf of the merged cloud (0 = keep every point)

  static std::vector<ParamSpec> describe();
};

/// One view to register: its levelled points in the world frame and the object's indices.
struct RegistrationView {
  const Cloud* cloud = nullptr;                              ///< world frame (VIEWPOINT applied, levelled)
  std::vector<int> object;                                   ///< indices of the object's points in `cloud`
  Eigen::Isometry3f sensor = Eigen::Isometry3f::Identity();  ///< sensor pose in the world frame (before correction)
  std::string name;                                          ///< for messages
};

enum class ViewVerdict { Accepted, Rejected };

/// What happened to one view (thesis §3.4; the RegistrationResult).
struct ViewRegistration {
  std::string name;
  ViewVerdict verdict = ViewVerdict::Rejected;
  std::string reason;   ///< why it was rejected ("" when accepted)
  bool anchor = false;  ///< the first view, the others are registered to
  bool converged = false;
  int iterations = 0;    ///< ICP iterations, all stages and rounds
  double fitness = 0.0;  ///< share of the view's object points within inlier_distance of the others
  double rmse = 0.0;     ///< [m] RMSE of those inliers
  Eigen::Isometry3f correction = Eigen::Isometry3f::Identity();  ///< world-frame correction applied to the view
  double correction_translation = 0.0;                           ///< [m]
  double correction_rotation_deg = 0.0;                          ///< [deg]
  std::size_t points = 0;                                        ///< in its voxel copy (object + nearby floor)
  std::size_t object_points = 0;                                 ///< object points in the voxel copy
  std::size_t edge_points = 0;  ///< occluding-edge points in the copy (organized views; RegistrationParams::edges)
  double time_ms = 0.0;
};

struct RegistrationResult {
  std::vector<ViewRegistration> views;     ///< in input order
  Cloud merged;                            ///< accepted views' object points, corrected and voxel-downsampled
  std::vector<std::uint16_t> merged_view;  ///< for each merged point, the view it came from
  std::size_t accepted = 0;
  int anchor = -1;
  int attempts = 0;  ///< anchors tried (a wrong first view is retried with another)
  double time_ms = 0.0, prepare_ms = 0.0, icp_ms = 0.0, merge_ms = 0.0;
  /// The joint refinement (RegistrationParams::joint_iterations; docs/AUTHORING.md).
  struct Joint {
    int iterations = 0;        ///< Gauss-Newton steps taken
    bool converged = false;    ///< the last step moved every view by less than 0.01 mm / 0.001 deg
    std::size_t pairs = 0;     ///< point pairs between views in the last step
    double rmse_before = 0.0;  ///< [m] RMS point-to-plane residual of the pairs before the first step
    double rmse_after = 0.0;   ///< [m] and at the last step
    bool reverted = false;     ///< a view moved further than the fine distance or 2 deg: the views were put back
    double time_ms = 0.0;
  } joint;
  std::string summary;
};

/// Registers the views (greedy: each against the model of the views accepted so far, nearest
/// sensor first), then `global_rounds` passes of each view against all the others, judges each
/// view, and merges the accepted ones. Throws InputError when no view has an object or none is
/// accepted; CancelledError when the progress callback cancels.
RegistrationResult registerViews(const std::vector<RegistrationView>& views, const RegistrationParams& params = {},
                                 Progress* progress = nullptr);

/// Rotation angle of a rigid transform [deg].
double rotationAngleDeg(const Eigen::Isometry3f& t);

const char* icpMethodName(IcpMethod m);

}  // namespace fg
