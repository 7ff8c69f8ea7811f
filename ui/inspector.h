// The detection inspector (issue 8): a scene (or a folder of scenes) against a model library —
// the scene's components coloured by type, each detection as a labelled box, Table 6.1 and
// Table 6.2, thresholds that re-run only the matching, ground truth when the simulator wrote it,
// the JSON report and a screenshot. Detection runs off the GUI thread through core.
#pragma once

#include <memory>

#include <QGraphicsView>
#include <QMainWindow>
#include <QStringList>

#include "cloud_view.h"
#include "furnigraph/detect.h"
#include "furnigraph/evaluate.h"
#include "furnigraph/io.h"
#include "furnigraph/level.h"
#include "inspector_models.h"
#include "job_runner.h"
#include "session.h"

class QCheckBox;
class QLabel;
class QProgressBar;
class QTimer;
class QListWidget;
class QSlider;
class QTableView;

namespace fg::ui {

/// Fig. 6.3–6.4 as a drawing: the model subgraph (left) beside the scene graph (right), the node
/// assignment as lines labelled with each pair's similarity; unmatched nodes and components marked.
class ComparisonGraphView : public QGraphicsView {
  Q_OBJECT
 public:
  explicit ComparisonGraphView(QWidget* parent = nullptr);
  /// Draws subgraph `subgraph` (-1: the best, else the first) of comparison (graph, model).
  void show(const InspectedScene& s, int graph, int model, int subgraph = -1);
  int assignmentLines() const { return lines_; }

 protected:
  void resizeEvent(QResizeEvent* event) override;

 private:
  /// A node (model) or component (scene) of type `t` at `at`, labelled, grey when `dim`.
  void addNode(ComponentType t, const QPointF& at, const QString& text, bool dim);
  /// The assignment line from model node `p` to scene component `q` and its similarity's plate.
  void addMatch(const QPointF& p, const QPointF& q, int i, float similarity);
  QGraphicsScene* scene_;
  int lines_ = 0;
};

class InspectorWindow : public QMainWindow {
  Q_OBJECT
 public:
  explicit InspectorWindow(QWidget* parent = nullptr);
  ~InspectorWindow() override;

  /// Loads a model library (every *.fgm.json of `dir`; broken files are listed, the rest used).
  /// Returns "" or the error (the current library stays).
  QString setModels(const QString& dir);
  /// Opens one scene (PCD, PLY, depth PNG), levels it and detects, off the GUI thread; emits
  /// sceneDone or failed. The scene shown stays until the new one is ready.
  void openScene(const QString& path);
  /// Every scene (*.pcd, *.ply) of a folder, sorted; opens the first. "" or the error.
  QString openFolder(const QString& dir);
  void next();
  void previous();
  /// Re-runs only the matching (not the extraction) with these thresholds.
  void setThresholds(float candidate, float detection);
  /// Turns the verification against the sensor on or off (docs/DETECTION.md "Verification": each
  /// detection posed, its front drawn as an arrow) and re-runs the matching.
  void setVerify(bool on);
  bool verifying() const { return params_.verify; }
  void setInteractive(bool on) { interactive_ = on; }
  /// Intrinsics for depth images (PNG); File > Depth image intrinsics edits them.
  void setIntrinsics(const DepthIntrinsics& k) { intrinsics_ = k; }
  const DepthIntrinsics& intrinsics() const { return intrinsics_; }
  void cancel();

  /// The report of the scene shown (core's sceneReportJson, as `furnigraph-cli detect --json`
  /// writes per scene). Writes atomically; refuses to replace a file unless `overwrite`.
  QString exportReport(const QString& path, bool overwrite);
  QString reportJson() const;

  const DetectionResult& result() const { return result_; }
  const ModelLibrary& library() const { return library_; }
  bool hasTruth() const { return has_truth_; }
  /// Selects detection `k` in the table, as a click does: its box and components are highlighted
  /// in 3D and the camera frames it.
  void showDetection(int k);
  /// The detection selected in the table (-1: none).
  int selectedDetection() const { return selected_; }
  /// Why the JSON beside the scene was not taken as its ground truth ("" if there was none, or it was).
  QString truthNote() const { return truth_note_; }
  const SceneJudgement& judgement() const { return judgement_; }
  QString scenePath() const { return scene_; }
  QStringList scenes() const { return scenes_; }
  int sceneIndex() const { return index_; }
  /// Running precision and recall over the scenes judged so far (each scene counted once).
  const EvaluationTally& tally() const { return tally_; }
  DetectionsModel* detectionsModel() const { return detections_model_; }
  SimilarityModel* similarityModel() const { return similarity_model_; }
  ComparisonModel* comparisonModel() const { return comparison_model_; }
  ComparisonGraphView* comparisonGraph() const { return comparison_graph_; }
  CloudView* view() const { return view_; }
  QString statusText() const;
  bool busy() const { return jobs_.busy(); }
  /// Blocks until the scene being loaded is shown (tests).
  void waitForJobs();

 signals:
  void sceneDone(const QString& path);
  void failed(const QString& message);

 private:
  void drawScene();      ///< the 3D view: components, boxes and labels, the selected detection highlighted
  void showTally();      ///< the ground-truth panel and the status line
  int selected_ = -1;    ///< the detection selected (its row), -1: none
  bool framing_ = true;  ///< selecting a detection frames it (not while a new scene selects its first)

  struct Job;
  void onJobDone(std::shared_ptr<Job> job);
  /// The thresholds, the verify switch, the tally and the library's problems (a dock's widget).
  QWidget* buildControls();
  void buildDocks(QWidget* controls);
  void buildMenus();
  /// File > Depth image intrinsics: a dialog for intrinsics_.
  void askIntrinsics();
  void showResult();
  void judge();
  void showError(const QString& m);
  void showLibraryProblems();
  void selectDetection(int k);

  CloudView* view_;
  QLabel* status_;
  QLabel* tally_label_;
  QProgressBar* progress_;
  QTimer* poll_;
  QSlider* candidate_;
  QSlider* detection_;
  QLabel* candidate_label_;
  QLabel* detection_label_;
  QCheckBox* verify_;
  QListWidget* problems_;
  QTableView* detections_view_;
  QTableView* similarity_view_;
  QTableView* comparison_view_;
  DetectionsModel* detections_model_;
  SimilarityModel* similarity_model_;
  ComparisonModel* comparison_model_;
  ComparisonGraphView* comparison_graph_;

  ModelLibrary library_;
  QString models_dir_;
  DetectionParams params_;
  ExtractionParams extraction_;
  DepthIntrinsics intrinsics_;
  Cloud cloud_;  ///< the levelled scene
  LevelResult level_;
  DetectionResult result_;
  QString scene_;
  QStringList scenes_;
  int index_ = -1;
  bool has_truth_ = false;
  QString truth_note_;
  SceneTruth truth_;
  SceneJudgement judgement_;
  EvaluationTally tally_;
  QStringList tallied_;  ///< scenes already in tally_
  JobRunner jobs_;
  bool interactive_ = true;
  double scene_ms_ = 0;
};

}  // namespace fg::ui
