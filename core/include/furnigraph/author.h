// The authoring pipeline (thesis §3.4, §5.2–5.3; docs/AUTHORING.md): partial views of one piece of
// furniture -> levelled -> object segmented -> registered (ICP) -> merged -> components -> graph
// with its front, weights and uncertainties. The CLI's `author` and the GUI's workbench run this.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "furnigraph/components.h"
#include "furnigraph/graph.h"
#include "furnigraph/level.h"
#include "furnigraph/model.h"
#include "furnigraph/register.h"
#include "furnigraph/segment.h"

namespace fg {

struct AuthorParams {
  LevelParams level = [] {
    LevelParams p;
    p.mode = LevelMode::Force;  // every view's floor is refitted: it fixes z, roll and pitch exactly
    return p;
  }();
  SegmentParams segment;
  RegistrationParams registration;
  ExtractionParams extraction;
  GraphParams graph;
  float min_eps_share = 1.0f;  ///< a measured ε is at least this share of the default (authoring views are closer and
                               ///< less noisy than scenes; docs/DETECTION.md)
  float full_view_area_share = 0.85f;  ///< a view sees a component fully when it has this share of its area
  float min_node_share = 0.01f;        ///< components with fewer of the merged components' points make no node
  bool join_clusters = true;  ///< a view's clusters inside the box where the other views see the object join its object
                              ///< (segmentObject's extent)
  std::optional<Eigen::Vector2f> front;  ///< xy direction the front faces; default: towards the first view

  static std::vector<ParamSpec> describe();  ///< the pipeline's own fields (min-eps-share, ...)
};

/// What happened to one view before registration.
struct AuthorView {
  std::string name;
  Eigen::Isometry3f given_pose = Eigen::Isometry3f::Identity();  ///< the file's VIEWPOINT
  LevelResult level;
  bool has_object = false;
  SegmentResult segment;
  std::string problem;                                           ///< why the view has no object ("" if it has one)
  Eigen::Isometry3f final_pose = Eigen::Isometry3f::Identity();  ///< sensor frame -> model frame, after ICP
};

/// How a node's uncertainty was found (§5.3.2).
struct NodeUncertainty {
  int node = 0;
  int full_views = 0;     ///< views in which the component was fully visible
  bool measured = false;  ///< false: the defaults
};

struct AuthorResult {
  std::vector<AuthorView> views;  ///< in input order
  Eigen::Vector3f focus = Eigen::Vector3f::Zero();
  RegistrationResult registration;  ///< its `merged` is the model's cloud
  ExtractionResult extraction;      ///< on the merged cloud
  FurnitureGraph graph;
  std::vector<NodeUncertainty> uncertainty;
  double level_ms = 0, segment_ms = 0, register_ms = 0, extract_ms = 0, graph_ms = 0, total_ms = 0;
};

/// Runs the pipeline on `views` (the clouds as loaded: sensor frame and VIEWPOINT; they are
/// levelled in place). `roi` (world frame) selects the object instead of the views' focus.
/// Throws InputError (naming the view) when a view cannot be levelled, when no view has an object or
/// none registers, and when the merged cloud has no horizontal plane; CancelledError on cancel.
AuthorResult authorModel(std::vector<Cloud>& views, const std::vector<std::string>& names,
                         const AuthorParams& params = {}, const Eigen::AlignedBox3f* roi = nullptr,
                         Progress* progress = nullptr);

/// The first half of authorModel: levelled, segmented, registered and merged (`registration.merged`);
/// no components, no graph.
AuthorResult registerViewsOf(std::vector<Cloud>& views, const std::vector<std::string>& names,
                             const AuthorParams& params = {}, const Eigen::AlignedBox3f* roi = nullptr,
                             Progress* progress = nullptr);

/// The second half of authorModel, stage by stage, on the result of registerViewsOf (the GUI re-runs
/// only what a parameter change touches). Step 4: the components of `r.registration.merged`
/// (r.extraction; the graph is cleared). Throws InputError when there is no horizontal plane.
void extractModelComponents(AuthorResult& r, const AuthorParams& params, Progress* progress = nullptr);
/// Step 5: the graph of r.extraction (front, nodes, edges, subgraphs, weights) and the uncertainties
/// measured in the single views. `views` are the levelled clouds registerViewsOf left.
void buildModelGraph(AuthorResult& r, const std::vector<Cloud>& views, const AuthorParams& params,
                     Progress* progress = nullptr);

/// JSON text of every parameter of the pipeline: {"level":{...},"segment":..,"registration":..,
/// "extraction":..,"graph":..,"author":..} (the model file's `parameters`).
std::string authorParamsJson(const AuthorParams& params);
/// Sets the parameters found in such JSON text (unknown keys are errors, missing keys keep their value).
void authorParamsFromJson(const std::string& json, AuthorParams& params, const std::string& source);
/// JSON text of one view's registration (the model file's sources[].registration).
std::string viewRegistrationJson(const ViewRegistration& r);
/// A source file's path as the model file at `model_path` records it: relative to the model's
/// folder, as its cloud is (the names stay true when the folder moves with its views).
std::string sourcePathFor(const std::string& file, const std::string& model_path);
/// The same sources, recorded for a model file at `from`, re-expressed for one saved at `to`
/// (absolute paths stay as they are).
void rebaseSources(FurnitureModelFile& m, const std::string& from, const std::string& to);
/// The model file of an authoring run: `graph` (the run's or an edited one), the parameters, one
/// source per view (`view_files` as they should be recorded), the tool and today's date.
FurnitureModelFile makeModelFile(const AuthorResult& r, const FurnitureGraph& graph, const AuthorParams& params,
                                 const std::string& name, const std::string& cls,
                                 const std::vector<std::string>& view_files);

/// ε per node and feature (§5.3.2; METHOD.md): the largest difference between the feature measured in a
/// single view where the component is fully visible and the merged model's; the defaults otherwise.
/// `per_view` holds each view's components (in the model frame).
std::vector<NodeUncertainty> measureUncertainty(FurnitureGraph& graph,
                                                const std::vector<std::vector<Component>>& per_view,
                                                const AuthorParams& params);

}  // namespace fg
