// AuthorSession: the state of one authoring session in the workbench (issue 7) — the views, the
// pipeline's parameters and results stage by stage, the model graph the user edits (with undo), and
// saving it. No widgets: the panels and item models observe it. Core does all the work; the
// session only runs it off the GUI thread and keeps what does not depend on a changed parameter.
#pragma once

#include <memory>

#include <QObject>
#include <QStringList>
#include <QUndoStack>

class QTimer;

#include "furnigraph/author.h"
#include "furnigraph/cloud.h"
#include "furnigraph/graph.h"
#include "furnigraph/model.h"
#include "job_runner.h"

namespace fg::ui {

/// How far the pipeline has run on the current views and parameters.
enum class Stage {
  Empty = 0,       ///< no views
  Loaded = 1,      ///< views loaded (sensor frame, VIEWPOINT)
  Registered = 2,  ///< levelled, segmented, registered, merged
  Extracted = 3,   ///< components of the merged cloud
  Graphed = 4,     ///< the model graph (then edited by the user)
};
QString stageName(Stage s);

/// The parameter groups of the pipeline (the pipeline panel's sections); a change of one
/// invalidates its stage and the ones after it.
enum class ParamGroup { Level, Segment, Registration, Extraction, Graph, Author };
QString paramGroupName(ParamGroup g);
std::vector<ParamSpec> paramSpecs(ParamGroup g);
void* paramsOf(AuthorParams& p, ParamGroup g);
/// The first stage a change in `g` invalidates (its results and all later ones are stale).
Stage stageOf(ParamGroup g);

/// The model name new views propose: the views' folder (several views of one folder) or the
/// view's file name, made a plain name ("model" when nothing is left).
QString proposedModelName(const QStringList& view_paths);
/// The class a model name suggests ("sofa_2" -> couch, "coffee_table" -> center_table), or "".
QString proposedModelClass(const QString& name);

class AuthorSession : public QObject {
  Q_OBJECT
 public:
  explicit AuthorSession(QObject* parent = nullptr);
  ~AuthorSession() override;

  // --- views ---
  /// Replaces the views (clouds as loaded: sensor frame and VIEWPOINT) and starts a new session:
  /// every result, the graph, its undo history and model file go; name and class are proposed.
  void setViews(const QStringList& paths, std::vector<Cloud> clouds);
  const QStringList& viewPaths() const { return paths_; }
  int viewCount() const { return int(raw_.size()); }
  const std::vector<Cloud>& rawViews() const { return raw_; }
  /// The views after registerViewsOf (levelled, world frame); empty before Registered.
  const std::vector<Cloud>& levelledViews() const { return levelled_; }

  // --- parameters ---
  const AuthorParams& params() const { return params_; }
  /// Sets one parameter; the stages it feeds become stale (results stay shown until re-run).
  /// Throws InputError while a run is in progress (the run reads its own copy: the change would
  /// be lost when it ends) or for an unknown name.
  void setParam(ParamGroup g, const std::string& name, double value);
  void setParams(const AuthorParams& p);  ///< the same refusal while a run is in progress

  // --- pipeline ---
  Stage stage() const { return stage_; }
  /// The furthest stage whose results are held (>= stage(); later ones are stale after a change).
  Stage shownStage() const { return shown_; }
  const AuthorResult& result() const { return result_; }
  /// Runs the stages from the first stale one up to `target`, off the GUI thread. Emits progress,
  /// then finished (with the stage reached), failed (one line) or cancelled; the session's state
  /// changes only when a run succeeds.
  void run(Stage target);
  void cancel();
  bool busy() const { return jobs_.busy(); }
  /// Blocks until a run ends (tests, closing).
  void waitForRun();
  double lastRunMs() const { return last_run_ms_; }

  // --- the model graph ---
  const FurnitureGraph& graph() const { return graph_; }
  bool hasGraph() const { return !graph_.nodes.empty(); }
  QUndoStack* undoStack() { return &undo_; }
  /// Applies an edit (a function of core's graph_edit.h) as one undoable command. Returns "" or
  /// the edit's refusal (the graph is then unchanged; also while a run is in progress, which may
  /// replace the graph when it ends). `merge_id` >= 0 merges consecutive commands
  /// of that id (a spin box stepping one value).
  QString edit(const QString& text, const std::function<void(FurnitureGraph&)>& fn, int merge_id = -1);
  /// Replaces the graph without undo (used by the undo commands).
  void setGraph(const FurnitureGraph& g);
  /// Puts back a graph saved in a project (after the pipeline re-ran): no undo history, the model
  /// file it belongs to, and whether it had unsaved edits.
  void restoreGraph(const FurnitureGraph& g, const QString& model_path, bool dirty);

  QString modelName() const { return name_; }
  QString modelClass() const { return cls_; }
  void setModelName(const QString& name, const QString& cls);
  /// Saves NAME.fgm.json + NAME.pcd (core's makeModelFile/writeModelAndCloud). Throws InputError.
  void saveModel(const QString& path, bool overwrite);
  /// Opens a model file for editing: its graph and its cloud (if found) replace the session.
  void openModel(const QString& path);
  QString modelPath() const { return model_path_; }
  /// Unsaved edits or an unsaved new graph.
  bool dirty() const { return dirty_; }

 signals:
  void viewsChanged();
  void paramsChanged();
  void stageChanged();
  void progress(double fraction, const QString& stage);
  void finished(fg::ui::Stage reached);
  void failed(const QString& message);
  void cancelled();
  void graphChanged();
  void dirtyChanged(bool dirty);
  /// Something the user should know about an edit (an edit that reset hand-set weights).
  void notice(const QString& message);

 private:
  struct RunOutput;
  void onRunFinished(RunOutput& out);
  void setDirty(bool d);

  QStringList paths_;
  std::vector<Cloud> raw_;
  std::vector<Cloud> levelled_;
  AuthorParams params_;
  AuthorResult result_;
  Stage stage_ = Stage::Empty;
  Stage shown_ = Stage::Empty;
  FurnitureGraph graph_;
  QUndoStack undo_;
  QString name_ = QStringLiteral("model"), cls_;  // cls_ "": none proposed yet (the save dialog asks)
  QString model_path_;
  FurnitureModelFile opened_;  ///< the model file the graph came from (openModel), else empty
  bool dirty_ = false;
  JobRunner jobs_;
  QTimer* poll_ = nullptr;
  double last_run_ms_ = 0;
};

}  // namespace fg::ui

Q_DECLARE_METATYPE(fg::ui::Stage)
