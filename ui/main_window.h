// The FurniGraph main window: thin; each tool lives in its own class (issue 7 adds the panels).
#pragma once

#include <QMainWindow>
#include <QString>

#include <memory>

#include "cloud_view.h"
#include "display.h"
#include "furnigraph/cloud.h"
#include "furnigraph/level.h"
#include "message_log.h"
#include "project.h"
#include "session.h"

class QLabel;
class QActionGroup;
class QComboBox;
class QMenu;
class QTableView;
class QTimer;
class QTabWidget;

namespace fg::ui {

/// What a background load produces.
struct LoadedCloud {
  QString path;
  Cloud cloud;
  LevelCheck level;
  QString error;  ///< empty on success
  QString note;   ///< what was done (e.g. "levelled on the floor ...")
  Pose sensor;    ///< the VIEWPOINT the file had (the points are shown in the world frame)
  double ms = 0;
  QStringList view_paths;    ///< the files of a load (not of levelling)
  std::vector<Cloud> views;  ///< each as loaded (sensor frame, VIEWPOINT): the authoring session's views
  std::shared_ptr<const PreparedCloud> display;  ///< `cloud` prepared for the 3D view (off the GUI thread)
};

class GraphEditor;
class HistogramPlot;
class PipelinePanel;
class ProjectionView;
class ViewsModel;
class ComponentsModel;
class SubgraphModel;
class FeatureWeightsModel;

class MainWindow : public QMainWindow {
  Q_OBJECT
 public:
  explicit MainWindow(QWidget* parent = nullptr);
  ~MainWindow() override;

  /// Loads a cloud off the GUI thread; emits cloudLoaded or loadFailed. The current cloud stays
  /// shown until the new one is ready, and stays if loading fails.
  void openCloud(const QString& path);
  /// Opens several views of one scene (each brought into the world frame by its VIEWPOINT) and
  /// shows them together; the label field is replaced by the view's index.
  /// Opens views as one new session; with unsaved edits it first asks Save / Discard / Cancel.
  void openViews(const QStringList& paths);
  /// Levels the current cloud off the GUI thread (Tools > Level).
  void levelCurrent();
  /// Message boxes for errors (off in tests and --screenshot: errors only go to the signal).
  /// Off also stops the autosave timer (headless runs leave no recovery file).
  void setInteractive(bool on);
  bool busy() const;
  /// Colours the view (and checks the matching View menu action).
  void setColorMode(ColorMode mode);

  CloudView* view() const { return view_; }
  AuthorSession* session() const { return session_; }
  MessageLog* messageLog() const { return log_; }
  /// The window's geometry and docks from the settings (QSettings "workbench/..."), saved again on
  /// close; without saved ones the window fills most of the screen. The program calls it; tests
  /// and --screenshot do not, so they are laid out the same every time.
  void restoreLayout();
  /// View > Reset layout: every dock back where and as large as it starts.
  void resetLayout();
  GraphEditor* graphEditor() const { return graph_; }
  PipelinePanel* pipeline() const { return pipeline_; }
  HistogramPlot* histogram() const { return histogram_; }
  ProjectionView* projections() const { return projections_; }
  QTableView* componentsTable() const { return components_view_; }
  QTableView* viewsTable() const { return views_view_; }
  ViewsModel* viewsModel() const { return views_model_; }
  ComponentsModel* componentsModel() const { return components_model_; }
  SubgraphModel* subgraphModel() const { return subgraph_model_; }
  FeatureWeightsModel* featureWeightsModel() const { return feature_model_; }
  /// The 3D view's display mode (View > Show).
  void setDisplayMode(DisplayMode mode);
  DisplayMode displayMode() const { return mode_; }
  const Display& display() const { return display_; }
  /// Selects nodes in the graph editor, the components table and the 3D view together.
  void selectNodes(const QList<int>& ids);
  QList<int> selectedNodes() const { return selected_; }
  /// Saves the model (asks for name and class when interactive); "" or the error shown.
  QString saveModelTo(const QString& path, bool overwrite);
  QString openModelFrom(const QString& path);
  /// Project files (.fgproj.json) save and restore the whole session: the views, the parameters,
  /// how far the pipeline ran, the edited graph, the model's name, class and file. Opening re-runs
  /// the (deterministic) pipeline to the saved stage, then puts the edited graph back; it emits
  /// projectRestored or loadFailed. Returns "" or the error (shown).
  QString saveProjectTo(const QString& path, bool overwrite, bool quiet = false);
  /// The crash-recovery file: the session is saved there as a project every minute
  /// (FURNIGRAPH_AUTOSAVE_MS overrides the interval) while it has views, and removed when the
  /// window closes normally; one left behind means the last session ended abnormally.
  /// FURNIGRAPH_RECOVERY_FILE overrides the path (tests).
  static QString recoveryPath();
  /// Saves the recovery file now (what the timer does); "" or the problem.
  QString autosave();
  QString openProjectFrom(const QString& path);
  const Cloud& cloud() const { return cloud_; }
  QString currentFile() const { return file_; }
  QString statusText() const;

 signals:
  void cloudLoaded(const QString& path);
  void loadFailed(const QString& message);
  void projectRestored(const QString& path);

 protected:
  void closeEvent(QCloseEvent* event) override;
  void dragEnterEvent(QDragEnterEvent* event) override;
  void dropEvent(QDropEvent* event) override;

 private:
  void buildMenus();
  void startJob(std::function<LoadedCloud()> job);
  void finishJob(LoadedCloud& r);
  void showError(const QString& message);
  void addRecent(const QString& path);
  void updateRecentMenu();
  void saveScreenshotDialog();
  void saveCloudDialog();
  /// The View menu; returns its colour actions (by height, RGB, view) for the toolbar.
  QList<QAction*> buildViewMenu();
  /// Tools > Detection inspector: a window of its own with the shipped models.
  void openInspector();
  void buildDocks();
  /// The window follows the session: runs, refusals, the selection shared by the views, the title.
  void connectSession();
  void updateDisplay(bool reset_camera = false);
  void requestRun(Stage target);
  void onRunFinished(Stage reached);
  void updateTitle();
  void saveModelDialog(bool ask_path);
  void openModelDialog();
  /// With unsaved edits (interactive), asks Save / Discard / Cancel: true to go on.
  bool offerToSave(const QString& what);
  void defaultDockSizes();
  void saveLayout() const;
  /// A message: shown in the status bar for `ms` and logged (the message log).
  void note(const QString& text, LogLevel level = LogLevel::Info, int ms = 8000);
  /// The status bar's summary of the session now (stage, counts, the last run's times).
  QString sessionSummary() const;
  /// Logs a finished run: its summary, each view's levelling warnings, problems and verdict.
  void logRun(Stage reached);
  /// Loads views without asking (openViews asked; a project's open asked before).
  void loadViews(const QStringList& paths);

  CloudView* view_ = nullptr;
  QLabel* status_ = nullptr;
  MessageLog* log_ = nullptr;
  QByteArray default_state_;      ///< the docks as built (View > Reset layout)
  bool layout_restored_ = false;  ///< restoreLayout ran: closing saves the layout
  QMenu* recent_ = nullptr;
  QActionGroup* color_group_ = nullptr;
  JobRunner loads_;  ///< file loads (views, clouds, a project's views)
  Cloud cloud_;
  std::shared_ptr<const PreparedCloud> cloud_display_;  ///< cloud_ as the 3D view draws it
  QString file_;
  LevelCheck level_;
  Pose sensor_;  ///< the sensor's pose in the frame of cloud_
  QString note_;
  bool interactive_ = true;

  AuthorSession* session_ = nullptr;
  PipelinePanel* pipeline_ = nullptr;
  GraphEditor* graph_ = nullptr;
  HistogramPlot* histogram_ = nullptr;
  ProjectionView* projections_ = nullptr;
  ViewsModel* views_model_ = nullptr;
  ComponentsModel* components_model_ = nullptr;
  SubgraphModel* subgraph_model_ = nullptr;
  FeatureWeightsModel* feature_model_ = nullptr;
  QTableView* views_view_ = nullptr;
  QTableView* components_view_ = nullptr;
  QComboBox* mode_box_ = nullptr;
  DisplayMode mode_ = DisplayMode::ViewsLoaded;
  Display display_;
  QList<int> selected_;
  std::vector<int> highlight_;  ///< merged-cloud points drawn white (a hovered peak)
  bool syncing_selection_ = false;
  QString last_model_dir_;
  struct PendingProject {
    QString path;
    Project project;
    bool started = false;  ///< the pipeline run was started
    int load = -1;         ///< the generation of the load of its views (loads_)
  };
  std::unique_ptr<PendingProject> pending_;  ///< a project being restored (views loading, pipeline running)
  void continueProject();
  QTimer* autosave_timer_ = nullptr;
};

}  // namespace fg::ui
