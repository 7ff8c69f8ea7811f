// Judging detections against a simulated scene's ground truth (docs/SIMULATOR.md "Ground truth
// JSON"; the rules are in docs/DETECTION.md "Evaluation"): true and false positives, misses, and
// the per-class counts behind precision, recall, F1 and the confusion matrix.
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "furnigraph/detect.h"

namespace fg {

struct TruthObject {
  std::uint32_t id = 0;
  std::string kind;  ///< "furniture", "distractor", "clutter" (floor and walls are not kept)
  std::string cls;   ///< class name; "distractor:<name>" for distractors, "clutter"
  std::string instance;
  std::string split = "tune";  ///< the corpus split of its design (resources/corpus): "tune" or "validation"
  OrientedBox box;             ///< world frame; yaw: the piece's front faces (sin yaw, -cos yaw)
  float main_height = 0.0f;    ///< [m] of its main surface (0: unknown, a catalog mesh)
  Eigen::Isometry3f pose = Eigen::Isometry3f::Identity();  ///< local -> world
  bool has_main_part = false;     ///< parametric pieces: the part that gives the main H component
  Eigen::AlignedBox3f main_part;  ///< its local box
  std::size_t pixels = 0;         ///< returns in the scene
  std::size_t main_pixels = 0;    ///< returns on the top of the main part (counted from the cloud's labels)
  float main_area = 0.0f;         ///< [m^2] of that top the sensor sees: the footprints of those returns
  float main_share = 0.0f;        ///< main_area / the top's area, at most 1 (1 when it cannot be measured)
  bool expected = false;          ///< visible enough that a detector should find it
  bool expected_given = false;    ///< a hand annotation states `expected` itself (markExpected keeps it)
};

struct SceneTruth {
  std::string file;  ///< the scene's PCD, as the JSON names it
  /// The sensor's pinhole intrinsics (`sensor.intrinsics`; the simulator's defaults when absent).
  double fx = 525.0, fy = 525.0, cx = 319.5, cy = 239.5;
  bool organized = true;  ///< `cloud.organized` (false: a fused, decimated cloud)
  std::string up;         ///< "+z" when the points are in the world frame without a VIEWPOINT; "" otherwise
  std::vector<TruthObject> objects;
  std::string split_name;  ///< the file's own `split` (annotations of real clouds: "real"); "" when not given
  /// `split_name` when given; else "validation" when any piece of furniture or distractor in it is a validation design,
  /// else "tune".
  std::string split() const;
};

struct EvaluationParams {
  std::size_t min_pixels = 1500;      ///< an object with fewer returns need not be found
  std::size_t min_main_pixels = 300;  ///< ... nor one whose main surface shows fewer (parametric pieces)
  float min_main_share = 0.0f;        ///< ... nor one that shows less of its main surface's area (0-1)
  float margin = 0.15f;               ///< [m] a detection's centre this far outside a true box still hits it

  static std::vector<ParamSpec> describe();
};

/// Reads a scene's ground truth: a simulator scene's (scene_NNN.json, "furnigraph-sim-scene") or a
/// hand annotation of a real cloud ("furnigraph-annotation": per object its box `center`, `size`
/// as [width, depth, height], `yaw` with the front facing (sin yaw, -cos yaw), and `expected`;
/// docs/DETECTION.md "Real clouds"). InputError names the file and the problem.
SceneTruth readSceneTruth(const std::string& path);

/// Counts the main-surface returns of every object from the labels of the (levelled) scene and
/// decides which objects are expected.
void markExpected(SceneTruth& truth, const Cloud& scene, const EvaluationParams& params);

enum class Verdict { TruePositive, FalsePositive, Ignored };
const char* verdictName(Verdict v);  ///< "true_positive", "false_positive", "ignored"

struct JudgedDetection {
  Verdict verdict = Verdict::FalsePositive;
  int truth = -1;           ///< the object it hits (index into SceneTruth::objects), -1 none
  std::string truth_class;  ///< that object's class, "background" when none
};

struct SceneJudgement {
  std::vector<JudgedDetection> detections;  ///< one per detection
  std::vector<int> missed;                  ///< expected objects of the library's classes no detection found
};

/// Greedy by score: a detection hits the object whose (margin-grown) floor box holds its centre,
/// the nearest if several; the first correct-class detection of an expected object is a true
/// positive, of an object not expected it is ignored, anything else is a false positive.
SceneJudgement judgeDetections(const std::vector<Detection>& detections, const SceneTruth& truth,
                               const std::vector<std::string>& library_classes, const EvaluationParams& params);

/// Why an expected piece was missed: the furthest stage a scene graph whose H lies on it (its centre
/// within the margin-grown floor box) reached with a model of the piece's class. `kind` is one of
/// "no_plane" (no scene H on it), "not_candidate" (Table 6.1), "ruled_out" (every subgraph, Table
/// 6.2 and the rules), "below_threshold", "secondary" (its H is secondary to a larger one),
/// "suppressed" (a duplicate of a better detection), "taken" (another class won its graph).
struct MissReason {
  std::string kind, text;  ///< text: one line with the model and the numbers
};
MissReason whyMissed(const DetectionResult& result, const ModelLibrary& library, const TruthObject& piece,
                     const EvaluationParams& params, const DetectionParams& detection);

/// How far a true positive's box is from its piece's: the centre on the floor, the sides
/// (horizontal sides matched longest to longest, as detections do not yet say which side is the
/// width), and the direction of the longer horizontal side (modulo 180 degrees).
struct PoseError {
  float center = 0.0f;      ///< [m] on the floor
  float side_long = 0.0f;   ///< [m] |detected - true|, longer horizontal side
  float side_short = 0.0f;  ///< [m] shorter horizontal side
  float height = 0.0f;      ///< [m]
  float axis_deg = 0.0f;    ///< [deg] 0-90; pieces with two sides within 5 % of each other: 0 (no axis)
};
PoseError poseError(const OrientedBox& detected, const OrientedBox& truth);

/// Counts over scenes.
struct ClassCounts {
  std::size_t tp = 0, fp = 0, fn = 0;
  double precision() const { return tp + fp ? double(tp) / double(tp + fp) : (fn ? 0.0 : 1.0); }
  double recall() const { return tp + fn ? double(tp) / double(tp + fn) : 1.0; }
  double f1() const {
    const double p = precision(), r = recall();
    return p + r > 0 ? 2 * p * r / (p + r) : 0.0;
  }
};

struct EvaluationTally {
  std::map<std::string, ClassCounts> per_class;  ///< the library's classes
  ClassCounts overall;
  /// confusion[true class][detected class]: true class "background"/"distractor"/"clutter" for
  /// false positives on no object, detected class "missed" for misses.
  std::map<std::string, std::map<std::string, std::size_t>> confusion;
  void add(const SceneJudgement& j, const std::vector<Detection>& detections, const SceneTruth& truth);
};

}  // namespace fg
