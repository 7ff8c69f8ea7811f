// Pieces shared by the furnigraph-cli commands.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "furnigraph/cloud.h"
#include "furnigraph/io.h"
#include "furnigraph/params.h"
#include "furnigraph/progress.h"

namespace fg {
struct FurnitureModelFile;
struct LevelResult;
}  // namespace fg

namespace fg::cli {

using fg::FurnitureModelFile;

struct GlobalOptions {
  bool quiet = false;
  bool progress = false;  ///< force the progress line even when stderr is not a terminal
};

/// Options of every command that reads clouds (depth-image intrinsics, size limit).
struct InputOptions {
  DepthIntrinsics intrinsics;
  std::string color;  ///< colour image for a depth image
  std::size_t max_points = LoadOptions{}.max_points;
  void add(CLI::App* app);
  Cloud load(const std::string& path) const;
};

/// Adds one --flag per ParamSpec, writing into `params` (a Params struct of that table).
void addParamOptions(CLI::App* app, const std::vector<ParamSpec>& specs, void* params, const std::string& group);

/// A progress line on stderr ("\r[stage] 42%"), only when stderr is a terminal (or --progress) and not --quiet.
std::unique_ptr<Progress> makeProgress(const GlobalOptions& g);

using fg::OutputFolder;

/// The JSON text of `doc` (indent 2, a final newline); text that is not UTF-8 (a file name) is written
/// printable (fg::printable) rather than refused.
std::string dumpJson(const nlohmann::json& doc);

/// Writes `text` to standard output and flushes it; OutputError (exit 3) when it cannot be written.
void writeStdout(const std::string& text);

/// "-" prints to stdout; otherwise atomically, or into `set` (put in place by its commit()).
void writeJson(const nlohmann::json& doc, const std::string& path, bool overwrite, OutputSet* set = nullptr);

nlohmann::json toJson(const Eigen::Vector3f& v);
nlohmann::json toJson(const Eigen::Isometry3f& m);  ///< 4x4 row-major

/// The values of a Params struct as a JSON object keyed by the parameters' names.
nlohmann::json paramsJson(const std::vector<ParamSpec>& specs, const void* params);

/// checkOutputPath for each path ("" and "-" skipped): before any work, so that a long run does not
/// end in a refusal.
void checkOutputs(const std::vector<std::string>& paths, bool force);

/// Refuses (InputError) a model path not ending in .fgm.json, a name that is no plain file name, a
/// class that is not UTF-8, or a model or NAME.pcd beside it that checkOutputPath refuses.
void checkModelOutput(const std::string& out, const std::string& name, const std::string& cls, bool force);

/// Prints each of the levelling's warnings (LevelResult::warnings) on stderr, as
/// "furnigraph-cli: warning: FILE: ...", with --quiet too (like a model library's warnings).
void printLevelWarnings(const std::string& file, const LevelResult& r);

/// Prints a model readably (model show, model build, author).
void printModel(const FurnitureModelFile& m);

// Commands.
void addAuthorCommands(CLI::App& app, const GlobalOptions& g);  ///< register, author
void addInfoCommand(CLI::App& app, const GlobalOptions& g);
void addLevelCommand(CLI::App& app, const GlobalOptions& g);
void addSimulateCommand(CLI::App& app, const GlobalOptions& g);
void addExtractCommand(CLI::App& app, const GlobalOptions& g);
void addModelCommand(CLI::App& app, const GlobalOptions& g);
void addDetectCommands(CLI::App& app, const GlobalOptions& g);  ///< detect, evaluate

/// A data folder ("meshes", "models"): `given` if not empty, else the installed one, else the source tree's.
std::string dataDir(const std::string& given, const std::string& what);

}  // namespace fg::cli
