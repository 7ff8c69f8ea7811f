#include "main_window.h"

#include <chrono>

#include <QAction>
#include <QActionGroup>
#include <QApplication>
#include <QCloseEvent>
#include <QComboBox>
#include <QDir>
#include <QDockWidget>
#include <QDragEnterEvent>
#include <QDropEvent>
#include <QFileDialog>
#include <QFileInfo>
#include <QGuiApplication>
#include <QHBoxLayout>
#include <QHeaderView>
#include <QInputDialog>
#include <QLabel>
#include <QLineEdit>
#include <QMenuBar>
#include <QMessageBox>
#include <QMimeData>
#include <QPushButton>
#include <QScreen>
#include <QSettings>
#include <QStandardItemModel>
#include <QStandardPaths>
#include <QStatusBar>
#include <QTabWidget>
#include <QTableView>
#include <QTimer>
#include <QToolBar>
#include <QToolButton>
#include <QVBoxLayout>

#include "cloud_view.h"
#include "furnigraph/error.h"
#include "furnigraph/io.h"
#include "furnigraph/model.h"
#include "furnigraph/text.h"
#include "graph_editor.h"
#include "inspector.h"
#include "item_models.h"
#include "pipeline_panel.h"
#include "plots.h"
#include "project.h"
#include "screenshot.h"
#include "widgets.h"

namespace fg::ui {
namespace {

LoadedCloud loadJob(const QString& path) {
  LoadedCloud r;
  r.path = path;
  const auto t0 = std::chrono::steady_clock::now();
  try {
    r.cloud = loadCloud(path.toStdString());
    requireUsableGeometry(r.cloud, path.toStdString());
    r.view_paths = QStringList{path};
    r.views.push_back(r.cloud);
    // Show world coordinates (PCL's convention: VIEWPOINT is the sensor's pose in the world).
    r.sensor = r.cloud.viewpoint;
    if (!r.sensor.isIdentity()) {
      applyViewpoint(r.cloud);
      r.note = QObject::tr("VIEWPOINT applied");
    }
    r.level = checkLevel(r.cloud);
    r.display = CloudView::prepare(r.cloud);
  } catch (const std::exception& e) {
    r.error = QString::fromStdString(e.what());
  }
  r.ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  return r;
}

}  // namespace

MainWindow::MainWindow(QWidget* parent) : QMainWindow(parent) {
  setWindowTitle(QStringLiteral("FurniGraph"));
  setAcceptDrops(true);
  view_ = new CloudView(this);
  view_->setMinimumSize(480, 360);  // the docks give way to the 3D view, not the other way round
  setCentralWidget(view_);
  // The session's summary is a normal status-bar widget: it gives way to a message (Saved,
  // Cancelled, an error) while the message shows, and every message also goes to the log.
  status_ = new QLabel(this);
  status_->setObjectName(QStringLiteral("status_summary"));
  statusBar()->addWidget(status_, 1);
  session_ = new AuthorSession(this);
  buildMenus();
  buildDocks();
  default_state_ = saveState();  // View > Reset layout
  autosave_timer_ = new QTimer(this);
  bool ok = false;
  const int every = qEnvironmentVariableIntValue("FURNIGRAPH_AUTOSAVE_MS", &ok);
  autosave_timer_->setInterval(ok && every > 0 ? every : 60000);
  connect(autosave_timer_, &QTimer::timeout, this, [this] {
    if (session_->viewCount() > 0 && !session_->busy() && !pending_) autosave();
  });
  autosave_timer_->start();
  // A project whose views were still loading when another file was opened is not restored.
  connect(&loads_, &JobRunner::superseded, this, [this](int generation) {
    if (pending_ && pending_->load == generation) pending_.reset();
  });
  status_->setText(tr("Open a point cloud (File > Open, or drop a file here)"));
  resize(1280, 800);
}

MainWindow::~MainWindow() {
  loads_.stop();
  session_->cancel();  // the session's destructor waits for the run to stop
}

namespace {

QTableView* editableTable(QAbstractItemModel* model, QWidget* parent) {
  QTableView* t = makeTable(model, parent);
  t->verticalHeader()->hide();
  t->setEditTriggers(QAbstractItemView::DoubleClicked | QAbstractItemView::EditKeyPressed |
                     QAbstractItemView::AnyKeyPressed);
  return t;
}

}  // namespace

void MainWindow::buildDocks() {
  setDockNestingEnabled(true);
  // Views (left, top) and the pipeline (left, below).
  views_model_ = new ViewsModel(session_, this);
  views_view_ = editableTable(views_model_, this);
  views_view_->setEditTriggers(QAbstractItemView::NoEditTriggers);
  QDockWidget* views = addDock(this, tr("Views"), QStringLiteral("views_dock"), views_view_, Qt::LeftDockWidgetArea);
  pipeline_ = new PipelinePanel(session_, this);
  QDockWidget* pipe = addDock(this, tr("Pipeline"), QStringLiteral("pipeline_dock"), pipeline_, Qt::LeftDockWidgetArea);
  splitDockWidget(views, pipe, Qt::Vertical);

  // Components (bottom) with their edit buttons.
  components_model_ = new ComponentsModel(session_, this);
  auto* comp = new QWidget(this);
  auto* cl = new QVBoxLayout(comp);
  cl->setContentsMargins(2, 2, 2, 2);
  components_view_ = editableTable(components_model_, comp);
  cl->addWidget(components_view_, 1);
  auto* buttons = new QHBoxLayout;
  auto button = [&](const QString& text, const QString& tip, auto fn) {
    auto* b = new QPushButton(text, comp);
    b->setToolTip(tip);
    connect(b, &QPushButton::clicked, this, fn);
    buttons->addWidget(b);
  };
  button(tr("Set main"), tr("The selected horizontal node becomes the main node (M)"),
         [this] { graph_->setMainToSelection(); });
  button(tr("Merge two"), tr("Merge the two selected nodes of one type (J)"), [this] { graph_->mergeSelection(); });
  button(tr("Delete"), tr("Remove the selected nodes (Del)"), [this] { graph_->removeSelection(); });
  // Edge and Opposite show the selected pair's state (pressed: there; a click removes it).
  auto toggle = [&](QAction* action, const QString& tip) {
    auto* b = new QToolButton(comp);
    b->setDefaultAction(action);
    b->setToolButtonStyle(Qt::ToolButtonTextOnly);
    b->setToolTip(tip);
    buttons->addWidget(b);
  };
  button(tr("Front here"), tr("The front faces along the selected V plane's outward normal"),
         [this] { graph_->setFrontToSelection(); });
  QHBoxLayout* pair_buttons = buttons;  // Edge and Opposite join it once the graph editor exists
  auto add_pair_buttons = [pair_buttons, toggle, this] {
    toggle(graph_->edgeAction(), tr("Add or remove the edge between the two selected nodes (E)"));
    toggle(graph_->oppositeAction(), tr("Mark or unmark the two selected V planes as opposite sides (O)"));
    pair_buttons->addStretch(1);
  };
  cl->addLayout(buttons);
  QDockWidget* comps =
      addDock(this, tr("Components"), QStringLiteral("components_dock"), comp, Qt::BottomDockWidgetArea);

  // Graph editor with its weight tables (right).
  graph_ = new GraphEditor(session_, this);
  add_pair_buttons();
  subgraph_model_ = new SubgraphModel(session_, this);
  feature_model_ = new FeatureWeightsModel(session_, this);
  auto* tabs = new QTabWidget(this);
  tabs->addTab(graph_, tr("Graph"));
  tabs->addTab(editableTable(subgraph_model_, tabs), tr("Subgraph weights"));
  tabs->addTab(editableTable(feature_model_, tabs), tr("Feature weights"));
  QDockWidget* graph = addDock(this, tr("Graph"), QStringLiteral("graph_dock"), tabs, Qt::RightDockWidgetArea);

  // Plots (right, below the graph).
  histogram_ = new HistogramPlot(this);
  projections_ = new ProjectionView(this);
  auto* plots = new QTabWidget(this);
  plots->addTab(histogram_, tr("Height histogram"));
  plots->addTab(projections_, tr("Projection images"));
  QDockWidget* plot = addDock(this, tr("Plots"), QStringLiteral("plots_dock"), plots, Qt::RightDockWidgetArea);
  splitDockWidget(graph, plot, Qt::Vertical);
  // The components table shows at least 8 rows (the header, 8 rows, the frame).
  components_view_->setMinimumHeight(components_view_->horizontalHeader()->sizeHint().height() +
                                     8 * components_view_->verticalHeader()->defaultSectionSize() +
                                     2 * components_view_->frameWidth());
  defaultDockSizes();

  // The message log (bottom, beside the components).
  log_ = new MessageLog(this);
  QDockWidget* messages =
      addDock(this, tr("Messages"), QStringLiteral("messages_dock"), log_, Qt::BottomDockWidgetArea);
  tabifyDockWidget(comps, messages);
  comps->raise();

  QMenu* panels = menuBar()->addMenu(tr("&Panels"));
  for (QDockWidget* d : {views, pipe, comps, graph, plot, messages}) panels->addAction(d->toggleViewAction());

  connectSession();
}

void MainWindow::connectSession() {
  // Runs, the display, the shared selection, refusals, the dirty marker.
  connect(pipeline_, &PipelinePanel::runRequested, this, &MainWindow::requestRun);
  connect(session_, &AuthorSession::finished, this, &MainWindow::onRunFinished);
  connect(session_, &AuthorSession::failed, this, [this](const QString& m) {
    QApplication::restoreOverrideCursor();
    if (pending_) {
      pending_.reset();
      emit loadFailed(m);
    }
    onRunFinished(session_->stage());
    showError(m);
  });
  connect(session_, &AuthorSession::cancelled, this, [this] {
    pending_.reset();
    if (QApplication::overrideCursor()) QApplication::restoreOverrideCursor();
    status_->setText(sessionSummary());
    note(tr("Cancelled: the session is as it was before the run"));
  });
  connect(session_, &AuthorSession::graphChanged, this, [this] {
    // Node ids are renumbered by removals and merges: keep only ids that still exist.
    QList<int> keep;
    for (int id : selected_)
      if (session_->graph().node(id)) keep.push_back(id);
    selected_ = keep;
    graph_->setSelectedNodes(selected_);
    if (mode_ == DisplayMode::ComponentsByType || mode_ == DisplayMode::ComponentsEach) updateDisplay();
    if (!session_->busy() && !loads_.busy()) status_->setText(sessionSummary());  // counts after an edit
  });
  connect(session_->undoStack(), &QUndoStack::indexChanged, this, [this] {
    const QUndoStack* u = session_->undoStack();
    if (u->index() > 0 && u->index() == u->count())
      log_->add(LogLevel::Info, tr("Edit: %1").arg(u->text(u->index() - 1)));
  });
  connect(views_model_, &ViewsModel::visibilityChanged, this, [this] { updateDisplay(); });
  connect(graph_, &GraphEditor::selectionChangedByUser, this, &MainWindow::selectNodes);
  connect(graph_, &GraphEditor::editRefused, this, [this](const QString& m) { showError(m); });
  connect(components_model_, &ComponentsModel::editRefused, this, [this](const QString& m) { showError(m); });
  connect(components_view_->selectionModel(), &QItemSelectionModel::selectionChanged, this, [this] {
    if (syncing_selection_) return;
    QList<int> ids;
    for (const QModelIndex& i : components_view_->selectionModel()->selectedRows())
      ids.push_back(i.data(Qt::UserRole).toInt());
    std::sort(ids.begin(), ids.end());
    selectNodes(ids);
  });
  connect(components_model_, &QAbstractItemModel::modelReset, this, [this] { selectNodes(selected_); });
  connect(view_, &CloudView::pointPicked, this, [this](int i) {
    if (i >= 0 && std::size_t(i) < display_.node_of_point.size() && display_.node_of_point[std::size_t(i)] >= 0)
      selectNodes({display_.node_of_point[std::size_t(i)]});
    else if (!display_.node_of_point.empty())
      selectNodes({});
  });
  connect(histogram_, &HistogramPlot::peakHovered, this, [this](int k) {
    const auto& peaks = session_->result().extraction.peak_point_indices;
    highlight_ = k >= 0 && std::size_t(k) < peaks.size() ? peaks[std::size_t(k)] : std::vector<int>{};
    if (mode_ == DisplayMode::ViewsLoaded || mode_ == DisplayMode::ViewsRegistered ||
        mode_ == DisplayMode::Segmentation)
      return;
    updateDisplay();
  });
  connect(session_, &AuthorSession::dirtyChanged, this, &MainWindow::updateTitle);
  connect(session_, &AuthorSession::notice, this, [this](const QString& m) { note(m, LogLevel::Warning, 10000); });
  connect(session_, &AuthorSession::stageChanged, this, [this] {
    for (int k = 0; k < mode_box_->count(); ++k) {
      auto* item = qobject_cast<QStandardItemModel*>(mode_box_->model())->item(k);
      item->setEnabled(modeAvailable(*session_, DisplayMode(mode_box_->itemData(k).toInt())));
    }
  });
}

void MainWindow::defaultDockSizes() {
  auto dock = [this](const char* name) { return findChild<QDockWidget*>(QString::fromLatin1(name)); };
  QDockWidget *views = dock("views_dock"), *pipe = dock("pipeline_dock"), *graph = dock("graph_dock"),
              *comps = dock("components_dock");
  resizeDocks({views, pipe}, {220, 520}, Qt::Vertical);
  resizeDocks({views, graph}, {340, 360}, Qt::Horizontal);
  resizeDocks({comps}, {components_view_->minimumHeight() + 40}, Qt::Vertical);
}

void MainWindow::resetLayout() {
  restoreState(default_state_);
  for (QDockWidget* d : findChildren<QDockWidget*>()) {
    d->setFloating(false);
    d->show();
  }
  findChild<QDockWidget*>(QStringLiteral("components_dock"))->raise();
  defaultDockSizes();
}

void MainWindow::restoreLayout() {
  // The window's size and place and the docks' (which, where, how large) as the last run left
  // them; the first run fills most of the screen.
  QSettings settings;
  const QByteArray geometry = settings.value(QStringLiteral("workbench/geometry")).toByteArray();
  if (geometry.isEmpty() || !restoreGeometry(geometry)) {
    if (const QScreen* screen = QGuiApplication::primaryScreen()) {
      const QRect a = screen->availableGeometry();
      resize(int(a.width() * 0.92), int(a.height() * 0.92));
      move(a.center() - rect().center());
    }
  }
  restoreState(settings.value(QStringLiteral("workbench/state")).toByteArray());
  layout_restored_ = true;
}

void MainWindow::saveLayout() const {
  if (!layout_restored_) return;  // a window the program did not lay out from the settings keeps them as they are
  QSettings settings;
  settings.setValue(QStringLiteral("workbench/geometry"), saveGeometry());
  settings.setValue(QStringLiteral("workbench/state"), saveState());
}

void MainWindow::setDisplayMode(DisplayMode mode) {
  if (!modeAvailable(*session_, mode)) mode = naturalMode(*session_);
  const bool changed = mode != mode_;
  mode_ = mode;
  const int k = mode_box_->findData(int(mode));
  if (k >= 0) mode_box_->setCurrentIndex(k);
  updateDisplay(changed);
}

void MainWindow::updateDisplay(bool reset_camera) {
  if (mode_ == DisplayMode::ViewsLoaded) {
    // The loaded cloud as it is (it may have been levelled by Tools > Level), optionally without hidden views.
    bool all = true;
    for (int k = 0; k < session_->viewCount(); ++k) all = all && views_model_->visible(k);
    display_ = Display{};
    if (all || cloud_.label.size() != cloud_.size()) {
      if (cloud_display_)
        view_->setPrepared(cloud_display_);
      else
        view_->setCloud(cloud_);
    } else {
      Cloud shown;
      for (std::size_t i = 0; i < cloud_.size(); ++i)
        if (views_model_->visible(int(cloud_.label[i]))) {
          shown.points.push_back(cloud_.points[i]);
          if (cloud_.hasColor()) shown.rgb.push_back(cloud_.rgb[i]);
        }
      shown.width = std::uint32_t(shown.size());
      view_->setCloud(shown);
    }
    setColorMode(color_group_->checkedAction() == color_group_->actions().at(1) ? ColorMode::Rgb : ColorMode::Height);
    view_->setOverlays({});
    view_->clearArrow();
  } else {
    display_ = buildDisplay(*session_, views_model_, mode_, selected_, highlight_.empty() ? nullptr : &highlight_);
    view_->setCloud(display_.cloud);
    if (!display_.colors.empty())
      view_->setCustomColors(display_.colors);
    else
      view_->setColorMode(ColorMode::Height);
    view_->setOverlays(display_.boxes);
    if (display_.arrow)
      view_->setArrow(display_.arrow_from, display_.arrow_to, QColor(80, 160, 255));
    else
      view_->clearArrow();
  }
  // One piece of furniture: the whole of it in view (a room is framed closer, see finishJob).
  if (reset_camera)
    view_->setCameraPreset(CloudView::Preset::Perspective, mode_ == DisplayMode::ViewsLoaded ? 1.6 : 1.05);
  else
    view_->refresh();
}

void MainWindow::selectNodes(const QList<int>& ids) {
  if (syncing_selection_) return;
  syncing_selection_ = true;
  selected_ = ids;
  graph_->setSelectedNodes(ids);
  QItemSelection sel;
  for (int row = 0; row < components_model_->rowCount(); ++row)
    if (ids.contains(components_model_->index(row, 0).data(Qt::UserRole).toInt()))
      sel.select(components_model_->index(row, 0), components_model_->index(row, ComponentsModel::ColumnCount - 1));
  components_view_->selectionModel()->select(sel, QItemSelectionModel::ClearAndSelect);
  if (!ids.isEmpty()) components_view_->scrollTo(components_model_->index(ids.first(), 0));
  if (mode_ == DisplayMode::ComponentsByType || mode_ == DisplayMode::ComponentsEach) updateDisplay();
  syncing_selection_ = false;
}

bool MainWindow::offerToSave(const QString& what) {
  if (!session_->dirty() || !interactive_) return true;
  const auto answer = QMessageBox::question(
      this, tr("FurniGraph"), tr("The model has unsaved changes. %1 discards them: save them first?").arg(what),
      QMessageBox::Save | QMessageBox::Discard | QMessageBox::Cancel, QMessageBox::Save);
  if (answer == QMessageBox::Discard) return true;
  if (answer != QMessageBox::Save) return false;
  saveModelDialog(false);
  return !session_->dirty();  // saved; a cancelled or failed save cancels what was asked for
}

void MainWindow::requestRun(Stage target) {
  if (session_->busy()) return;
  if (session_->stage() < Stage::Graphed && session_->hasGraph() && session_->undoStack()->count() > 0 &&
      !offerToSave(tr("Re-running the pipeline")))
    return;
  QApplication::setOverrideCursor(Qt::BusyCursor);
  status_->setText(tr("Running the pipeline on %1 views…").arg(session_->viewCount()));
  session_->run(target);
  if (!session_->busy()) QApplication::restoreOverrideCursor();
}

void MainWindow::onRunFinished(Stage reached) {
  if (QApplication::overrideCursor()) QApplication::restoreOverrideCursor();
  const AuthorResult& r = session_->result();
  const bool extracted = session_->shownStage() >= Stage::Extracted;
  histogram_->setExtraction(extracted ? &r.extraction : nullptr);
  projections_->setExtraction(extracted ? &r.extraction : nullptr);
  highlight_.clear();
  const bool was_views = mode_ == DisplayMode::ViewsLoaded;
  mode_ = naturalMode(*session_);
  const int k = mode_box_->findData(int(mode_));
  if (k >= 0) mode_box_->setCurrentIndex(k);
  updateDisplay(was_views);
  views_view_->resizeColumnsToContents();
  components_view_->resizeColumnsToContents();
  status_->setText(sessionSummary());
  logRun(reached);
  updateTitle();
  if (pending_) continueProject();
}

QString MainWindow::sessionSummary() const {
  const Stage reached = session_->shownStage();
  if (reached < Stage::Registered && !session_->hasGraph()) return statusText();
  const AuthorResult& r = session_->result();
  QString text = tr("%1 · %2 views").arg(stageName(session_->stage())).arg(session_->viewCount());
  if (reached >= Stage::Registered)
    text += tr(" (%1 accepted) · merged %2 points").arg(r.registration.accepted).arg(r.registration.merged.size());
  if (reached >= Stage::Extracted) text += tr(" · %1 components").arg(r.extraction.components.size());
  if (session_->hasGraph())
    text += tr(" · graph %1 nodes, %2 edges").arg(session_->graph().nodes.size()).arg(session_->graph().edges.size());
  if (session_->lastRunMs() > 0)
    text += tr(" · last run %1 ms (register %2, extract %3, graph %4)")
                .arg(session_->lastRunMs(), 0, 'f', 0)
                .arg(r.register_ms, 0, 'f', 0)
                .arg(r.extract_ms, 0, 'f', 0)
                .arg(r.graph_ms, 0, 'f', 0);
  return text;
}

void MainWindow::logRun(Stage reached) {
  const AuthorResult& r = session_->result();
  log_->add(LogLevel::Info, tr("Run finished: %1").arg(sessionSummary()));
  if (reached < Stage::Registered) return;
  for (const AuthorView& v : r.views) {
    for (const std::string& w : v.level.warnings)
      log_->add(LogLevel::Warning,
                QStringLiteral("%1: %2").arg(QString::fromStdString(v.name), QString::fromStdString(w)));
    if (!v.problem.empty())
      log_->add(LogLevel::Warning,
                QStringLiteral("%1: %2").arg(QString::fromStdString(v.name), QString::fromStdString(v.problem)));
  }
  for (const ViewRegistration& v : r.registration.views) {
    const QString name = QString::fromStdString(v.name);
    if (v.verdict == ViewVerdict::Accepted)
      log_->add(LogLevel::Info, tr("%1: accepted%2 (fitness %3, RMSE %4 mm, correction %5 mm / %6 deg)")
                                    .arg(name, v.anchor ? tr(", the anchor") : QString())
                                    .arg(v.fitness, 0, 'f', 2)
                                    .arg(1000 * v.rmse, 0, 'f', 1)
                                    .arg(1000 * v.correction_translation, 0, 'f', 1)
                                    .arg(v.correction_rotation_deg, 0, 'f', 2));
    else
      log_->add(LogLevel::Warning, tr("%1: rejected: %2").arg(name, QString::fromStdString(v.reason)));
  }
}

void MainWindow::note(const QString& text, LogLevel level, int ms) {
  statusBar()->showMessage(text, ms);
  log_->add(level, text);
}

void MainWindow::updateTitle() {
  QString name = session_->modelPath().isEmpty() ? session_->modelName() : QFileInfo(session_->modelPath()).fileName();
  if (!session_->hasGraph()) name = file_.isEmpty() ? QString() : QFileInfo(file_).fileName();
  setWindowTitle(name.isEmpty() ? QStringLiteral("FurniGraph") : QStringLiteral("FurniGraph — %1[*]").arg(name));
  setWindowModified(session_->dirty());
}

QString MainWindow::saveModelTo(const QString& path, bool overwrite) {
  try {
    session_->saveModel(path, overwrite);
  } catch (const std::exception& e) {
    const QString m = QString::fromStdString(e.what());
    showError(m);
    return m;
  }
  last_model_dir_ = QFileInfo(path).absolutePath();
  note(tr("Saved %1 and its cloud (read back)").arg(path));
  updateTitle();
  return {};
}

void MainWindow::saveModelDialog(bool ask_path) {
  if (!session_->hasGraph()) {
    showError(tr("There is no model to save yet: run the pipeline (Run all) or open a model."));
    return;
  }
  QString path = session_->modelPath();
  if (ask_path || path.isEmpty()) {
    bool ok = false;
    const QString name = QInputDialog::getText(this, tr("Save model"), tr("Model name (NAME.fgm.json and NAME.pcd):"),
                                               QLineEdit::Normal, session_->modelName(), &ok);
    if (!ok || name.isEmpty()) return;
    if (const std::string why = plainNameProblem(name.toStdString()); !why.empty()) {
      showError(tr("Model name '%1' %2: it names the files NAME.fgm.json and NAME.pcd.")
                    .arg(QString::fromStdString(printable(name.toStdString())), QString::fromStdString(why)));
      return;
    }
    const QStringList classes = {QStringLiteral("dining_table"), QStringLiteral("chair"),
                                 QStringLiteral("couch"),        QStringLiteral("center_table"),
                                 QStringLiteral("bed"),          QStringLiteral("chest_of_drawers")};
    // A choice of the six classes, not editable: Enter accepts the class shown.
    const QString cls = QInputDialog::getItem(this, tr("Save model"), tr("Furniture class:"), classes,
                                              std::max(0, int(classes.indexOf(session_->modelClass()))), false, &ok);
    if (!ok || cls.isEmpty()) return;
    session_->setModelName(name, cls);
    const QString dir = last_model_dir_.isEmpty() ? QDir::currentPath() : last_model_dir_;
    path = QFileDialog::getSaveFileName(this, tr("Save model"), QDir(dir).filePath(name + QStringLiteral(".fgm.json")),
                                        tr("FurniGraph models (*.fgm.json)"));
    if (path.isEmpty()) return;
    if (!path.endsWith(QStringLiteral(".fgm.json"))) path += QStringLiteral(".fgm.json");
  }
  // The model is named after its file (AuthorSession::saveModel). The file dialog asked before
  // replacing NAME.fgm.json, and NAME.pcd beside it goes with it; a NAME.pcd with no model beside
  // it is asked about here.
  const QString file = QFileInfo(path).fileName();
  const QString base = file.endsWith(QStringLiteral(".fgm.json")) ? file.chopped(9) : file;
  const QString cloud = QFileInfo(path).dir().filePath(base + QStringLiteral(".pcd"));
  if (!QFileInfo::exists(path) && QFileInfo::exists(cloud) &&
      QMessageBox::question(this, tr("Save model"),
                            tr("%1 exists and is no model's cloud here. Replace it?").arg(cloud),
                            QMessageBox::Yes | QMessageBox::No, QMessageBox::No) != QMessageBox::Yes)
    return;
  saveModelTo(path, true);
}

QString MainWindow::openModelFrom(const QString& path) {
  try {
    session_->openModel(path);
  } catch (const std::exception& e) {
    const QString m = QString::fromStdString(e.what());
    showError(m);
    return m;
  }
  selected_.clear();
  highlight_.clear();
  histogram_->setExtraction(nullptr);
  projections_->setExtraction(nullptr);
  mode_ = naturalMode(*session_);
  if (modeAvailable(*session_, DisplayMode::ComponentsByType))
    mode_ = DisplayMode::ComponentsByType;
  else if (modeAvailable(*session_, DisplayMode::Merged))
    mode_ = DisplayMode::Merged;
  const int k = mode_box_->findData(int(mode_));
  if (k >= 0) mode_box_->setCurrentIndex(k);
  if (mode_ != DisplayMode::ViewsLoaded) updateDisplay(true);
  status_->setText(tr("Model %1: %2 nodes, %3 edges")
                       .arg(path)
                       .arg(session_->graph().nodes.size())
                       .arg(session_->graph().edges.size()));
  log_->add(LogLevel::Info, tr("Opened model %1").arg(path));
  updateTitle();
  return {};
}

void MainWindow::openModelDialog() {
  if (!offerToSave(tr("Opening a model"))) return;
  const QString path = QFileDialog::getOpenFileName(this, tr("Open model"), last_model_dir_,
                                                    tr("FurniGraph models (*.fgm.json);;All files (*)"));
  if (!path.isEmpty()) openModelFrom(path);
}

void MainWindow::setInteractive(bool on) {
  interactive_ = on;
  if (on)
    autosave_timer_->start();
  else
    autosave_timer_->stop();
}

QString MainWindow::recoveryPath() {
  const QByteArray env = qgetenv("FURNIGRAPH_RECOVERY_FILE");
  if (!env.isEmpty()) return QString::fromLocal8Bit(env);
  return QDir(QStandardPaths::writableLocation(QStandardPaths::AppDataLocation))
      .filePath(QStringLiteral("recovery.fgproj.json"));
}

QString MainWindow::autosave() {
  if (session_->viewCount() == 0) return tr("nothing to save: no views");
  QDir().mkpath(QFileInfo(recoveryPath()).absolutePath());
  const QString err = saveProjectTo(recoveryPath(), true, true);
  if (err.isEmpty())
    statusBar()->showMessage(tr("Session autosaved for recovery"), 3000);  // not logged: every minute
  else
    note(tr("Autosave failed: %1").arg(err), LogLevel::Warning, 10000);
  return err;
}

QString MainWindow::saveProjectTo(const QString& path, bool overwrite, bool quiet) {
  try {
    Project p;
    p.views = session_->viewPaths();
    p.params = session_->params();
    p.stage = session_->stage();
    p.name = session_->modelName();
    p.cls = session_->modelClass();
    p.model_path = session_->modelPath();
    p.dirty = session_->dirty();
    p.has_graph = session_->hasGraph();
    if (p.has_graph) p.graph = session_->graph();
    writeProject(p, path, overwrite);
  } catch (const std::exception& e) {
    const QString m = QString::fromStdString(e.what());
    if (!quiet) showError(m);
    return m;
  }
  if (!quiet) note(tr("Saved project %1").arg(path));
  return {};
}

QString MainWindow::openProjectFrom(const QString& path) {
  auto fail = [&](const QString& m) {
    showError(m);
    emit loadFailed(m);
    return m;
  };
  if (session_->busy() || loads_.busy())
    return fail(QString::fromStdString(
        InputError(path.toStdString(), "still working; try again when the current run is done").what()));
  auto p = std::make_unique<PendingProject>();
  try {
    p->project = readProject(path);
  } catch (const std::exception& e) {
    return fail(QString::fromStdString(e.what()));
  }
  p->path = path;
  const QStringList views = p->project.views;
  pending_ = std::move(p);
  loadViews(views);  // asked before (Open project); continues in finishJob -> continueProject
  if (pending_) pending_->load = loads_.generation();
  return {};
}

void MainWindow::continueProject() {
  if (!pending_) return;
  PendingProject& pending = *pending_;
  const Project& p = pending.project;
  if (!pending.started) {  // the views are loaded: set the parameters and run to the saved stage
    pending.started = true;
    session_->setParams(p.params);
    session_->setModelName(p.name, p.cls);
    if (p.stage > Stage::Loaded) {
      session_->run(p.stage);
      return;  // continues in onRunFinished
    }
  }
  if (p.has_graph && session_->stage() >= Stage::Graphed) {
    session_->restoreGraph(p.graph, p.model_path, p.dirty);
    updateDisplay();
  }
  const QString path = pending.path;
  pending_.reset();
  updateTitle();
  status_->setText(tr("Project %1 restored · %2").arg(QFileInfo(path).fileName(), stageName(session_->stage())));
  log_->add(LogLevel::Info, status_->text());
  emit projectRestored(path);
}

void MainWindow::closeEvent(QCloseEvent* event) {
  if (!offerToSave(tr("Closing"))) {
    event->ignore();
    return;
  }
  session_->cancel();
  QFile::remove(recoveryPath());  // a normal end: nothing to recover
  saveLayout();
  event->accept();
}

void MainWindow::buildMenus() {
  QMenu* file = menuBar()->addMenu(tr("&File"));
  QAction* open = file->addAction(tr("&Open cloud..."), this, [this] {
    if (!session_->busy() && !offerToSave(tr("Opening other views"))) return;  // before choosing them
    const QStringList paths =
        QFileDialog::getOpenFileNames(this, tr("Open point clouds (several: views of one scene)"), QString(),
                                      tr("Point clouds (*.pcd *.ply *.png);;All files (*)"));
    if (!paths.isEmpty()) loadViews(paths);
  });
  open->setShortcut(QKeySequence::Open);
  recent_ = file->addMenu(tr("Open &recent"));
  updateRecentMenu();
  QAction* save = file->addAction(tr("&Save cloud as..."), this, &MainWindow::saveCloudDialog);
  save->setShortcut(QKeySequence::SaveAs);
  file->addAction(tr("Save s&creenshot..."), this, &MainWindow::saveScreenshotDialog)
      ->setShortcut(QKeySequence(Qt::CTRL | Qt::Key_P));
  file->addSeparator();
  file->addAction(tr("Open &project..."), this, [this] {
    if (!offerToSave(tr("Opening a project"))) return;
    const QString path = QFileDialog::getOpenFileName(this, tr("Open project"), QString(),
                                                      tr("FurniGraph projects (*.fgproj.json);;All files (*)"));
    if (!path.isEmpty()) openProjectFrom(path);
  });
  file->addAction(tr("Save pro&ject as..."), this, [this] {
    QString path = QFileDialog::getSaveFileName(this, tr("Save project"), QStringLiteral("session.fgproj.json"),
                                                tr("FurniGraph projects (*.fgproj.json)"));
    if (path.isEmpty()) return;
    if (!path.endsWith(QStringLiteral(".fgproj.json"))) path += QStringLiteral(".fgproj.json");
    saveProjectTo(path, true);  // the dialog asked before replacing
  });
  file->addSeparator();
  file->addAction(tr("Open &model..."), this, &MainWindow::openModelDialog)
      ->setShortcut(QKeySequence(Qt::CTRL | Qt::SHIFT | Qt::Key_O));
  file->addAction(tr("Save &model"), this, [this] { saveModelDialog(false); })->setShortcut(QKeySequence::Save);
  file->addAction(tr("Save model &as..."), this, [this] { saveModelDialog(true); })
      ->setShortcut(QKeySequence(Qt::CTRL | Qt::SHIFT | Qt::Key_S));
  file->addSeparator();
  file->addAction(tr("&Quit"), this, &QWidget::close)->setShortcut(QKeySequence::Quit);

  QMenu* edit = menuBar()->addMenu(tr("&Edit"));
  QAction* undo = session_->undoStack()->createUndoAction(this, tr("&Undo"));
  undo->setShortcut(QKeySequence::Undo);
  QAction* redo = session_->undoStack()->createRedoAction(this, tr("&Redo"));
  redo->setShortcut(QKeySequence::Redo);
  edit->addAction(undo);
  edit->addAction(redo);

  const QList<QAction*> colours = buildViewMenu();  // by height, by RGB, by view

  QMenu* tools = menuBar()->addMenu(tr("&Tools"));
  tools->addAction(tr("Detection &inspector..."), this, &MainWindow::openInspector)
      ->setShortcut(QKeySequence(Qt::CTRL | Qt::Key_I));
  tools->addAction(tr("&Level cloud (z up, floor at z = 0)"), this, &MainWindow::levelCurrent)
      ->setShortcut(QKeySequence(Qt::CTRL | Qt::Key_L));

  QToolBar* bar = addToolBar(tr("Main"));
  bar->setObjectName(QStringLiteral("main_toolbar"));
  bar->addAction(open);
  bar->addSeparator();
  bar->addAction(undo);
  bar->addAction(redo);
  bar->addSeparator();
  mode_box_ = new QComboBox(this);
  mode_box_->setToolTip(tr("What the 3D view shows"));
  for (DisplayMode m : {DisplayMode::ViewsLoaded, DisplayMode::ViewsRegistered, DisplayMode::Segmentation,
                        DisplayMode::Merged, DisplayMode::ComponentsByType, DisplayMode::ComponentsEach})
    mode_box_->addItem(displayModeName(m), int(m));
  connect(mode_box_, qOverload<int>(&QComboBox::activated), this,
          [this](int k) { setDisplayMode(DisplayMode(mode_box_->itemData(k).toInt())); });
  bar->addWidget(mode_box_);
  for (QAction* a : colours) bar->addAction(a);
}

QList<QAction*> MainWindow::buildViewMenu() {
  QMenu* viewm = menuBar()->addMenu(tr("&View"));
  color_group_ = new QActionGroup(this);
  QAction* by_height = viewm->addAction(tr("Colour by &height"), this, [this] { setColorMode(ColorMode::Height); });
  QAction* by_rgb = viewm->addAction(tr("Colour by &RGB"), this, [this] { setColorMode(ColorMode::Rgb); });
  QAction* by_view = viewm->addAction(tr("Colour by &view"), this, [this] {
    if (mode_ != DisplayMode::ViewsLoaded) return;
    std::vector<std::uint32_t> c(cloud_.size(), 0x3070c0u);
    for (std::size_t i = 0; i < cloud_.label.size() && i < c.size(); ++i) {
      c[i] = packRgb(ViewsModel::paletteColor(int(cloud_.label[i])));
    }
    view_->setCustomColors(c);
    view_->refresh();
  });
  by_view->setShortcut(QKeySequence(Qt::Key_V));
  for (QAction* a : {by_height, by_rgb, by_view}) {
    a->setCheckable(true);
    color_group_->addAction(a);
  }
  by_height->setChecked(true);
  by_height->setShortcut(QKeySequence(Qt::Key_H));
  by_rgb->setShortcut(QKeySequence(Qt::Key_C));
  viewm->addSeparator();
  auto preset = [this, viewm](const QString& name, CloudView::Preset p, const QKeySequence& key) {
    viewm
        ->addAction(name, this,
                    [this, p] { view_->setCameraPreset(p, mode_ == DisplayMode::ViewsLoaded ? 1.6 : 1.05); })
        ->setShortcut(key);
  };
  preset(tr("&Reset view"), CloudView::Preset::Perspective, QKeySequence(Qt::Key_R));
  preset(tr("&Top"), CloudView::Preset::Top, QKeySequence(Qt::Key_7));
  preset(tr("&Front"), CloudView::Preset::Front, QKeySequence(Qt::Key_1));
  preset(tr("&Side"), CloudView::Preset::Side, QKeySequence(Qt::Key_3));
  preset(tr("From the se&nsor"), CloudView::Preset::Sensor, QKeySequence(Qt::Key_0));
  viewm->addSeparator();
  viewm->addAction(tr("Reset &layout"), this, &MainWindow::resetLayout);
  return {by_height, by_rgb, by_view};
}

void MainWindow::openInspector() {
  auto* w = new InspectorWindow;  // its own window; deleted when closed
  w->setAttribute(Qt::WA_DeleteOnClose);
  // The shipped models: installed beside the binary (share/furnigraph/models) or in the source tree.
  const QDir bin(QCoreApplication::applicationDirPath());
  for (const QString& rel : {QStringLiteral("../share/furnigraph/models"), QStringLiteral("../../models")})
    if (QFileInfo(bin.filePath(rel)).isDir()) {
      w->setModels(QDir::cleanPath(bin.filePath(rel)));
      break;
    }
  w->show();
}

bool MainWindow::busy() const {
  return loads_.busy();
}

void MainWindow::setColorMode(ColorMode mode) {
  view_->setColorMode(mode);  // falls back to height when the cloud has no colour
  const int k = view_->colorMode() == ColorMode::Rgb ? 1 : view_->colorMode() == ColorMode::Custom ? 2 : 0;
  color_group_->actions().at(k)->setChecked(true);
}

void MainWindow::startJob(std::function<LoadedCloud()> job) {
  // A file still loading is superseded: the newest one asked for is the one opened. The result
  // travels as a pointer (8 views are 80 MB).
  status_->setText(tr("Working..."));
  if (!loads_.busy()) QApplication::setOverrideCursor(Qt::BusyCursor);  // once for a run of superseding loads
  loads_.start<std::shared_ptr<LoadedCloud>>(
      [job = std::move(job)](CancelFlag&) { return std::make_shared<LoadedCloud>(job()); },
      [this](std::shared_ptr<LoadedCloud>& r) { finishJob(*r); });
}

void MainWindow::openCloud(const QString& path) {
  openViews({path});
}

void MainWindow::openViews(const QStringList& paths) {
  if (!session_->busy() && !offerToSave(tr("Opening other views"))) return;
  loadViews(paths);
}

void MainWindow::loadViews(const QStringList& paths) {
  if (session_->busy()) {
    const QString m = tr("The pipeline is running on the current views; cancel it (Esc) before opening others.");
    showError(m);
    emit loadFailed(m);
    return;
  }
  if (paths.size() == 1) {
    const QString path = paths.first();
    startJob([path] { return loadJob(path); });
    return;
  }
  startJob([paths] {
    LoadedCloud all;
    all.path = paths.first();
    const auto t0 = std::chrono::steady_clock::now();
    try {
      for (int k = 0; k < paths.size(); ++k) {
        Cloud raw = loadCloud(paths[k].toStdString());
        requireUsableGeometry(raw, paths[k].toStdString());
        if (k == 0) all.sensor = raw.viewpoint;
        Cloud c = finitePoints(raw);
        all.views.push_back(std::move(raw));
        applyViewpoint(c);
        all.cloud.points.insert(all.cloud.points.end(), c.points.begin(), c.points.end());
        if (c.hasColor()) all.cloud.rgb.insert(all.cloud.rgb.end(), c.rgb.begin(), c.rgb.end());
        all.cloud.label.insert(all.cloud.label.end(), c.size(), std::uint32_t(k));
      }
      if (all.cloud.rgb.size() != all.cloud.size()) all.cloud.rgb.clear();
      all.cloud.width = std::uint32_t(all.cloud.size());
      all.cloud.height = 1;
      all.cloud.fields = {"x", "y", "z"};
      all.level = checkLevel(all.cloud);
      all.display = CloudView::prepare(all.cloud);
      all.note = QObject::tr("%1 views, VIEWPOINTs applied").arg(paths.size());
      all.view_paths = paths;
    } catch (const std::exception& e) {
      all.error = QString::fromStdString(e.what());
    }
    all.ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    return all;
  });
}

void MainWindow::levelCurrent() {
  if (cloud_.empty()) {
    showError(tr("Open a cloud first."));
    return;
  }
  // Core levels a cloud as the file had it: points in the sensor frame, VIEWPOINT = the sensor's
  // pose (its up axis is the floor's prior). The view shows world coordinates, so go back.
  Cloud copy = cloud_;
  const QString path = file_;
  const Pose sensor = sensor_;
  transformPoints(copy, sensor.matrix().inverse());
  copy.viewpoint = sensor;
  startJob([copy = std::move(copy), path, sensor]() mutable {
    LoadedCloud r;
    r.path = path;
    const auto t0 = std::chrono::steady_clock::now();
    try {
      const LevelResult lr = levelCloud(copy, LevelParams{}, path.toStdString());
      r.note = QString::fromStdString(lr.summary);
      r.sensor = Pose::fromMatrix(lr.transform);  // the sensor frame's origin, after levelling
      r.level = checkLevel(copy);
      r.display = CloudView::prepare(copy);
      r.cloud = std::move(copy);
    } catch (const std::exception& e) {
      r.error = QString::fromStdString(e.what());
    }
    r.ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    return r;
  });
}

void MainWindow::finishJob(LoadedCloud& r) {
  QApplication::restoreOverrideCursor();
  if (!r.error.isEmpty()) {
    pending_.reset();  // a project whose views cannot be read is not restored
    status_->setText(statusText());
    showError(r.error);
    emit loadFailed(r.error);
    return;
  }
  const bool same_file = r.path == file_;
  cloud_ = std::move(r.cloud);
  cloud_display_ = std::move(r.display);
  file_ = r.path;
  level_ = r.level;
  note_ = r.note;
  sensor_ = r.sensor;
  view_->setSensorPose(sensor_);
  if (!r.view_paths.isEmpty()) {  // a new session (AuthorSession::setViews): nothing of the last one stays
    session_->setViews(r.view_paths, std::move(r.views));
    mode_ = DisplayMode::ViewsLoaded;
    const int k = mode_box_->findData(int(mode_));
    if (k >= 0) mode_box_->setCurrentIndex(k);
    selected_.clear();
    highlight_.clear();
    histogram_->setExtraction(nullptr);
    projections_->setExtraction(nullptr);
  }
  if (mode_ == DisplayMode::ViewsLoaded) {
    updateDisplay();
    view_->setCameraPreset(level_.level ? CloudView::Preset::Perspective : CloudView::Preset::Sensor);
  }
  setWindowTitle(QStringLiteral("FurniGraph — %1").arg(QFileInfo(file_).fileName()));
  status_->setText(statusText() + QStringLiteral("  ·  %1 ms").arg(r.ms, 0, 'f', 0));
  log_->add(LogLevel::Info, tr("Opened %1 in %2 ms").arg(statusText()).arg(r.ms, 0, 'f', 0));
  if (!level_.level)
    log_->add(LogLevel::Warning, tr("%1 is not level (Tools > Level)").arg(QFileInfo(file_).fileName()));
  if (!same_file) addRecent(file_);
  emit cloudLoaded(file_);
  if (pending_) continueProject();
}

QString MainWindow::statusText() const {
  if (file_.isEmpty()) return tr("No cloud");
  std::size_t finite = view_->finitePoints();
  QString s =
      QStringLiteral("%1  ·  %2 points (%3 finite)").arg(QFileInfo(file_).fileName()).arg(cloud_.size()).arg(finite);
  if (cloud_.organized()) s += QStringLiteral("  ·  %1 x %2").arg(cloud_.width).arg(cloud_.height);
  s += level_.level ? tr("  ·  level") : tr("  ·  not level (Tools > Level)");
  if (!note_.isEmpty()) s += QStringLiteral("  ·  ") + note_;
  return s;
}

void MainWindow::showError(const QString& message) {
  note(message, LogLevel::Error, 10000);
  if (interactive_) QMessageBox::critical(this, tr("FurniGraph"), message);
}

void MainWindow::dragEnterEvent(QDragEnterEvent* event) {
  if (event->mimeData()->hasUrls()) event->acceptProposedAction();
}

void MainWindow::dropEvent(QDropEvent* event) {
  const auto urls = event->mimeData()->urls();
  QStringList paths;
  for (const QUrl& u : urls)
    if (u.isLocalFile()) paths << u.toLocalFile();
  if (!paths.isEmpty()) openViews(paths);
}

void MainWindow::addRecent(const QString& path) {
  QSettings settings;
  QStringList list = settings.value(QStringLiteral("recent_files")).toStringList();
  const QString abs = QFileInfo(path).absoluteFilePath();
  list.removeAll(abs);
  list.prepend(abs);
  while (list.size() > 10) list.removeLast();
  settings.setValue(QStringLiteral("recent_files"), list);
  updateRecentMenu();
}

void MainWindow::updateRecentMenu() {
  recent_->clear();
  const QStringList list = QSettings().value(QStringLiteral("recent_files")).toStringList();
  for (const QString& p : list) recent_->addAction(p, this, [this, p] { openCloud(p); });
  recent_->setEnabled(!list.isEmpty());
}

void MainWindow::saveScreenshotDialog() {
  const QString path = QFileDialog::getSaveFileName(this, tr("Save screenshot"), QStringLiteral("furnigraph.png"),
                                                    tr("PNG images (*.png)"));
  if (path.isEmpty()) return;
  try {
    saveImage(view_->renderImage(), path, /*overwrite=*/true);  // the dialog asked already
  } catch (const std::exception& e) {
    showError(QString::fromStdString(e.what()));
  }
}

void MainWindow::saveCloudDialog() {
  if (cloud_.empty()) return;
  const QString path =
      QFileDialog::getSaveFileName(this, tr("Save cloud"), QString(), tr("Point clouds (*.pcd *.ply)"));
  if (path.isEmpty()) return;
  try {
    SaveOptions so;
    so.overwrite = true;  // QFileDialog asked before replacing
    saveCloud(cloud_, path.toStdString(), so);
    note(tr("Saved %1").arg(path), LogLevel::Info, 5000);
  } catch (const std::exception& e) {
    showError(QString::fromStdString(e.what()));
  }
}

}  // namespace fg::ui
