// Verification of a detection against the sensor (detector v2, docs/DETECTION.md "Verification"):
// a model's cloud posed on a scene H is put into the scene's visibility buffer (the least range of
// the scene's returns per direction from the sensor). Each model point the sensor would see from
// where it stood is explained (a return at its range), seen through (a return farther along its
// ray: the piece cannot be there) or hidden (a return nearer: no evidence either way). The pose
// comes from hypotheses (the scene H's and the model main node's box axes, their centres and
// corners), ranked by that evidence and refined by aligning the model's points to the scene's.
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

#include <Eigen/Core>

#include "furnigraph/cloud.h"
#include "furnigraph/components.h"
#include "furnigraph/params.h"

namespace fg {

struct FurnitureGraph;
namespace detail {
class KdTree3;
}

struct VerifyParams {
  float bin_deg = 0.3f;       ///< [deg] finest direction cell of the visibility buffer
  float surface_tol = 0.04f;  ///< [m] a model point this near its ray's return (plus noise and cell terms) is explained
  float violation_weight = 2.0f;  ///< a pose is ranked by explained - this x seen-through points
  float refine_reach = 0.12f;     ///< [m] refinement pairs a model point with a scene point this near
  int refine_iterations = 4;      ///< alignment steps after the best hypothesis
  bool align_height = true;       ///< bring the model's main surface to the scene plane's height, within its ε

  static std::vector<ParamSpec> describe();
};

/// A model's cloud, thinned, in the model's frame (z up, floor at 0), and its main node's box.
struct ModelShape {
  std::vector<Eigen::Vector3f> points;  ///< one per kShapeVoxel cell, none below the floor threshold
  std::vector<std::uint8_t> on_main;    ///< per point: 1 on the main node (its box, 3 cm larger); empty: none
  OrientedBox main_box;
  float main_height = 0.0f;      ///< [m] the main node's height feature (its points' mean z)
  float main_height_eps = 0.0f;  ///< [m] ... and its uncertainty ε (how far a scene plane may be from it)
  Eigen::Vector2f front = Eigen::Vector2f(0, -1);  ///< the model's front (FurnitureGraph::front)
  /// The volume the model occupies, on a grid of kShapeVoxel cells over its points' bounds (model
  /// frame): `near` marks the cells within one cell of a model point (its surface), `foot` the
  /// floor cells under some model point (its footprint). Empty: not indexed (indexShape).
  struct Volume {
    Eigen::Vector3f lo = Eigen::Vector3f::Zero();
    int nx = 0, ny = 0, nz = 0;
    std::vector<std::uint8_t> near, foot;
    bool empty() const { return near.empty(); }
  } volume;
  bool empty() const { return points.empty(); }
};

/// [m] the cell a model's cloud is thinned to for verification.
constexpr float kShapeVoxel = 0.03f;

/// The shape of `model` from its merged cloud (in the model's frame).
ModelShape makeModelShape(const Cloud& cloud, const FurnitureGraph& model);
/// Sets `on_main` from `points` and `main_box`.
void markMainNode(ModelShape& shape);
/// Sets `volume` from `points`.
void indexShape(ModelShape& shape);

/// A model-to-scene pose: rotate about z by `yaw`, then move by `t` on the floor and by `dz` up
/// (both frames level; dz brings the model's main surface towards the scene plane's height, by at
/// most its uncertainty: a piece stands on the floor).
struct FloorPose {
  float yaw = 0.0f;  ///< [rad]
  Eigen::Vector2f t = Eigen::Vector2f::Zero();
  float dz = 0.0f;  ///< [m]
  Eigen::Vector3f apply(const Eigen::Vector3f& p) const;
};

/// The least range of a scene's returns per direction from its sensor (`Cloud::origin`). A view
/// within a cone (a camera's frame) is gridded on the plane across its mean direction, a wider one
/// (a room scan all round) in azimuth and elevation. Cells are `bin_deg` wide (at the view's
/// centre), or wider where the scene's own sampling is coarser (an organized scene: 1.5 pixels; an
/// unorganized one: about four points per cell over the directions it covers). A posed
/// model point is seen through only where the cell and its eight neighbours all hold a farther
/// return: its ray may pass just beside the piece's silhouette.
class VisibilityBuffer {
 public:
  void build(const Cloud& scene, const VerifyParams& params);
  bool empty() const { return cells_.empty(); }
  /// The cell of the direction of `p` (-1 outside the buffer) and the range of `p`.
  int cell(const Eigen::Vector3f& p, float& range) const;
  /// ... and its two direction coordinates (azimuth and elevation [rad], or the plane's coordinates).
  int cell(const Eigen::Vector3f& p, float& range, float& a, float& b) const;
  float rangeAt(int cell) const { return cells_[std::size_t(cell)]; }  ///< NaN: no return
  /// The least range of the cell and its eight neighbours (NaN: no return in any).
  float nearestAround(int cell) const { return near_[std::size_t(cell)]; }
  float bin() const { return bin_; }  ///< [rad]
  const Eigen::Vector3f& origin() const { return origin_; }

 private:
  bool direction(const Eigen::Vector3f& d, float range, float& a, float& b) const;
  Eigen::Vector3f origin_ = Eigen::Vector3f::Zero();
  bool planar_ = false;  ///< gridded on the plane across fwd_ (right_, up_), else in azimuth and elevation
  Eigen::Vector3f fwd_ = Eigen::Vector3f::UnitX(), right_ = Eigen::Vector3f::UnitY(), up_ = Eigen::Vector3f::UnitZ();
  Eigen::Vector2f axis_ = Eigen::Vector2f(1, 0);  ///< azimuth 0: the view's mean horizontal direction
  float bin_ = 0.0f, az0_ = 0.0f, el0_ = 0.0f;
  int cols_ = 0, rows_ = 0;
  std::vector<float> cells_, near_;
};

/// What the sensor says about a posed model.
struct Verification {
  bool done = false;  ///< false: no shape
  /// false: the scene's sensor is unknown (a world-frame cloud): the model was fitted to the
  /// scene's points (fitModel): visible = its points, explained = those with a scene point within
  /// the tolerance; nothing is seen through or hidden, as no ray is known.
  bool sensor = true;
  FloorPose pose;                                  ///< model to scene
  Eigen::Vector2f front = Eigen::Vector2f(0, -1);  ///< the model's front in the scene (unit)
  int visible = 0;                            ///< model points the sensor would see from where it stood, in its view
  int explained = 0;                          ///< ... with a return at their range
  int violated = 0;                           ///< ... seen through: the return is farther along the ray
  int hidden = 0;                             ///< ... behind a nearer return
  int unknown = 0;                            ///< ... in a direction with no return
  int explained_main = 0, violated_main = 0;  ///< of explained and violated: on the model's main node
  int hypotheses = 0;                         ///< poses tried
  /// Scene points of the graph within the posed model's volume (over its footprint, between the
  /// floor band and its top), and of those the ones no model surface is near: something solid
  /// where the model is open (a box's side under a "table top", a couch's base under its seat).
  int inside = 0, intruding = 0;
  float intrudingShare() const { return inside > 0 ? float(intruding) / float(inside) : 0.0f; }
  float explainedShare() const { return visible > 0 ? float(explained) / float(visible) : 0.0f; }
  /// Of the points with evidence, the share seen through.
  float violatedShare() const {
    return explained + violated > 0 ? float(violated) / float(explained + violated) : 0.0f;
  }
  /// The same for the points on the model's main node, and for the others (its parts).
  float violatedShareMain() const {
    return explained_main + violated_main > 0 ? float(violated_main) / float(explained_main + violated_main) : 0.0f;
  }
  float violatedShareParts() const {
    const int e = explained - explained_main, v = violated - violated_main;
    return e + v > 0 ? float(v) / float(e + v) : 0.0f;
  }
};

/// Scene points near a scene graph (its components' points, thinned): what the refinement aligns to.
struct GraphPoints {
  std::vector<Eigen::Vector3f> points;
  std::shared_ptr<detail::KdTree3> tree;  ///< over `points`
};
GraphPoints graphPoints(const Cloud& scene, const std::vector<Component>& components, const std::vector<int>& which);

/// Counts, for `shape` posed by `pose`, what the sensor says about each point it would see.
Verification verifyPose(const VisibilityBuffer& buffer, const ModelShape& shape, const FloorPose& pose,
                        const VerifyParams& params);

/// The pose hypotheses of a model on scene H `h`: the four ways the main node's box axes lie along
/// the H's, each with the centres aligned and with each of the four corners aligned.
std::vector<FloorPose> poseHypotheses(const OrientedBox& h, const OrientedBox& model_main);

/// For `shape` posed by `pose`: the points of `near` inside its volume and those no model surface
/// explains (Verification::inside, intruding).
void countIntruding(const GraphPoints& near, const ModelShape& shape, const FloorPose& pose, Verification& v);

/// The best-ranked hypothesis, refined against `near` (the scene graph's points), and its counts.
Verification verifyModel(const VisibilityBuffer& buffer, const GraphPoints& near, const Component& h,
                         const ModelShape& shape, const VerifyParams& params);

/// Without a sensor (a cloud in a world frame): the hypothesis whose posed points have the most
/// scene points of `near` within `surface_tol`, refined the same way, and what intrudes into it.
Verification fitModel(const GraphPoints& near, const Component& h, const ModelShape& shape, const VerifyParams& params);

}  // namespace fg
