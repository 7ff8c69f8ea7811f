// The model file, version 1 (docs/MODEL_FORMAT.md, resources/schema/fgm-1.schema.json): one JSON
// file per piece of furniture (NAME.fgm.json) and its merged cloud (NAME.pcd) by relative path.
#pragma once

#include <cstddef>

#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "furnigraph/cloud.h"
#include "furnigraph/graph.h"
#include "furnigraph/io.h"

namespace fg {

constexpr const char* kModelFormat = "furnigraph-model";
constexpr int kModelVersion = 1;
/// Limits of a model file (docs/MODEL_FORMAT.md "Limits"), checked before anything else is done with
/// its contents: arrays and objects nested deeper than this are refused before the document is parsed
/// (the JSON library's writer and comparisons recurse), and a model has at most this many nodes and
/// subgraphs (the detector's assignment is cubic in the nodes of a type).
constexpr int kMaxModelNesting = 64;
constexpr std::size_t kMaxModelNodes = 256;
constexpr std::size_t kMaxModelSubgraphs = 64;

/// Where a model's data came from (one entry per source view).
struct ModelSource {
  std::string file;
  Eigen::Isometry3f transform = Eigen::Isometry3f::Identity();  ///< final: the view's points -> the model frame
  std::string registration;  ///< JSON text of the view's registration result ("" if none)
};

struct FurnitureModelFile {
  std::string name;
  std::string cls;    ///< furniture class ("chair", ...)
  std::string cloud;  ///< merged cloud, relative to the model file ("" if none)
  FurnitureGraph graph;
  std::string parameters = "{}";  ///< JSON text: the parameters used (extraction, graph, ...)
  std::string tool;               ///< "furnigraph 0.1.0"
  std::string date;               ///< ISO 8601
  std::vector<ModelSource> sources;
};

/// Reads and validates a model file; InputError names the file and the first problem with its
/// JSON path ("nodes[3].features.area: expected a number"); newer versions are refused.
FurnitureModelFile readModel(const std::string& path);
/// Parses model JSON text (`source` names it in messages).
FurnitureModelFile parseModel(const std::string& json, const std::string& source);
/// The JSON text of a model.
std::string modelToJson(const FurnitureModelFile& model);
/// Writes atomically; refuses to replace an existing file unless `overwrite`. With `set`, the file joins
/// it (put in place by set->commit()).
void writeModel(const FurnitureModelFile& model, const std::string& path, bool overwrite, OutputSet* set = nullptr);

/// Writes the model and its merged cloud (`model.cloud`, beside `path`, binary-compressed PCD) as one
/// OutputSet: both or neither; neither replaces an existing file unless `overwrite`. With `set`, both
/// join it (the caller commits, e.g. with a report beside them).
void writeModelAndCloud(const FurnitureModelFile& model, const Cloud& cloud, const std::string& path, bool overwrite,
                        OutputSet* set = nullptr);

/// Now in ISO 8601 UTC ("2026-12-15T08:00:00Z"); SOURCE_DATE_EPOCH, when set, fixes it (reproducible models).
std::string isoNow();

}  // namespace fg
