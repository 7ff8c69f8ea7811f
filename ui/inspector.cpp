#include "inspector.h"

#include <chrono>
#include <filesystem>

#include <QApplication>
#include <QCheckBox>
#include <QDialog>
#include <QDialogButtonBox>
#include <QDir>
#include <QDockWidget>
#include <QDoubleSpinBox>
#include <QFileDialog>
#include <QFileInfo>
#include <QFormLayout>
#include <QGraphicsScene>
#include <QGraphicsSimpleTextItem>
#include <QHBoxLayout>
#include <QHeaderView>
#include <QLabel>
#include <QListWidget>
#include <QMenuBar>
#include <QMessageBox>
#include <QPainterPath>
#include <QProgressBar>
#include <QSlider>
#include <QSplitter>
#include <QStatusBar>
#include <QTableView>
#include <QTimer>
#include <QToolBar>
#include <QVBoxLayout>
#include <QtConcurrent/QtConcurrentRun>
#include <map>
#include <set>

#include "furnigraph/error.h"
#include "furnigraph/io.h"
#include "item_models.h"
#include "screenshot.h"
#include "widgets.h"

namespace fg::ui {

/// What a background detection hands back.
struct InspectorWindow::Job {
  QString path;
  Cloud cloud;
  LevelResult level;
  DetectionResult result;
  std::shared_ptr<const PreparedCloud> display;
  bool has_truth = false;
  SceneTruth truth;
  QString truth_note;  ///< why a JSON beside the scene was not taken as its ground truth
  QString error;
  bool cancelled = false;
  double ms = 0;
};

namespace {

QTableView* table(QAbstractItemModel* m, QWidget* parent) {
  QTableView* t = makeTable(m, parent);
  t->setSelectionMode(QAbstractItemView::SingleSelection);
  t->setEditTriggers(QAbstractItemView::NoEditTriggers);
  return t;
}

/// The simulator's ground truth beside a scene: scene_000.pcd -> scene_000.json (docs/SIMULATOR.md).
QString truthPathOf(const QString& scene) {
  const QFileInfo f(scene);
  return f.dir().filePath(f.completeBaseName() + QStringLiteral(".json"));
}

}  // namespace

ComparisonGraphView::ComparisonGraphView(QWidget* parent) : QGraphicsView(parent) {
  scene_ = new QGraphicsScene(this);
  setScene(scene_);
  setRenderHint(QPainter::Antialiasing);
  setBackgroundBrush(QColor(250, 250, 247));
  setMinimumSize(200, 160);
}

void ComparisonGraphView::resizeEvent(QResizeEvent* event) {
  QGraphicsView::resizeEvent(event);
  fitInView(scene_->sceneRect(), Qt::KeepAspectRatio);
}

void ComparisonGraphView::addNode(ComponentType t, const QPointF& at, const QString& text, bool dim) {
  QPainterPath path;
  if (t == ComponentType::Horizontal)
    path.addRoundedRect(-30, -10, 60, 20, 4, 4);
  else if (t == ComponentType::Vertical)
    path.addRoundedRect(-11, -22, 22, 44, 4, 4);
  else
    path.addEllipse(-13, -13, 26, 26);
  auto* item = scene_->addPath(path, QPen(Qt::black, 1.2), dim ? QColor(215, 215, 215) : typeColor(t));
  item->setPos(at);
  item->setZValue(2);
  auto* label = scene_->addSimpleText(text);
  const QRectF b = label->boundingRect();
  label->setPos(at + QPointF(-b.width() / 2, path.boundingRect().bottom() + 1));
  label->setZValue(3);
}

void ComparisonGraphView::addMatch(const QPointF& p, const QPointF& q, int i, float similarity) {
  auto* line = scene_->addLine(QLineF(p + QPointF(32, 0), q - QPointF(32, 0)), QPen(QColor(40, 110, 220), 1.8));
  line->setZValue(1);
  // Its similarity on a plate over the line, at a third, half or two thirds of the way (by row):
  // lines that cross in the middle keep their labels apart and readable.
  auto* sim = new QGraphicsSimpleTextItem(QString::number(double(similarity), 'f', 2));
  sim->setBrush(QColor(40, 110, 220));
  const double t = 0.35 + 0.15 * double(i % 3);
  const QPointF at = p + QPointF(32, 0) + t * ((q - QPointF(32, 0)) - (p + QPointF(32, 0)));
  const QRectF br = sim->boundingRect();
  auto* plate = scene_->addRect(
      QRectF(at.x() - br.width() / 2 - 2, at.y() - br.height() / 2 - 1, br.width() + 4, br.height() + 2),
      QPen(QColor(40, 110, 220, 90)), QBrush(QColor(252, 252, 250, 235)));
  plate->setZValue(3);
  plate->setData(0, QStringLiteral("similarity"));
  sim->setParentItem(plate);
  sim->setPos(at.x() - br.width() / 2, at.y() - br.height() / 2);
  ++lines_;
}

void ComparisonGraphView::show(const InspectedScene& s, int graph, int model, int subgraph) {
  scene_->clear();
  lines_ = 0;
  if (!s.result || graph < 0 || model < 0 || std::size_t(graph) >= s.result->comparisons.size()) {
    scene_->addSimpleText(tr("Select a detection or a cell of Table 6.1"))->setBrush(QColor(110, 110, 110));
    scene_->setSceneRect(scene_->itemsBoundingRect());
    return;
  }
  const ModelComparison& mc = s.result->comparisons[std::size_t(graph)][std::size_t(model)];
  const FurnitureModelFile& m = s.library->models[std::size_t(model)];
  const SceneGraph& sg = s.result->graphs[std::size_t(graph)];
  const int k = subgraph >= 0 ? subgraph : mc.best >= 0 ? mc.best : (mc.subgraphs.empty() ? -1 : 0);
  auto shape = [this](ComponentType t, const QPointF& at, const QString& text, bool dim) { addNode(t, at, text, dim); };
  const double row = 70, right = 230;
  auto* title_m = scene_->addSimpleText(
      tr("model %1\n%2")
          .arg(QString::fromStdString(m.name),
               k >= 0 ? QString::fromStdString(mc.subgraphs[std::size_t(k)].name) : tr("not a candidate")));
  title_m->setPos(-title_m->boundingRect().width() / 2, -70);
  auto* title_s = scene_->addSimpleText(tr("scene graph\nof H%1").arg(sg.main));
  title_s->setPos(right - title_s->boundingRect().width() / 2, -70);
  // The scene graph's components: the main H first, then the adjacent ones.
  std::vector<int> comps{sg.main};
  for (int c : sg.components)
    if (c != sg.main) comps.push_back(c);
  std::map<int, QPointF> at_scene;
  std::set<int> matched;
  if (k >= 0)
    for (const NodeMatch& nm : mc.subgraphs[std::size_t(k)].nodes)
      if (nm.component >= 0) matched.insert(nm.component);
  auto letter = [](const Component& c) {
    return QLatin1Char(c.type == ComponentType::Horizontal ? 'H' : c.type == ComponentType::Vertical ? 'V' : 'L');
  };
  for (std::size_t i = 0; i < comps.size(); ++i) {
    const Component& c = s.result->components[std::size_t(comps[i])];
    const QPointF p(right, row * double(i));
    at_scene[comps[i]] = p;
    shape(c.type, p,
          QStringLiteral("%1%2 · %3 m · %4 m²")
              .arg(letter(c))
              .arg(comps[i])
              .arg(c.height, 0, 'f', 2)
              .arg(c.area, 0, 'f', 2),
          k >= 0 && !matched.count(comps[i]));
  }
  // Occluders (not adjacent, hiding the H's edge): optional, grey unless a node took them.
  const std::size_t adjacent = comps.size();
  for (std::size_t i = 0; i < sg.occluders.size(); ++i) {
    const int o = sg.occluders[i];
    const Component& c = s.result->components[std::size_t(o)];
    const QPointF p(right, row * double(adjacent + i));
    at_scene[o] = p;
    shape(c.type, p, tr("%1%2 · hides H%3's edge").arg(letter(c)).arg(o).arg(sg.main), !matched.count(o));
  }
  // The parts of an H occluder (an arm's side beside the arm's top): optional too.
  for (std::size_t i = 0; i < sg.occluder_parts.size(); ++i) {
    const int o = sg.occluder_parts[i];
    const Component& c = s.result->components[std::size_t(o)];
    const QPointF p(right, row * double(adjacent + sg.occluders.size() + i));
    at_scene[o] = p;
    shape(c.type, p, tr("%1%2 · beside an H hiding H%3").arg(letter(c)).arg(o).arg(sg.main), !matched.count(o));
  }
  // Things lying on the H (a book, a box): shown below, grey, in no comparison.
  const std::size_t shown = adjacent + sg.occluders.size() + sg.occluder_parts.size();
  for (std::size_t i = 0; i < sg.resting.size(); ++i) {
    const Component& c = s.result->components[std::size_t(sg.resting[i])];
    shape(c.type, QPointF(right, row * double(shown + i)),
          tr("%1%2 · lies on H%3").arg(letter(c)).arg(sg.resting[i]).arg(sg.main), true);
  }
  if (k >= 0) {
    const SubgraphScore& sc = mc.subgraphs[std::size_t(k)];
    for (std::size_t i = 0; i < sc.nodes.size(); ++i) {
      const NodeMatch& nm = sc.nodes[i];
      const fg::Node* n = m.graph.node(nm.node);
      if (!n) continue;
      const QPointF p(0, row * double(i));
      shape(n->type, p,
            QStringLiteral("%1 %2 · w %3 %")
                .arg(nm.node)
                .arg(QString::fromStdString(n->label))
                .arg(100.0 * double(nm.weight), 0, 'f', 0),
            nm.component < 0);
      if (nm.component < 0 || !at_scene.count(nm.component)) continue;
      const QPointF q = at_scene[nm.component];
      addMatch(p, q, int(i), nm.similarity.s);
    }
    const QString verdict = subgraphVerdict(sc, s.params);
    const bool vetoed = !sc.rejection.empty() && !subgraphCosted(sc, s.params);
    auto* score =
        scene_->addSimpleText(verdict.isEmpty() ? tr("graph similarity s_F = %1").arg(double(sc.score), 0, 'f', 3)
                                                : tr("s_F = %1, %2").arg(double(sc.score), 0, 'f', 3).arg(verdict));
    score->setBrush(verdict.isEmpty() ? QColor(30, 120, 30) : vetoed ? QColor(190, 30, 30) : QColor(170, 110, 0));
    score->setPos(right / 2 - score->boundingRect().width() / 2,
                  row * double(std::max(sc.nodes.size(), shown + sg.resting.size())) - 10);
  }
  scene_->setSceneRect(scene_->itemsBoundingRect().adjusted(-20, -20, 20, 20));
  fitInView(scene_->sceneRect(), Qt::KeepAspectRatio);
}

InspectorWindow::InspectorWindow(QWidget* parent) : QMainWindow(parent) {
  setWindowTitle(tr("FurniGraph — detection inspector"));
  view_ = new CloudView(this);
  view_->setMinimumSize(480, 360);
  setCentralWidget(view_);
  status_ = new QLabel(this);
  statusBar()->addPermanentWidget(status_, 1);
  progress_ = new QProgressBar(this);
  progress_->setRange(0, 1000);
  progress_->setMaximumWidth(260);
  progress_->setVisible(false);
  statusBar()->addPermanentWidget(progress_);
  poll_ = new QTimer(this);
  poll_->setInterval(50);
  connect(poll_, &QTimer::timeout, this, [this] {
    const CancelFlag* f = jobs_.progress();
    if (!f) return;
    progress_->setValue(int(1000 * f->fraction()));
    progress_->setFormat(f->stage() + QStringLiteral(" %p%"));
  });

  detections_model_ = new DetectionsModel(this);
  similarity_model_ = new SimilarityModel(this);
  comparison_model_ = new ComparisonModel(this);
  detections_view_ = table(detections_model_, this);
  similarity_view_ = table(similarity_model_, this);
  similarity_view_->setSelectionBehavior(QAbstractItemView::SelectItems);
  comparison_view_ = table(comparison_model_, this);

  QWidget* controls = buildControls();
  buildDocks(controls);
  buildMenus();
  status_->setText(tr("Choose a model library and open a scene"));
  resize(1500, 950);
}

QWidget* InspectorWindow::buildControls() {
  // Thresholds (re-run the matching only) and the running precision / recall.
  auto* controls = new QWidget(this);
  auto* cl = new QVBoxLayout(controls);
  auto slider = [&](const QString& name, float value, QSlider*& s, QLabel*& l) {
    auto* row = new QHBoxLayout;
    row->addWidget(new QLabel(name));
    s = new QSlider(Qt::Horizontal);
    s->setRange(0, 100);
    s->setValue(int(std::lround(100 * double(value))));
    l = new QLabel;
    l->setMinimumWidth(40);
    row->addWidget(s, 1);
    row->addWidget(l);
    cl->addLayout(row);
  };
  slider(tr("Candidate threshold (Table 6.1)"), params_.candidate_threshold, candidate_, candidate_label_);
  slider(tr("Detection threshold (eq. 5.11)"), params_.detection_threshold, detection_, detection_label_);
  verify_ = new QCheckBox(tr("Verify against the sensor"));
  verify_->setObjectName(QStringLiteral("verify"));
  verify_->setToolTip(
      tr("Pose each model on its scene plane, verify it against the sensor (what the sensor sees "
         "through where the posed model says there is something) and give each detection's front"));
  verify_->setChecked(params_.verify);
  cl->addWidget(verify_);
  connect(verify_, &QCheckBox::toggled, this, &InspectorWindow::setVerify);
  tally_label_ = new QLabel(tr("No ground truth yet"));
  tally_label_->setWordWrap(true);
  cl->addWidget(tally_label_);
  cl->addWidget(new QLabel(tr("Model library problems:")));
  problems_ = new QListWidget;
  problems_->setMaximumHeight(90);
  cl->addWidget(problems_);
  cl->addStretch(1);
  auto update_labels = [this] {
    candidate_label_->setText(QString::number(candidate_->value() / 100.0, 'f', 2));
    detection_label_->setText(QString::number(detection_->value() / 100.0, 'f', 2));
  };
  update_labels();
  for (QSlider* s : {candidate_, detection_})
    connect(s, &QSlider::valueChanged, this, [this, update_labels] {
      update_labels();
      setThresholds(float(candidate_->value()) / 100.0f, float(detection_->value()) / 100.0f);
    });

  return controls;
}

void InspectorWindow::buildDocks(QWidget* controls) {
  QDockWidget* dets =
      addDock(this, tr("Detections"), QStringLiteral("detections_dock"), detections_view_, Qt::LeftDockWidgetArea);
  QDockWidget* ctl = addDock(this, tr("Thresholds and ground truth"), QStringLiteral("controls_dock"), controls,
                             Qt::LeftDockWidgetArea);
  splitDockWidget(dets, ctl, Qt::Vertical);
  QDockWidget* sim = addDock(this, tr("Main-node similarity (Table 6.1)"), QStringLiteral("similarity_dock"),
                             similarity_view_, Qt::BottomDockWidgetArea);
  comparison_graph_ = new ComparisonGraphView(this);
  auto* cmp_split = new QSplitter(Qt::Vertical, this);
  cmp_split->addWidget(comparison_view_);
  cmp_split->addWidget(comparison_graph_);
  cmp_split->setSizes({300, 400});
  comparison_view_->horizontalHeader()->setMaximumSectionSize(170);
  QDockWidget* cmp = addDock(this, tr("Graph comparison (Table 6.2, Fig. 6.3)"), QStringLiteral("comparison_dock"),
                             cmp_split, Qt::RightDockWidgetArea);
  resizeDocks({dets, cmp}, {430, 430}, Qt::Horizontal);
  resizeDocks({sim}, {190}, Qt::Vertical);

  // Selecting a detection shows its comparison; a Table 6.1 cell shows that comparison.
  connect(detections_view_->selectionModel(), &QItemSelectionModel::currentRowChanged, this,
          [this](const QModelIndex& i) { selectDetection(i.row()); });
  connect(similarity_view_->selectionModel(), &QItemSelectionModel::currentChanged, this, [this](const QModelIndex& i) {
    comparison_model_->select(i.row(), i.column());
    comparison_view_->resizeColumnsToContents();
    comparison_graph_->show({&result_, &library_, nullptr, nullptr}, i.row(), i.column());
  });
}

void InspectorWindow::buildMenus() {
  QMenu* file = menuBar()->addMenu(tr("&File"));
  file->addAction(tr("Open &scene..."), this,
                  [this] {
                    const QString p = QFileDialog::getOpenFileName(this, tr("Open scene"), QString(),
                                                                   tr("Point clouds (*.pcd *.ply *.png)"));
                    if (!p.isEmpty()) openScene(p);
                  })
      ->setShortcut(QKeySequence::Open);
  file->addAction(tr("Open scene &folder..."), this, [this] {
    const QString d = QFileDialog::getExistingDirectory(this, tr("Open a folder of scenes"));
    if (!d.isEmpty()) openFolder(d);
  });
  file->addAction(tr("Choose &model library..."), this, [this] {
    const QString d =
        QFileDialog::getExistingDirectory(this, tr("Model library (a folder of *.fgm.json)"), models_dir_);
    if (!d.isEmpty()) setModels(d);
  });
  file->addAction(tr("Depth image &intrinsics..."), this, &InspectorWindow::askIntrinsics);
  file->addSeparator();
  file->addAction(tr("Export &report (JSON)..."), this, [this] {
    const QString p =
        QFileDialog::getSaveFileName(this, tr("Export report"), QStringLiteral("detections.json"), tr("JSON (*.json)"));
    if (!p.isEmpty()) exportReport(p, true);  // the dialog asked before replacing
  });
  file->addAction(tr("Save s&creenshot..."), this, [this] {
    const QString p =
        QFileDialog::getSaveFileName(this, tr("Save screenshot"), QStringLiteral("inspector.png"), tr("PNG (*.png)"));
    if (p.isEmpty()) return;
    try {
      saveImage(grab().toImage(), p, true);
    } catch (const std::exception& e) {
      showError(QString::fromStdString(e.what()));
    }
  });
  file->addSeparator();
  file->addAction(tr("&Close"), this, &QWidget::close)->setShortcut(QKeySequence::Close);
  QToolBar* bar = addToolBar(tr("Scenes"));
  bar->setObjectName(QStringLiteral("scenes_toolbar"));
  bar->addAction(tr("◀ Previous"), this, &InspectorWindow::previous)->setShortcut(QKeySequence(Qt::Key_PageUp));
  bar->addAction(tr("Next ▶"), this, &InspectorWindow::next)->setShortcut(QKeySequence(Qt::Key_PageDown));
  bar->addAction(tr("Cancel"), this, &InspectorWindow::cancel)->setShortcut(QKeySequence(Qt::Key_Escape));
}

void InspectorWindow::askIntrinsics() {
  QDialog d(this);
  d.setWindowTitle(tr("Depth image intrinsics"));
  auto* form = new QFormLayout(&d);
  auto field = [&](const QString& name, double v, double lo, double hi, int dec) {
    auto* b = new QDoubleSpinBox(&d);
    b->setRange(lo, hi);
    b->setDecimals(dec);
    b->setValue(v);
    form->addRow(name, b);
    return b;
  };
  QDoubleSpinBox* fx = field(tr("fx [px]"), intrinsics_.fx, 1, 10000, 2);
  QDoubleSpinBox* fy = field(tr("fy [px]"), intrinsics_.fy, 1, 10000, 2);
  QDoubleSpinBox* cx = field(tr("cx [px]"), intrinsics_.cx, 0, 10000, 2);
  QDoubleSpinBox* cy = field(tr("cy [px]"), intrinsics_.cy, 0, 10000, 2);
  QDoubleSpinBox* scale = field(tr("depth units per metre"), intrinsics_.depth_scale, 1, 100000, 1);
  QDoubleSpinBox* far = field(tr("max depth [m]"), intrinsics_.max_depth, 0.1, 100, 2);
  auto* buttons = new QDialogButtonBox(QDialogButtonBox::Ok | QDialogButtonBox::Cancel, &d);
  form->addRow(buttons);
  connect(buttons, &QDialogButtonBox::accepted, &d, &QDialog::accept);
  connect(buttons, &QDialogButtonBox::rejected, &d, &QDialog::reject);
  if (d.exec() != QDialog::Accepted) return;
  intrinsics_ = {fx->value(), fy->value(), cx->value(), cy->value(), scale->value(), far->value()};
}

InspectorWindow::~InspectorWindow() {
  jobs_.stop();
  // The item models point into result_ and library_, which die before the child widgets: the
  // widgets are hidden (and ask the models for headers) only after this class's members are gone.
  detections_model_->setScene({});
  similarity_model_->setScene({});
  comparison_model_->setScene({});
  comparison_graph_->show({}, -1, -1);
}

void InspectorWindow::showError(const QString& m) {
  statusBar()->showMessage(m, 10000);
  if (interactive_) QMessageBox::critical(this, tr("FurniGraph inspector"), m);
}

QString InspectorWindow::setModels(const QString& dir) {
  if (busy()) {
    const QString m = tr("%1: still detecting; cancel it first (Esc)").arg(dir);
    showError(m);
    return m;
  }
  try {
    // The models' clouds only when verifying (setVerify reads them when it is turned on).
    ModelLibrary lib = loadModelLibrary(dir.toStdString(), params_.verify);
    library_ = std::move(lib);
  } catch (const std::exception& e) {
    const QString m = QString::fromStdString(e.what());
    showError(m);
    return m;
  }
  models_dir_ = dir;
  showLibraryProblems();
  tally_ = EvaluationTally{};
  tallied_.clear();
  // A new library: the scene shown is matched again (its extraction stays).
  if (!result_.extraction.components.empty() || !scene_.isEmpty())
    setThresholds(params_.candidate_threshold, params_.detection_threshold);
  return {};
}

void InspectorWindow::openScene(const QString& path) {
  if (library_.models.empty()) {
    const QString m = tr("%1: choose a model library first (File > Choose model library)").arg(path);
    showError(m);
    emit failed(m);
    return;
  }
  // A scene still loading is superseded: its job is cancelled and its result dropped (the newest
  // scene asked for is the one shown).
  const ModelLibrary* lib = &library_;  // not changed while a job runs (setModels is refused then)
  const DetectionParams params = params_;
  const ExtractionParams extraction = extraction_;
  const DepthIntrinsics intrinsics = intrinsics_;
  progress_->setValue(0);
  progress_->setVisible(true);
  poll_->start();
  status_->setText(tr("Detecting in %1…").arg(QFileInfo(path).fileName()));
  if (!busy()) QApplication::setOverrideCursor(Qt::BusyCursor);  // once for a run of superseding jobs
  jobs_.start<std::shared_ptr<Job>>(
      [=](CancelFlag& flag) {
        auto job = std::make_shared<Job>();
        job->path = path;
        const auto t0 = std::chrono::steady_clock::now();
        try {
          job->cloud = loadCloud(path.toStdString(), LoadOptions{}, intrinsics);
          requireUsableGeometry(job->cloud, path.toStdString());
          // As `furnigraph-cli detect` does: level (VIEWPOINT, floor at z = 0), then detect.
          job->level = levelCloud(job->cloud, LevelParams{}, path.toStdString(), &flag);
          job->result = detectFurniture(job->cloud, *lib, params, extraction, &flag);
          job->display = CloudView::prepare(job->cloud);
          const QString tp = truthPathOf(path);
          if (QFileInfo::exists(tp)) {
            // A JSON of another format beside the scene (not the simulator's ground truth) is no
            // reason to refuse the scene: it opens without ground truth, and the window says why.
            try {
              job->truth = readSceneTruth(tp.toStdString());
              markExpected(job->truth, job->cloud, EvaluationParams{});
              job->has_truth = true;
            } catch (const InputError& e) {
              job->truth = SceneTruth{};
              job->truth_note = QString::fromStdString(e.what());
            }
          }
        } catch (const CancelledError&) {
          job->cancelled = true;
        } catch (const std::exception& e) {
          job->error = QString::fromStdString(e.what());
        }
        job->ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
        return job;
      },
      [this](std::shared_ptr<Job>& job) { onJobDone(std::move(job)); });
}

void InspectorWindow::cancel() {
  jobs_.cancel();
}

void InspectorWindow::waitForJobs() {
  jobs_.wait();
}

void InspectorWindow::onJobDone(std::shared_ptr<Job> job) {
  QApplication::restoreOverrideCursor();
  poll_->stop();
  progress_->setVisible(false);
  if (job->cancelled) {
    status_->setText(statusText() + tr("  ·  cancelled"));
    return;
  }
  if (!job->error.isEmpty()) {
    status_->setText(statusText());
    showError(job->error);
    emit failed(job->error);
    return;
  }
  cloud_ = std::move(job->cloud);
  level_ = job->level;
  result_ = std::move(job->result);
  scene_ = job->path;
  has_truth_ = job->has_truth;
  truth_ = std::move(job->truth);
  truth_note_ = job->truth_note;
  scene_ms_ = job->ms;
  view_->setPrepared(job->display);
  judge();
  showResult();
  view_->setCameraPreset(CloudView::Preset::Perspective, 1.3);
  setWindowTitle(tr("FurniGraph — detection inspector — %1").arg(QFileInfo(scene_).fileName()));
  emit sceneDone(scene_);
}

QString InspectorWindow::openFolder(const QString& dir) {
  QDir d(dir);
  if (!d.exists()) {
    const QString m = tr("%1: is not a folder").arg(dir);
    showError(m);
    return m;
  }
  QStringList list;
  for (const QFileInfo& f :
       d.entryInfoList({QStringLiteral("*.pcd"), QStringLiteral("*.ply")}, QDir::Files, QDir::Name))
    list << f.absoluteFilePath();
  if (list.isEmpty()) {
    const QString m = tr("%1: holds no scenes (*.pcd, *.ply)").arg(dir);
    showError(m);
    return m;
  }
  scenes_ = list;
  index_ = 0;
  tally_ = EvaluationTally{};
  tallied_.clear();
  openScene(scenes_.first());
  return {};
}

void InspectorWindow::next() {  // while a scene loads: the next one supersedes it
  if (scenes_.isEmpty() || index_ + 1 >= scenes_.size()) return;
  openScene(scenes_[++index_]);
}

void InspectorWindow::previous() {
  if (scenes_.isEmpty() || index_ <= 0) return;
  openScene(scenes_[--index_]);
}

void InspectorWindow::showLibraryProblems() {
  problems_->clear();
  for (const auto& p : library_.problems) problems_->addItem(QString::fromStdString(p.message));
  for (const auto& p : library_.warnings) problems_->addItem(QString::fromStdString(p.message));
  if (library_.problems.empty() && library_.warnings.empty())
    problems_->addItem(tr("none: %1 models loaded").arg(library_.models.size()));
}

void InspectorWindow::setVerify(bool on) {
  if (busy()) {  // the running job reads the library and its own copy of the parameters
    const QSignalBlocker b(verify_);
    verify_->setChecked(params_.verify);
    showError(tr("still detecting; cancel it first (Esc)"));
    return;
  }
  params_.verify = on;
  if (on && !library_.models.empty()) {
    loadModelShapes(library_);  // those not read yet; the list of problems shows the ones missing
    showLibraryProblems();
  }
  {
    const QSignalBlocker b(verify_);
    verify_->setChecked(on);
  }
  setThresholds(params_.candidate_threshold, params_.detection_threshold);
}

void InspectorWindow::setThresholds(float candidate, float detection) {
  params_.candidate_threshold = candidate;
  params_.detection_threshold = detection;
  {
    const QSignalBlocker a(candidate_), b(detection_);
    candidate_->setValue(int(std::lround(100 * double(candidate))));
    detection_->setValue(int(std::lround(100 * double(detection))));
    candidate_label_->setText(QString::number(double(candidate), 'f', 2));
    detection_label_->setText(QString::number(double(detection), 'f', 2));
  }
  if (scene_.isEmpty() || busy() || library_.models.empty()) return;
  const auto t0 = std::chrono::steady_clock::now();
  matchScene(cloud_, library_, params_, extraction_, result_);  // the extraction is kept
  const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  judge();
  showResult();
  statusBar()->showMessage(tr("Matched again in %1 ms (the extraction is kept)").arg(ms, 0, 'f', 1), 5000);
}

void InspectorWindow::judge() {
  judgement_ = SceneJudgement{};
  if (!has_truth_) return;
  std::vector<std::string> classes;
  for (const auto& m : library_.models)
    if (std::find(classes.begin(), classes.end(), m.cls) == classes.end()) classes.push_back(m.cls);
  judgement_ = judgeDetections(result_.detections, truth_, classes, EvaluationParams{});
  // The running tally counts each scene once, with the thresholds it was first judged at.
  if (!tallied_.contains(scene_)) {
    for (const auto& c : classes) tally_.per_class[c];
    tally_.add(judgement_, result_.detections, truth_);
    tallied_ << scene_;
  }
}

void InspectorWindow::showResult() {
  const InspectedScene s{&result_, &library_, has_truth_ ? &judgement_ : nullptr, has_truth_ ? &truth_ : nullptr,
                         &params_};
  detections_model_->setScene(s);
  similarity_model_->setScene(s);
  comparison_model_->setScene(s);
  comparison_model_->select(-1, -1);
  comparison_graph_->show(s, -1, -1);
  // The best detection's comparison is shown first (Table 6.2 for it); the camera stays on the scene.
  selected_ = -1;
  framing_ = false;
  if (!result_.detections.empty()) detections_view_->selectRow(0);
  framing_ = true;
  selected_ = -1;  // the scene is drawn whole until a detection is picked
  detections_view_->resizeColumnsToContents();
  similarity_view_->resizeColumnsToContents();
  drawScene();
  showTally();
}

void InspectorWindow::drawScene() {
  // The scene's components by type; H components no detection uses are drawn pale ("not detected").
  std::vector<char> used(result_.components.size(), 0);
  for (const Detection& d : result_.detections)
    for (int c : d.components)
      if (c >= 0 && std::size_t(c) < used.size()) used[std::size_t(c)] = 1;
  // The selected detection's components are drawn at full strength, the rest of the scene dimmed.
  std::vector<char> chosen(result_.components.size(), 0);
  const bool selection = selected_ >= 0 && std::size_t(selected_) < result_.detections.size();
  if (selection)
    for (int c : result_.detections[std::size_t(selected_)].components)
      if (c >= 0 && std::size_t(c) < chosen.size()) chosen[std::size_t(c)] = 1;
  auto dim = [](QColor c) { return QColor((c.red() + 2 * 90) / 3, (c.green() + 2 * 93) / 3, (c.blue() + 2 * 99) / 3); };
  std::vector<std::uint32_t> colors(cloud_.size(), 0x5a5d63u);
  for (std::size_t c = 0; c < result_.components.size(); ++c) {
    const Component& k = result_.components[c];
    QColor col = result_.wall[c] ? QColor(120, 140, 125) : typeColor(k.type);
    if (k.type == ComponentType::Horizontal && !used[c] && !result_.wall[c]) col = QColor(250, 240, 200);
    if (selection && !chosen[c]) col = dim(col);
    for (int i : k.indices)
      if (i >= 0 && std::size_t(i) < colors.size()) colors[std::size_t(i)] = packRgb(col);
  }
  view_->setCustomColors(colors);
  // Detections as boxes with their class, model and score; true boxes (white) when there is ground truth.
  std::vector<BoxOverlay> boxes;
  std::vector<TextLabel> labels;
  for (std::size_t k = 0; k < result_.detections.size(); ++k) {
    const Detection& d = result_.detections[k];
    QColor c(80, 170, 255);
    if (has_truth_ && k < judgement_.detections.size())
      c = judgement_.detections[k].verdict == fg::Verdict::TruePositive    ? QColor(60, 220, 90)
          : judgement_.detections[k].verdict == fg::Verdict::FalsePositive ? QColor(255, 70, 60)
                                                                           : QColor(200, 200, 80);
    if (int(k) == selected_) c = c.lighter(135);
    boxes.push_back({d.box, c, int(k) == selected_ ? 5.0f : 2.5f,
                     d.verification.done ? d.verification.front : Eigen::Vector2f::Zero()});
    // (CloudView lays the labels out on the screen: none over another, none off the edge.)
    labels.push_back({d.box.center + Eigen::Vector3f(0, 0, 0.5f * d.box.size.z() + 0.12f),
                      QStringLiteral("%1 · %2 · %3")
                          .arg(QString::fromStdString(d.cls), QString::fromStdString(d.model_name))
                          .arg(double(d.score), 0, 'f', 2),
                      c});
  }
  // The true boxes: white, orange for the pieces no detection found (misses).
  if (has_truth_)
    for (std::size_t t = 0; t < truth_.objects.size(); ++t) {
      const TruthObject& o = truth_.objects[t];
      if (o.kind != "furniture" || !o.expected) continue;
      const bool missed =
          std::find(judgement_.missed.begin(), judgement_.missed.end(), int(t)) != judgement_.missed.end();
      boxes.push_back({o.box, missed ? QColor(255, 160, 40) : QColor(235, 235, 235), missed ? 2.0f : 1.0f});
      if (missed)
        labels.push_back({o.box.center + Eigen::Vector3f(0, 0, 0.5f * o.box.size.z() + 0.12f),
                          tr("missed: %1").arg(QString::fromStdString(o.cls)), QColor(255, 160, 40)});
    }
  view_->setOverlays(boxes);
  view_->setLabels(labels);
  view_->refresh();
}

void InspectorWindow::showTally() {
  if (has_truth_) {
    std::size_t tp = 0, fp = 0;
    for (const auto& j : judgement_.detections)
      tp += j.verdict == fg::Verdict::TruePositive, fp += j.verdict == fg::Verdict::FalsePositive;
    const ClassCounts& o = tally_.overall;
    tally_label_->setText(
        tr("This scene: %1 true, %2 false, %3 missed.\nOver %4 scenes: precision %5, recall %6, F1 %7")
            .arg(tp)
            .arg(fp)
            .arg(judgement_.missed.size())
            .arg(tallied_.size())
            .arg(o.precision(), 0, 'f', 3)
            .arg(o.recall(), 0, 'f', 3)
            .arg(o.f1(), 0, 'f', 3));
  } else {
    tally_label_->setText(truth_note_.isEmpty()
                              ? tr("No ground truth beside this scene (the simulator writes scene_NNN.json).")
                              : tr("Opened without ground truth: %1").arg(truth_note_));
  }
  status_->setText(statusText());
  if (!truth_note_.isEmpty()) statusBar()->showMessage(tr("Opened without ground truth: %1").arg(truth_note_), 10000);
}

void InspectorWindow::showDetection(int k) {
  if (k >= 0 && std::size_t(k) < result_.detections.size()) detections_view_->selectRow(k);
}

void InspectorWindow::selectDetection(int k) {
  if (k < 0 || std::size_t(k) >= result_.detections.size()) return;
  const Detection& d = result_.detections[std::size_t(k)];
  similarity_view_->setCurrentIndex(similarity_model_->index(d.graph, d.model));  // shows its comparison
  comparison_model_->select(d.graph, d.model);
  comparison_view_->resizeColumnsToContents();
  comparison_graph_->show({&result_, &library_, nullptr, nullptr}, d.graph, d.model);
  // In 3D: its box and components highlighted, the camera on it (not for the first detection a
  // new scene selects by itself: the scene is framed whole then).
  selected_ = k;
  if (!framing_) return;
  drawScene();
  view_->frameSphere(d.box.center, 0.5f * d.box.size.norm());
}

QString InspectorWindow::statusText() const {
  if (scene_.isEmpty()) return tr("No scene");
  QString s = tr("%1  ·  %2 components, %3 scene graphs, %4 detections  ·  %5 ms (extract %6, graphs %7, match %8)")
                  .arg(QFileInfo(scene_).fileName())
                  .arg(result_.components.size())
                  .arg(result_.graphs.size())
                  .arg(result_.detections.size())
                  .arg(scene_ms_, 0, 'f', 0)
                  .arg(result_.timings.extract_ms, 0, 'f', 1)
                  .arg(result_.timings.graphs_ms, 0, 'f', 1)
                  .arg(result_.timings.match_ms, 0, 'f', 1);
  if (!scenes_.isEmpty()) s += tr("  ·  scene %1 of %2").arg(index_ + 1).arg(scenes_.size());
  s += QStringLiteral("  ·  ") + QString::fromStdString(level_.summary);
  return s;
}

QString InspectorWindow::reportJson() const {
  if (scene_.isEmpty()) return {};
  return QString::fromStdString(sceneReportJson(scene_.toStdString(), level_.summary, result_, library_));
}

QString InspectorWindow::exportReport(const QString& path, bool overwrite) {
  try {
    if (scene_.isEmpty()) throw InputError(path.toStdString(), "no scene to report on yet");
    if (!overwrite && QFileInfo::exists(path))
      throw InputError(path.toStdString(), "already exists (use --force to replace it)");
    // Core's atomic writer, not QSaveFile: Qt 5.15's QSaveFile commits a file cut short when the disk
    // fills up (a short write is not reported), core checks every write (docs/RELIABILITY.md).
    const QByteArray text = reportJson().toUtf8();
    writeFileAtomically(path.toStdString(), overwrite,
                        [&](std::ostream& os) { os.write(text.constData(), text.size()); });
  } catch (const std::exception& e) {
    const QString m = QString::fromStdString(e.what());
    showError(m);
    return m;
  }
  statusBar()->showMessage(tr("Wrote %1").arg(path), 5000);
  return {};
}

}  // namespace fg::ui
