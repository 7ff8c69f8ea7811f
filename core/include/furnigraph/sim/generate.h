// Test data for everything: partial views around one piece of furniture, and scenes with
// several pieces and distractors, with ground truth. Deterministic from a seed.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "furnigraph/params.h"
#include "furnigraph/sim/corpus.h"
#include "furnigraph/sim/furniture.h"
#include "furnigraph/sim/sensor.h"

namespace fg::sim {

/// Object ids in the id image (label field): 0 none, 1 floor, 2-5 walls, 10.. clutter, 100.. furniture.
constexpr std::uint32_t kFloorId = 1;
constexpr std::uint32_t kFirstWallId = 2;
constexpr std::uint32_t kFirstClutterId = 10;
constexpr std::uint32_t kFirstFurnitureId = 100;

/// A placed object of a simulated room, with its ground truth.
struct PlacedObject {
  std::uint32_t id = 0;
  std::string kind;  ///< "furniture", "distractor", "clutter", "floor", "wall"
  FurnitureModel model;
  Eigen::Isometry3f pose = Eigen::Isometry3f::Identity();  ///< local -> world
};

struct Room {
  Eigen::Vector2f min = Eigen::Vector2f(-3.5f, -3.5f);
  Eigen::Vector2f max = Eigen::Vector2f(3.5f, 3.5f);
  float wall_height = 2.6f;
  std::vector<PlacedObject> objects;  ///< floor, walls, clutter, furniture
  std::vector<WorldObject> worldObjects() const;
};

/// A room with floor and four walls.
Room makeRoom(const Eigen::Vector2f& min, const Eigen::Vector2f& max, float wall_height = 2.6f);

struct ViewsParams {
  int count = 8;                         ///< views on the circle
  float radius = 1.8f;                   ///< [m] sensor distance from the furniture's centre (grown for large pieces)
  float height = 1.2f;                   ///< [m] sensor height (a robot's head)
  float start_deg = 0.0f;                ///< [deg] first view's direction; 0 = in front of the furniture
  float room_size = 5.0f;                ///< [m] side of the square room (grown to fit the views)
  float pose_error_translation = 0.0f;   ///< [m] VIEWPOINT error, up to this much (uniform)
  float pose_error_rotation_deg = 0.0f;  ///< [deg] VIEWPOINT rotation error, up to this much
  bool parametric = true;                ///< parametric model (true) or the class's catalog mesh
  bool typical = false;  ///< parametric with the middle of every range (not drawn from the seed): size 0.5
  float size =
      -1.0f;  ///< parametric: every dimension at this quantile of its range (0-1); negative = drawn from the seed
  std::string mesh;  ///< non-empty (parametric = false): this catalog mesh, not the class's first
  static std::vector<ParamSpec> describe();
};

struct SimulatedView {
  Cloud cloud;  ///< VIEWPOINT = given pose
  Eigen::Isometry3f true_pose = Eigen::Isometry3f::Identity();
  Eigen::Isometry3f given_pose = Eigen::Isometry3f::Identity();
  std::map<std::uint32_t, std::size_t> pixels;
};

struct ViewSet {
  Room room;
  std::uint32_t furniture_id = kFirstFurnitureId;
  std::vector<SimulatedView> views;
};

/// Views on a circle around one piece of furniture of `cls` in a room with floor and walls.
ViewSet simulateViews(FurnitureClass cls, const ViewsParams& params, const SensorParams& sensor, std::uint64_t seed,
                      const std::string& mesh_dir = {});

struct ScenesParams {
  int min_objects = 1;  ///< pieces of furniture per scene (classes of the library)
  int max_objects = 5;
  float distractor_probability = 0.5f;  ///< chance of one extra piece from outside the library
  int max_clutter = 3;                  ///< small boxes on the floor
  float room_min = 5.0f;                ///< [m] room side, drawn between these
  float room_max = 7.5f;
  float mesh_probability = 0.3f;   ///< chance a piece is a catalog mesh instead of parametric
  float empty_probability = 0.0f;  ///< chance of an empty room (negative examples)
  float eye_height_min = 1.0f;     ///< [m] sensor height, drawn between these
  float eye_height_max = 1.4f;
  float tilt_min = 15.0f;  ///< [deg] sensor tilt down from the horizon, drawn between these
  float tilt_max = 35.0f;
  float distance_min = 1.3f;  ///< [m] a piece's distance from the sensor, drawn between these
  float distance_max = 4.0f;
  float tof_probability = 0.0f;  ///< chance the scene is taken by the time-of-flight profile (sensorProfile("tof"))
  float arrangement_probability =
      0.0f;  ///< chance a piece comes in a touching arrangement (against a wall, chairs under a table, ...)
  float on_top_probability =
      0.0f;  ///< chance a piece carries things lying on its main surface (books, boxes, pillows, a blanket)
  float fused_probability = 0.0f;  ///< chance the scene is one unorganized cloud fused from several views and decimated
  int fused_views = 4;             ///< views a fused scene is made of
  float density_min = 100.0f;      ///< [1/m^2] a fused scene's points per square metre of surface, drawn between these
  float density_max = 2000.0f;
  float viewpoint_probability = 0.5f;  ///< chance a fused scene keeps a VIEWPOINT (else: world frame, z up)
  static std::vector<ParamSpec> describe();
};

/// Where a scene's pieces come from when not from the built-in library (parametric pieces and
/// resources/meshes): corpus entries (resources/corpus), read from `catalog_dir`. Meshes are
/// loaded once and kept.
struct PieceSource {
  std::string catalog_dir;
  std::vector<CorpusPiece> furniture;           ///< pieces of the six classes
  std::vector<CorpusPiece> distractors;         ///< pieces of class "distractor"
  std::map<std::string, FurnitureModel> cache;  ///< by CorpusPiece::id()
  const FurnitureModel& model(const CorpusPiece& piece);
};

struct SimulatedScene {
  Room room;
  SimulatedView view;        ///< organized: the one view; fused: the first view's pose, `cloud` the fused cloud
  SensorParams sensor;       ///< the sensor that took it (its intrinsics go into the ground truth)
  bool fused = false;        ///< unorganized, fused from `fused_poses` and decimated
  float density = 0.0f;      ///< [1/m^2] fused: the decimation's target density
  bool world_frame = false;  ///< fused without VIEWPOINT: points in the world frame (z up, floor at z = 0)
  std::vector<Eigen::Isometry3f> fused_poses;
};

/// A simulated room seen by one sensor. `source` (may be null) gives corpus pieces instead of
/// the built-in library; `mesh_dir` the bundled meshes otherwise.
SimulatedScene simulateScene(const ScenesParams& params, const SensorParams& sensor, std::uint64_t seed,
                             const std::string& mesh_dir, PieceSource* source = nullptr);

/// Views on a circle around `piece` (already loaded, e.g. from the corpus), as simulateViews.
ViewSet simulateViewsOf(const FurnitureModel& piece, const ViewsParams& params, const SensorParams& sensor,
                        std::uint64_t seed);

/// Thins a cloud to about `density` points per square metre of surface, evenly spread (as a room
/// scan's mesh vertices are): Poisson-disk thinning in a seeded random order. Unorganized.
Cloud decimate(const Cloud& cloud, float density, std::uint64_t seed);

/// Registration error of estimated sensor poses against the true ones, measured where it matters,
/// at `point` (the object): the displacement of the point by est * true^-1 and that transform's
/// rotation angle. With `remove_gauge`, after taking out the one x, y, yaw offset common to all
/// views (views alone cannot tell where the world's origin is, only their VIEWPOINTs can).
struct PoseErrorAt {
  double translation = 0.0;                          ///< [m]
  double rotation_deg = 0.0;                         ///< [deg]
  Eigen::Vector3d offset = Eigen::Vector3d::Zero();  ///< the point's displacement (its norm is `translation`) [m]
  double yaw_deg = 0.0;                              ///< the rotation's part about z, signed [deg]
};
std::vector<PoseErrorAt> poseErrorsAt(const std::vector<Eigen::Isometry3f>& estimated,
                                      const std::vector<Eigen::Isometry3f>& truth, const Eigen::Vector3f& point,
                                      bool remove_gauge);

/// Ground truth as JSON text (see docs/SIMULATOR.md for the fields).
std::string viewsGroundTruthJson(const ViewSet& set, const std::vector<std::string>& files, std::uint64_t seed);
std::string sceneGroundTruthJson(const SimulatedScene& scene, const std::string& file, std::uint64_t seed);

}  // namespace fg::sim
