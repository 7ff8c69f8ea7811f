// The authoring workbench (issue 7), Qt Test under Xvfb:
//  - the item models without a window (QAbstractItemModelTester; edits through setData are undoable);
//  - a scripted end-to-end run: open the demo chair views, Run all, check the graph; remove an edge,
//    mark an opposite pair, change a weight and a type; undo all, redo all; save; reopen; the model
//    equals the one saved; the CLI reads it;
//  - Cancel during registration leaves the session as it was;
//  - the GUI thread's longest stall while the 8-view, 2.4-million-point demo is loaded and run;
//  - render tests of the 3D view and the graph editor against committed baselines.
#include <chrono>
#include <cmath>
#include <csignal>

#include <sys/resource.h>

#include <QVTKOpenGLNativeWidget.h>
#include <QAbstractItemModelTester>
#include <QAction>
#include <QComboBox>
#include <QDir>
#include <QDockWidget>
#include <QDoubleSpinBox>
#include <QElapsedTimer>
#include <QGraphicsSimpleTextItem>
#include <QGuiApplication>
#include <QHeaderView>
#include <QLabel>
#include <QMessageBox>
#include <QProcess>
#include <QPushButton>
#include <QScreen>
#include <QSettings>
#include <QSignalSpy>
#include <QStatusBar>
#include <QSurfaceFormat>
#include <QTableView>
#include <QTemporaryDir>
#include <QTimer>
#include <QWheelEvent>
#include <QtTest>

#include "baseline.h"
#include "furnigraph/error.h"
#include "furnigraph/graph_edit.h"
#include "furnigraph/model.h"
#include "graph_editor.h"
#include "item_models.h"
#include "main_window.h"
#include "message_log.h"
#include "pipeline_panel.h"
#include "plots.h"
#include "screenshot.h"
#include "session.h"

using namespace fg;
using namespace fg::ui;

namespace {

QStringList demoViews() {
  QStringList out;
  for (const QFileInfo& f :
       QDir(QStringLiteral(FG_DEMO_DIR)).entryInfoList({QStringLiteral("view_*.pcd")}, QDir::Files, QDir::Name))
    out << f.absoluteFilePath();
  return out;
}

std::string graphJson(const FurnitureGraph& g) {
  FurnitureModelFile m;
  m.name = "x";
  m.cls = "chair";
  m.graph = g;
  m.tool = "t";
  m.date = "d";
  return modelToJson(m);
}

Node makeNode(int id, ComponentType t, float h, float area, Eigen::Vector3f c, Eigen::Vector3f normal) {
  Node n;
  n.id = id;
  n.type = t;
  n.features = {h, 0.01f, area};
  n.uncertainty = {0.02f, 0.01f, 0.1f * area};
  n.center = c;
  n.normal = normal;
  n.points = 1000;
  n.box.center = c;
  n.box.size = Eigen::Vector3f(0.3f, 0.3f, 0.3f);
  n.label = "n" + std::to_string(id);
  return n;
}

FurnitureGraph smallGraph() {
  FurnitureGraph g;
  g.nodes = {makeNode(0, ComponentType::Horizontal, 0.45f, 0.2f, {0, 0, 0.45f}, {0, 0, 1}),
             makeNode(1, ComponentType::Vertical, 0.7f, 0.1f, {0, 0.2f, 0.7f}, {0, 1, 0}),
             makeNode(2, ComponentType::Leg, 0.2f, 0.02f, {0.2f, 0.2f, 0.2f}, {1, 0, 0})};
  g.nodes[0].main = true;
  g.edges = {{0, 1}, {0, 2}};
  updateSubgraphs(g);
  return g;
}

bool waitRun(AuthorSession* s, int ms = 300000) {
  QSignalSpy done(s, &AuthorSession::finished), failed(s, &AuthorSession::failed),
      cancelled(s, &AuthorSession::cancelled);
  QElapsedTimer t;
  t.start();
  while (s->busy() && t.elapsed() < ms) QTest::qWait(20);
  QTest::qWait(20);
  return !done.isEmpty() && failed.isEmpty() && cancelled.isEmpty();
}

bool openViewsAndWait(MainWindow& w, const QStringList& paths) {
  QSignalSpy ok(&w, &MainWindow::cloudLoaded);
  w.openViews(paths);
  return ok.wait(300000);
}

/// Answers the next message box that opens (modal: its own event loop runs this timer) with `b`,
/// and keeps its text in `text`.
void answerMessageBox(QMessageBox::StandardButton b, QString* text = nullptr) {
  auto* t = new QTimer;
  t->setInterval(20);
  QObject::connect(t, &QTimer::timeout, [t, b, text] {
    auto* box = qobject_cast<QMessageBox*>(QApplication::activeModalWidget());
    if (!box || !box->button(b)) return;
    if (text) *text = box->text();
    t->stop();
    t->deleteLater();
    box->button(b)->click();
  });
  t->start();
}

}  // namespace

class WorkbenchTest : public QObject {
  Q_OBJECT
 private slots:
  void histogramDrawsRoundTwoOnlyWhenItFoundAPeak() {
    // A result by hand: 10 bins, one round-1 peak, then a round-2 peak on the residual.
    ExtractionResult r;
    r.histogram_z0 = 0.03f;
    r.bin_size = 0.02f;
    r.histogram = {0, 5, 900, 5, 0, 40, 0, 0, 0, 0};
    r.peak_histogram = r.histogram;
    r.polyline = {{0.04f, 0}, {0.08f, 900}, {0.12f, 0}};
    HistogramPeak p1;
    p1.bin_lo = 1, p1.bin_hi = 3, p1.bin_max = 2, p1.z_lo = 0.05f, p1.z_hi = 0.11f, p1.points = 910, p1.kept = true;
    r.peaks = {p1};
    r.residual_histogram = {0, 5, 10, 5, 0, 40, 0, 0, 0, 0};
    r.residual_polyline = {{0.04f, 0}, {0.14f, 40}, {0.16f, 0}};
    HistogramPlot plot;
    plot.setExtraction(&r);
    const int one_round = plot.seriesCount();
    HistogramPeak p2 = p1;
    p2.bin_lo = p2.bin_hi = p2.bin_max = 5, p2.z_lo = 0.13f, p2.z_hi = 0.15f, p2.points = 40, p2.round = 2;
    r.peaks.push_back(p2);
    plot.setExtraction(&r);
    // One more band, the residual curve and its polyline.
    QCOMPARE(plot.seriesCount(), one_round + 3);
    r.peaks.back().kept = false;  // a round-2 peak too small to examine: no residual drawn
    plot.setExtraction(&r);
    QCOMPARE(plot.seriesCount(), one_round);
    ProjectionView view;
    r.peaks.back().kept = true;
    r.peak_images.resize(2);
    view.setExtraction(&r);
    QVERIFY(view.findChild<QComboBox*>()->itemText(1).contains(QStringLiteral("round 2")));
    QVERIFY(!view.findChild<QComboBox*>()->itemText(0).contains(QStringLiteral("round 2")));
  }

  void itemModelsPassTheTesterAndEditsAreUndoable() {
    AuthorSession s;
    ComponentsModel comps(&s);
    SubgraphModel subs(&s);
    FeatureWeightsModel fw(&s);
    ViewsModel views(&s);
    QAbstractItemModelTester t1(&comps, QAbstractItemModelTester::FailureReportingMode::QtTest);
    QAbstractItemModelTester t2(&subs, QAbstractItemModelTester::FailureReportingMode::QtTest);
    QAbstractItemModelTester t3(&fw, QAbstractItemModelTester::FailureReportingMode::QtTest);
    QAbstractItemModelTester t4(&views, QAbstractItemModelTester::FailureReportingMode::QtTest);
    QCOMPARE(comps.rowCount(), 0);
    s.setGraph(smallGraph());
    QCOMPARE(comps.rowCount(), 3);
    QCOMPARE(comps.index(0, ComponentsModel::Id).data().toString(), QStringLiteral("0 ★"));
    QCOMPARE(comps.index(2, ComponentsModel::Type).data().toString(), QStringLiteral("leg"));
    QCOMPARE(comps.index(1, ComponentsModel::Height).data().toString(), QStringLiteral("0.700"));
    // The whole graph's three weights and one row per (subgraph, node).
    std::size_t rows = s.graph().nodes.size();
    for (const Subgraph& sg : s.graph().subgraphs) rows += sg.nodes.size();
    QCOMPARE(subs.rowCount(), int(rows));
    QCOMPARE(fw.index(0, 0).data(Qt::EditRole).toDouble(), double(defaultFeatureWeights()[0].height));

    const std::string before = graphJson(s.graph());
    QVERIFY(comps.setData(comps.index(2, ComponentsModel::Type), QStringLiteral("vertical")));
    QCOMPARE(s.graph().nodes[2].type, ComponentType::Vertical);
    QVERIFY(!comps.setData(comps.index(2, ComponentsModel::Type), QStringLiteral("sofa")));
    QVERIFY(comps.lastError().contains(QStringLiteral("sofa")));
    // The only horizontal node is the main node: it keeps its type.
    QVERIFY(!comps.setData(comps.index(0, ComponentsModel::Type), QStringLiteral("leg")));
    QVERIFY(comps.setData(comps.index(1, ComponentsModel::EpsArea), 0.05));
    QCOMPARE(s.graph().nodes[1].uncertainty.area, 0.05f);
    QVERIFY(comps.setData(comps.index(1, ComponentsModel::Label), QStringLiteral("backrest")));
    QVERIFY(subs.setData(subs.index(0, SubgraphModel::Weight), 50.0));
    QCOMPARE(s.graph().weights[0], 0.5f);
    QVERIFY(fw.setData(fw.index(2, 1), 0.3));
    QCOMPARE(s.graph().feature_weights[2].height_std, 0.3f);
    QVERIFY(!fw.setData(fw.index(2, 1), -1.0));
    QCOMPARE(s.undoStack()->count(), 5);
    while (s.undoStack()->canUndo()) s.undoStack()->undo();
    QCOMPARE(graphJson(s.graph()), before);

    // Views: two tiny clouds; visibility is checkable and reported.
    Cloud a, b;
    a.points = {Eigen::Vector3f(0, 0, 0), Eigen::Vector3f(1, 0, 0)};
    b.points = {Eigen::Vector3f(0, 1, 0)};
    a.width = 2, b.width = 1;
    std::vector<Cloud> clouds{a, b};
    s.setViews({QStringLiteral("/x/a.pcd"), QStringLiteral("/x/b.pcd")}, clouds);
    QCOMPARE(views.rowCount(), 2);
    QCOMPARE(views.index(0, ViewsModel::Name).data().toString(), QStringLiteral("a.pcd"));
    QCOMPARE(views.index(0, ViewsModel::Points).data().toULongLong(), 2ull);
    QSignalSpy vis(&views, &ViewsModel::visibilityChanged);
    QVERIFY(views.setData(views.index(1, 0), Qt::Unchecked, Qt::CheckStateRole));
    QVERIFY(!views.visible(1));
    QCOMPARE(vis.size(), 1);
  }

  void parameterFieldsShowTheirRangeAndTakeNothingOutsideIt() {
    AuthorSession s;
    PipelinePanel panel(&s);
    AuthorParams defaults;  // authoring's own (levelling forced, unlike the level stage's auto)
    int reals = 0;
    for (ParamGroup g : {ParamGroup::Level, ParamGroup::Segment, ParamGroup::Registration, ParamGroup::Extraction,
                         ParamGroup::Graph, ParamGroup::Author})
      for (const ParamSpec& spec : paramSpecs(g)) {
        QWidget* w = panel.field(g, spec.name);
        QVERIFY2(w, spec.name.c_str());
        QVERIFY2(!w->font().bold(), spec.name.c_str());  // at its default
        if (auto* d = qobject_cast<QDoubleSpinBox*>(w)) {
          ++reals;
          // The range's ends and the default are shown, and held, as they are: no end rounded to 0.
          const auto near = [](double a, double b) {
            return std::abs(a - b) <= 1e-6 * std::max(1.0, std::abs(b));
          };  // floats
          QVERIFY2(near(d->minimum(), spec.min_value), spec.name.c_str());
          QVERIFY2(near(d->maximum(), spec.max_value), spec.name.c_str());
          QVERIFY2(near(d->value(), spec.get(paramsOf(defaults, g))), spec.name.c_str());
          QVERIFY2(d->singleStep() >= std::pow(10.0, -d->decimals()) - 1e-12, spec.name.c_str());
        }
        if (spec.kind == ParamSpec::Kind::Choice) {
          for (const std::string& c : spec.choices)
            QVERIFY2(w->toolTip().contains(QString::fromStdString(c)), spec.name.c_str());
          QVERIFY(w->toolTip().contains(QStringLiteral("choices:")));
        }
      }
    QVERIFY(reals > 20);
    auto type = [](QDoubleSpinBox* box, const char* text) {
      box->setFocus();
      box->selectAll();
      QTest::keyClicks(box, QString::fromLatin1(text));
      QTest::keyClick(box, Qt::Key_Enter);
    };
    // icp-voxel's range is 0.002-0.2 m: 0.008 is taken as typed, 0 is not (the field stays at 0.002 or more).
    auto* voxel = qobject_cast<QDoubleSpinBox*>(panel.field(ParamGroup::Registration, "icp-voxel"));
    QVERIFY(voxel);
    type(voxel, "0.008");
    QCOMPARE(s.params().registration.voxel, 0.008f);
    QVERIFY(voxel->font().bold());  // differs from its default
    type(voxel, "0");
    QVERIFY(voxel->value() >= 0.002 - 1e-12);
    QVERIFY(s.params().registration.voxel >= 0.002f - 1e-9f);
    auto* bin = qobject_cast<QDoubleSpinBox*>(panel.field(ParamGroup::Extraction, "bin-size"));
    QVERIFY(bin);
    type(bin, "0.005");
    QCOMPARE(s.params().extraction.bin_size, 0.005f);
    s.setParams(AuthorParams{});  // Defaults: nothing bold
    QVERIFY(!voxel->font().bold() && !bin->font().bold());
  }

  void sessionKeepsWhatAParameterChangeDoesNotTouch() {
    AuthorSession s;
    Cloud a;
    a.points = {Eigen::Vector3f(0, 0, 0)};
    s.setViews({QStringLiteral("a.pcd")}, {a});
    QCOMPARE(s.stage(), Stage::Loaded);
    s.setParam(ParamGroup::Extraction, "bin-size", 0.03);
    QCOMPARE(s.params().extraction.bin_size, 0.03f);
    QVERIFY_EXCEPTION_THROWN(s.setParam(ParamGroup::Extraction, "no-such", 1), InputError);
    QCOMPARE(stageOf(ParamGroup::Registration), Stage::Registered);
    QCOMPARE(stageOf(ParamGroup::Extraction), Stage::Extracted);
    QCOMPARE(stageOf(ParamGroup::Graph), Stage::Graphed);
  }

  void endToEndAuthoringEditingSavingAndReopening() {
    MainWindow w;
    w.setInteractive(false);
    w.resize(1600, 1000);
    w.show();
    QVERIFY(QTest::qWaitForWindowExposed(&w));
    const QStringList views = demoViews();
    QCOMPARE(views.size(), 8);

    // The GUI thread's longest stall while 8 views (2.46 M points) load and the pipeline runs.
    QElapsedTimer clock;
    qint64 last = 0, worst = 0;
    QTimer tick;
    tick.setInterval(5);
    clock.start();
    connect(&tick, &QTimer::timeout, [&] {
      const qint64 now = clock.elapsed();
      worst = std::max(worst, now - last);
      last = now;
    });
    tick.start();
    QVERIFY(openViewsAndWait(w, views));
    QCOMPARE(w.session()->viewCount(), 8);
    QTest::qWait(200);  // the views' first frame (drawn on the next turn of the event loop) belongs to loading
    const qint64 load_worst = worst;
    worst = 0;
    last = clock.elapsed();
    QVERIFY(w.pipeline()->runAllButton()->isEnabled());
    QTest::mouseClick(w.pipeline()->runAllButton(), Qt::LeftButton);
    QVERIFY(w.session()->busy());
    QVERIFY(waitRun(w.session()));
    tick.stop();
    qInfo("GUI thread: longest stall %lld ms while loading 8 views, %lld ms while running the pipeline (%.0f ms)",
          load_worst, worst, w.session()->lastRunMs());
    // The figures go to docs/WORKBENCH.md; speed goals are not timed tests (the machine may be
    // busy). What is asserted is the design: no step of loading or of the run holds the GUI thread
    // for a large share of its work (a pipeline on the GUI thread would stall it for seconds).
    // FG_STALL_LIMIT_MS: 1000, times 4 in the sanitized Debug build (tests/CMakeLists.txt).
    QVERIFY2(worst < FG_STALL_LIMIT_MS,
             qPrintable(QStringLiteral("the GUI thread stalled %1 ms during the run").arg(worst)));
    QVERIFY2(load_worst < FG_STALL_LIMIT_MS,
             qPrintable(QStringLiteral("the GUI thread stalled %1 ms while loading").arg(load_worst)));

    // The chair's graph: a main H seat, a V backrest, legs; the display shows it by type.
    AuthorSession* s = w.session();
    const FurnitureGraph g0 = s->graph();
    int h = 0, v = 0, l = 0;
    for (const Node& n : g0.nodes)
      (n.type == ComponentType::Horizontal ? h : n.type == ComponentType::Vertical ? v : l)++;
    QVERIFY(h >= 1 && v >= 1 && l >= 3);
    QVERIFY(g0.node(g0.mainNode()));
    QCOMPARE(g0.node(g0.mainNode())->type, ComponentType::Horizontal);
    QCOMPARE(w.displayMode(), DisplayMode::ComponentsByType);
    QCOMPARE(w.componentsModel()->rowCount(), int(g0.nodes.size()));
    QVERIFY(w.histogram()->seriesCount() >= 4);
    QVERIFY(!w.projections()->image().isNull());
    QVERIFY(s->dirty());
    QVERIFY(w.windowTitle().contains(QStringLiteral("[*]")));
    // Hovering a histogram peak lights its points in the 3D view.
    const auto& peak0 = s->result().extraction.peak_point_indices.at(0);
    w.histogram()->hoverPeak(0);
    QCOMPARE(std::size_t(std::count(w.display().colors.begin(), w.display().colors.end(), 0xffffffu)), peak0.size());
    w.histogram()->hoverPeak(-1);
    QCOMPARE(std::count(w.display().colors.begin(), w.display().colors.end(), 0xffffffu), 0);
    // Frame times of the components display (for docs/PERFORMANCE.md).
    std::vector<double> frames;
    for (int k = 0; k < 5; ++k) {
      QElapsedTimer ft;
      ft.start();
      w.view()->renderImage();
      frames.push_back(double(ft.nsecsElapsed()) / 1e6);
    }
    std::sort(frames.begin(), frames.end());
    qInfo("3D view: %zu points, median frame %.1f ms (render + read back)", w.display().cloud.size(), frames[2]);

    // Shared selection: picking a node in the graph selects its table row and lights its points.
    const int main = g0.mainNode();
    w.selectNodes({main});
    QCOMPARE(w.componentsTable()->selectionModel()->selectedRows().size(), 1);
    QCOMPARE(w.graphEditor()->selectedNodes(), QList<int>{main});
    std::size_t lit = 0;
    for (int id : w.display().node_of_point) lit += id == main;
    QCOMPARE(lit, std::size_t(g0.node(main)->indices->size()));

    // Edits: remove an edge, mark an opposite pair, change a weight and a type.
    const Edge e = g0.edges.front();
    w.graphEditor()->setSelectedNodes({e.a, e.b});
    QCOMPARE(w.graphEditor()->toggleEdgeOfSelection(), QString());
    QVERIFY(std::find(s->graph().edges.begin(), s->graph().edges.end(), e) == s->graph().edges.end());
    int leg = -1, back = -1;
    for (const Node& n : s->graph().nodes) {
      if (n.type == ComponentType::Leg && leg < 0) leg = n.id;
      if (n.type == ComponentType::Vertical && back < 0) back = n.id;
    }
    QVERIFY(leg >= 0 && back >= 0);
    ComponentsModel* cm = w.componentsModel();
    QVERIFY(cm->setData(cm->index(leg, ComponentsModel::Type), QStringLiteral("vertical")));
    QCOMPARE(s->graph().node(leg)->type, ComponentType::Vertical);
    w.graphEditor()->setSelectedNodes({std::min(leg, back), std::max(leg, back)});
    QCOMPARE(w.graphEditor()->toggleOppositeOfSelection(), QString());
    QCOMPARE(s->graph().opposite.size(), g0.opposite.size() + 1);
    QVERIFY(w.subgraphModel()->setData(w.subgraphModel()->index(0, SubgraphModel::Weight), 40.0));
    QCOMPARE(s->graph().weights[0], 0.4f);
    // A refused edit is reported and changes nothing.
    QSignalSpy refused(w.graphEditor(), &GraphEditor::editRefused);
    w.graphEditor()->setSelectedNodes({main, leg});
    QVERIFY(!w.graphEditor()->toggleOppositeOfSelection().isEmpty());
    QCOMPARE(refused.size(), 1);
    QCOMPARE(s->undoStack()->count(), 4);
    const std::string edited = graphJson(s->graph());

    while (s->undoStack()->canUndo()) s->undoStack()->undo();
    QCOMPARE(graphJson(s->graph()), graphJson(g0));
    while (s->undoStack()->canRedo()) s->undoStack()->redo();
    QCOMPARE(graphJson(s->graph()), edited);

    // Save; it never replaces without being asked; reopen; the CLI reads it.
    QTemporaryDir dir;
    s->setModelName(QStringLiteral("demo_chair"), QStringLiteral("chair"));
    const QString path = dir.filePath(QStringLiteral("demo_chair.fgm.json"));
    QCOMPARE(w.saveModelTo(path, false), QString());
    QVERIFY(QFile::exists(dir.filePath(QStringLiteral("demo_chair.pcd"))));
    QVERIFY(!s->dirty());
    QVERIFY(!w.saveModelTo(path, false).isEmpty());  // exists: never replaced without being asked
    const FurnitureModelFile saved = readModel(path.toStdString());
    QCOMPARE(graphJson(saved.graph), edited);
    QCOMPARE(saved.sources.size(), std::size_t(8));
    // A project restores the whole session: views, parameters, the edited graph, the model file.
    s->setParam(ParamGroup::Graph, "opposite-angle", 150.0);  // unchanged value: nothing goes stale
    const QString project = dir.filePath(QStringLiteral("session.fgproj.json"));
    QCOMPARE(w.saveProjectTo(project, false), QString());
    QVERIFY(!w.saveProjectTo(project, false).isEmpty());
    {
      // A full disk (RLIMIT_FSIZE: writing past 256 bytes fails with EFBIG): both saves fail with a message,
      // the files saved before are byte for byte what they were, no temporary file is left behind.
      auto bytes = [](const QString& p) {
        QFile f(p);
        return f.open(QIODevice::ReadOnly) ? f.readAll() : QByteArray();
      };
      const QString cloud = dir.filePath(QStringLiteral("demo_chair.pcd"));
      const QByteArray model0 = bytes(path), cloud0 = bytes(cloud), project0 = bytes(project);
      const QStringList files0 = QDir(dir.path()).entryList(QDir::Files | QDir::Hidden);
      struct rlimit old {};
      QCOMPARE(getrlimit(RLIMIT_FSIZE, &old), 0);
      const auto old_handler = std::signal(SIGXFSZ, SIG_IGN);
      struct rlimit full = old;
      full.rlim_cur = 256;
      QCOMPARE(setrlimit(RLIMIT_FSIZE, &full), 0);
      const QString model_error = w.saveModelTo(path, true), project_error = w.saveProjectTo(project, true, true);
      QCOMPARE(setrlimit(RLIMIT_FSIZE, &old), 0);
      std::signal(SIGXFSZ, old_handler);
      QVERIFY2(model_error.contains(QStringLiteral("demo_chair")) && model_error.contains(QStringLiteral("disk full")),
               qPrintable(model_error));
      QVERIFY2(!project_error.isEmpty(), "the project save reports the failure");
      QCOMPARE(bytes(path), model0);
      QCOMPARE(bytes(cloud), cloud0);
      QCOMPARE(bytes(project), project0);
      QCOMPARE(QDir(dir.path()).entryList(QDir::Files | QDir::Hidden), files0);
    }
    {
      MainWindow w2;
      w2.setInteractive(false);
      QSignalSpy restored(&w2, &MainWindow::projectRestored);
      QCOMPARE(w2.openProjectFrom(project), QString());
      QVERIFY(restored.wait(300000));
      QCOMPARE(w2.session()->viewCount(), 8);
      QCOMPARE(w2.session()->stage(), Stage::Graphed);
      QCOMPARE(graphJson(w2.session()->graph()), edited);
      QCOMPARE(authorParamsJson(w2.session()->params()), authorParamsJson(s->params()));
      QCOMPARE(w2.session()->modelPath(), path);
      QVERIFY(!w2.session()->dirty());
      for (const Node& n : w2.session()->graph().nodes)
        QVERIFY2(n.indices != nullptr, "every node has its points back");
    }
    QCOMPARE(w.openModelFrom(path), QString());
    QCOMPARE(graphJson(s->graph()), edited);
    QCOMPARE(s->result().registration.merged.size(), w.session()->result().registration.merged.size());
    QVERIFY(s->result().registration.merged.size() > 1000);
    QProcess cli;
    cli.start(QStringLiteral(FG_CLI_EXE), {QStringLiteral("model"), QStringLiteral("show"), path});
    QVERIFY(cli.waitForFinished(60000));
    QCOMPARE(cli.exitCode(), 0);
    QVERIFY(QString::fromUtf8(cli.readAllStandardOutput()).contains(QStringLiteral("demo_chair")));
    // A broken model is refused with the reader's message; the session keeps its model.
    const QString broken = dir.filePath(QStringLiteral("broken.fgm.json"));
    QFile f(broken);
    QVERIFY(f.open(QIODevice::WriteOnly));
    f.write("{\"format\": \"furnigraph-model\"");
    f.close();
    QVERIFY(w.openModelFrom(broken).contains(QStringLiteral("broken.fgm.json")));
    QCOMPARE(graphJson(s->graph()), edited);
    // A model named ../victim is refused, and Save never writes outside the model's folder.
    QFile saved_file(path);
    QVERIFY(saved_file.open(QIODevice::ReadOnly));
    QString text = QString::fromUtf8(saved_file.readAll());
    saved_file.close();
    text.replace(QStringLiteral("\"name\": \"demo_chair\""), QStringLiteral("\"name\": \"../victim\""));
    const QString victim_model = dir.filePath(QStringLiteral("victim.fgm.json"));
    QFile victim_file(victim_model);
    QVERIFY(victim_file.open(QIODevice::WriteOnly));
    victim_file.write(text.toUtf8());
    victim_file.close();
    QVERIFY(w.openModelFrom(victim_model).contains(QStringLiteral("plain file name")));
    QCOMPARE(graphJson(s->graph()), edited);
    const QString outside = QFileInfo(dir.path() + QStringLiteral("/../victim.pcd")).absoluteFilePath();
    QFile::remove(outside);
    // The model is named after the file it is saved as, its cloud too: a name set before (or
    // inherited) never names the files.
    s->setModelName(QStringLiteral("../victim"), QStringLiteral("chair"));
    QCOMPARE(w.saveModelTo(path, true), QString());
    QVERIFY2(!QFile::exists(outside), "nothing written outside the model's folder");
    QCOMPARE(s->modelName(), QStringLiteral("demo_chair"));
    QCOMPARE(QString::fromStdString(readModel(path.toStdString()).cloud), QStringLiteral("demo_chair.pcd"));
    const QString other = dir.filePath(QStringLiteral("combo_test.fgm.json"));
    const QByteArray chair_cloud = [&] {
      QFile f(dir.filePath(QStringLiteral("demo_chair.pcd")));
      return f.open(QIODevice::ReadOnly) ? f.readAll() : QByteArray();
    }();
    QCOMPARE(w.saveModelTo(other, false), QString());
    QVERIFY(QFile::exists(dir.filePath(QStringLiteral("combo_test.pcd"))));
    QCOMPARE(QString::fromStdString(readModel(other.toStdString()).name), QStringLiteral("combo_test"));
    QFile again(dir.filePath(QStringLiteral("demo_chair.pcd")));
    QVERIFY(again.open(QIODevice::ReadOnly));
    QCOMPARE(again.readAll(), chair_cloud);  // the other model's cloud is untouched
    QVERIFY(w.saveModelTo(dir.filePath(QStringLiteral(".fgm.json")), true).contains(QStringLiteral("model name")));
    QVERIFY(w.saveModelTo(path, true).isEmpty());
    s->setModelName(QStringLiteral("demo_chair"), QStringLiteral("chair"));
  }

  void aKilledSessionIsRecoveredFromItsAutosave() {
    QTemporaryDir dir;
    const QString recovery = dir.filePath(QStringLiteral("recovery.fgproj.json"));
    // The real program, autosaving every 300 ms, killed (SIGKILL) once it has saved.
    QProcess p;
    QProcessEnvironment env = QProcessEnvironment::systemEnvironment();
    env.insert(QStringLiteral("FURNIGRAPH_AUTOSAVE_MS"), QStringLiteral("300"));
    env.insert(QStringLiteral("FURNIGRAPH_RECOVERY_FILE"), recovery);
    p.setProcessEnvironment(env);
    p.start(QStringLiteral(FG_GUI_EXE), demoViews());
    QVERIFY(p.waitForStarted(30000));
    QElapsedTimer t;
    t.start();
    while (!QFile::exists(recovery) && t.elapsed() < 120000) QTest::qWait(100);
    QVERIFY2(QFile::exists(recovery), "the session was autosaved");
    p.kill();
    QVERIFY(p.waitForFinished(30000));
    QVERIFY(QFile::exists(recovery));
    // The next start offers it; restoring it brings the views back.
    MainWindow w;
    w.setInteractive(false);
    QSignalSpy restored(&w, &MainWindow::projectRestored);
    QCOMPARE(w.openProjectFrom(recovery), QString());
    QVERIFY(restored.wait(300000));
    QCOMPARE(w.session()->viewCount(), 8);
    QCOMPARE(w.session()->viewPaths(), demoViews());
    // A normal close removes the recovery file.
    qputenv("FURNIGRAPH_RECOVERY_FILE", recovery.toLocal8Bit());
    QCOMPARE(w.autosave(), QString());
    QVERIFY(QFile::exists(recovery));
    QVERIFY(w.close());
    QVERIFY(!QFile::exists(recovery));
    qunsetenv("FURNIGRAPH_RECOVERY_FILE");
  }

  void openingViewsWithUnsavedEditsAsksAndStartsANewSession() {
    // Name and class proposed from the views, never inherited.
    QCOMPARE(proposedModelClass(QStringLiteral("sofa_2")), QStringLiteral("couch"));
    QCOMPARE(proposedModelClass(QStringLiteral("Coffee-Table")), QStringLiteral("center_table"));
    QCOMPARE(proposedModelClass(QStringLiteral("dining_chair")), QStringLiteral("chair"));
    QCOMPARE(proposedModelClass(QStringLiteral("views")), QString());
    QCOMPARE(proposedModelClass(QStringLiteral("bedside_table")), QString());
    QCOMPARE(proposedModelClass(QStringLiteral("bed_140")), QStringLiteral("bed"));
    QCOMPARE(proposedModelName({QStringLiteral("/a/my chair/v1.pcd"), QStringLiteral("/a/my chair/v2.pcd")}),
             QStringLiteral("my_chair"));
    QCOMPARE(proposedModelName({QStringLiteral("/a/b/bed 3.ply")}), QStringLiteral("bed_3"));

    MainWindow w;
    w.setInteractive(false);
    w.show();
    const QStringList views = demoViews();
    QVERIFY(openViewsAndWait(w, views));
    AuthorSession* s = w.session();
    QCOMPARE(s->modelName(), QStringLiteral("chair_views"));
    QCOMPARE(s->modelClass(), QStringLiteral("chair"));
    s->run(Stage::Graphed);
    QVERIFY(waitRun(s));
    QVERIFY(s->hasGraph());
    QCOMPARE(s->edit(QStringLiteral("label"), [](FurnitureGraph& g) { setNodeLabel(g, g.nodes.front().id, "seat?"); }),
             QString());
    QVERIFY(s->dirty());
    QVERIFY(w.isWindowModified());
    s->setModelName(QStringLiteral("old_model"), QStringLiteral("bed"));

    // Cancel: the session is as it was; the views are not even read.
    w.setInteractive(true);
    QString asked;
    answerMessageBox(QMessageBox::Cancel, &asked);
    QSignalSpy loaded(&w, &MainWindow::cloudLoaded);
    w.openViews({views.first()});
    QVERIFY(asked.contains(QStringLiteral("unsaved changes")));
    QTest::qWait(300);
    QCOMPARE(loaded.count(), 0);
    QCOMPARE(s->viewCount(), 8);
    QVERIFY(s->hasGraph() && s->dirty() && s->undoStack()->count() == 1);

    // Discard: the one view is a new session, with nothing of the last one.
    answerMessageBox(QMessageBox::Discard);
    w.openViews({views.first()});
    QVERIFY(loaded.wait(60000));
    QCOMPARE(s->viewCount(), 1);
    QCOMPARE(s->stage(), Stage::Loaded);
    QVERIFY(!s->hasGraph());
    QCOMPARE(s->undoStack()->count(), 0);
    QVERIFY(!s->dirty());
    QVERIFY(!w.isWindowModified());
    QVERIFY(s->modelPath().isEmpty());
    QCOMPARE(s->modelName(), QFileInfo(views.first()).completeBaseName());  // not old_model
    QCOMPARE(s->modelClass(), QString());                                   // not bed
    QVERIFY(s->result().registration.merged.empty());
    // Nothing is asked now (no unsaved edits): another set of views opens at once.
    w.setInteractive(false);
    QVERIFY(openViewsAndWait(w, views));
    QCOMPARE(s->viewCount(), 8);
  }

  void theStatusBarShowsEachMessageAndTheLogKeepsThem() {
    MainWindow w;
    w.setInteractive(false);
    w.show();
    MessageLog* log = w.messageLog();
    auto* summary = w.findChild<QLabel*>(QStringLiteral("status_summary"));
    QVERIFY(log && summary);
    auto logged = [log](const QString& what, LogLevel level) {
      for (const auto& e : log->entries())
        if (e.level == level && e.text.contains(what)) return true;
      return false;
    };
    QVERIFY(openViewsAndWait(w, demoViews()));
    QVERIFY(logged(QStringLiteral("Opened"), LogLevel::Info));
    AuthorSession* s = w.session();
    s->run(Stage::Graphed);
    QVERIFY(waitRun(s));
    QVERIFY(logged(QStringLiteral("Run finished"), LogLevel::Info));
    int verdicts = 0;
    for (const auto& e : log->entries())
      verdicts += e.text.contains(QStringLiteral(": accepted")) || e.text.contains(QStringLiteral(": rejected"));
    QCOMPARE(verdicts, 8);  // one per view
    const int nodes = int(s->graph().nodes.size());
    QVERIFY(summary->text().contains(QStringLiteral("graph %1 nodes").arg(nodes)));
    // An edit: the summary's counts follow, the log names it.
    QCOMPARE(s->edit(QStringLiteral("remove node"), [](FurnitureGraph& g) { removeNode(g, g.nodes.back().id); }),
             QString());
    QVERIFY(summary->text().contains(QStringLiteral("graph %1 nodes").arg(nodes - 1)));
    QVERIFY(logged(QStringLiteral("Edit: remove node"), LogLevel::Info));
    QVERIFY(!logged(QStringLiteral("set by hand"), LogLevel::Warning));  // the weights were the areas'
    // A weight set by hand, then a structural edit: it recomputes the weights, and says so.
    QCOMPARE(
        s->edit(QStringLiteral("weight"), [](FurnitureGraph& g) { setNodeWeight(g, -1, g.nodes.front().id, 0.6f); }),
        QString());
    QVERIFY(!logged(QStringLiteral("set by hand"), LogLevel::Warning));
    QCOMPARE(s->edit(QStringLiteral("remove node"), [](FurnitureGraph& g) { removeNode(g, g.nodes.back().id); }),
             QString());
    QVERIFY(logged(QStringLiteral("set by hand are gone"), LogLevel::Warning));
    QVERIFY(w.statusBar()->currentMessage().contains(QStringLiteral("set by hand")));
    s->undoStack()->undo();  // the node and the hand-set weight back
    QVERIFY(summary->text().contains(QStringLiteral("graph %1 nodes").arg(nodes - 1)));
    // A save: its message is what the status bar shows (the summary gives way to it), and logged.
    QTemporaryDir dir;
    QCOMPARE(w.saveModelTo(dir.filePath(QStringLiteral("logged.fgm.json")), false), QString());
    QVERIFY(w.statusBar()->currentMessage().startsWith(QStringLiteral("Saved")));
    QVERIFY(!summary->isVisible());
    w.statusBar()->clearMessage();
    QVERIFY(summary->isVisible());
    QVERIFY(logged(QStringLiteral("logged.fgm.json"), LogLevel::Info));
    // An error is logged as one (the file exists and may not be replaced).
    QVERIFY(!w.saveModelTo(dir.filePath(QStringLiteral("logged.fgm.json")), false).isEmpty());
    QVERIFY(log->entries().back().level == LogLevel::Error);
    // Cancel: the summary is the session's again, not "Running the pipeline".
    s->setParam(ParamGroup::Registration, "icp-voxel", 0.012);
    QSignalSpy progress(s, &AuthorSession::progress), cancelled(s, &AuthorSession::cancelled);
    w.pipeline()->runAllButton()->click();
    QVERIFY(progress.wait(60000));
    s->cancel();
    QVERIFY(cancelled.wait(60000));
    QVERIFY(w.statusBar()->currentMessage().startsWith(QStringLiteral("Cancelled")));
    QVERIFY(!summary->text().contains(QStringLiteral("Running")));
    QVERIFY(logged(QStringLiteral("Cancelled"), LogLevel::Info));
    // Every line carries its time; the text can be copied as a whole.
    QVERIFY(QRegularExpression(QStringLiteral("^\\d\\d:\\d\\d:\\d\\d  ")).match(log->text()).hasMatch());
  }

  void theLayoutIsRememberedAndResetAndTheComponentsShowEightRows() {
    QTemporaryDir dir;
    QSettings::setDefaultFormat(QSettings::IniFormat);
    QSettings::setPath(QSettings::IniFormat, QSettings::UserScope, dir.path());  // this test's own settings
    QSize closed;
    {
      MainWindow w;
      w.setInteractive(false);
      w.restoreLayout();  // nothing saved yet: most of the screen
      const QRect screen = QGuiApplication::primaryScreen()->availableGeometry();
      QVERIFY(w.width() >= screen.width() * 0.8 && w.height() >= screen.height() * 0.8);
      w.show();
      QVERIFY(QTest::qWaitForWindowExposed(&w));
      auto* plots = w.findChild<QDockWidget*>(QStringLiteral("plots_dock"));
      QVERIFY(plots && plots->isVisible());
      plots->hide();
      w.resize(1100, 900);
      QTest::qWait(50);
      closed = w.size();
      QVERIFY(w.close());  // saves the layout
    }
    {
      MainWindow w;
      w.setInteractive(false);
      w.restoreLayout();
      w.show();
      QVERIFY(QTest::qWaitForWindowExposed(&w));
      auto* plots = w.findChild<QDockWidget*>(QStringLiteral("plots_dock"));
      QVERIFY(!plots->isVisible());  // as the last run left it
      QCOMPARE(w.size(), closed);
      w.resetLayout();
      QVERIFY(plots->isVisible());
      // The components table has room for 8 rows whatever the layout.
      QTableView* components = nullptr;
      for (QTableView* t : w.findChildren<QTableView*>())
        if (t->model() && t->model()->columnCount() > 10) components = t;  // id, label, type, height, ... the ε columns
      QVERIFY(components);
      const int rows = (components->height() - components->horizontalHeader()->height()) /
                       components->verticalHeader()->defaultSectionSize();
      QVERIFY2(rows >= 8, qPrintable(QString::number(rows)));
      w.close();
    }
    QSettings::setPath(QSettings::IniFormat, QSettings::UserScope, QString());
    QSettings::setDefaultFormat(QSettings::NativeFormat);
  }

  void theGraphEditorZoomsAndItsPairActionsShowTheirState() {
    AuthorSession s;
    s.setGraph(smallGraph());  // 0 (main H) - 1 (V), 0 - 2 (leg)
    GraphEditor editor(&s);
    editor.resize(400, 300);
    editor.show();
    QVERIFY(QTest::qWaitForWindowExposed(&editor));
    // Labels in the UI's font; at 100 % they read as the rest of the window.
    int labels = 0;
    for (QGraphicsItem* it : editor.scene()->items())
      if (auto* t = dynamic_cast<QGraphicsSimpleTextItem*>(it)) {
        ++labels;
        QCOMPARE(t->font().pointSizeF(), QApplication::font().pointSizeF());
      }
    QVERIFY(labels >= 3);
    editor.setZoom(1.0);
    QCOMPARE(editor.zoom(), 1.0);
    // Ctrl+wheel zooms in by 15 % a notch; F fits the graph again.
    const QPointF at(200, 150);
    QWheelEvent wheel(at, editor.mapToGlobal(at.toPoint()), QPoint(), QPoint(0, 120), Qt::NoButton, Qt::ControlModifier,
                      Qt::NoScrollPhase, false);
    QApplication::sendEvent(editor.viewport(), &wheel);
    QVERIFY(std::abs(editor.zoom() - 1.15) < 1e-6);
    editor.resize(500, 400);  // a zoomed view keeps its zoom when resized
    QTest::qWait(20);
    QVERIFY(std::abs(editor.zoom() - 1.15) < 1e-6);
    editor.fitGraph();
    QVERIFY(editor.zoom() != 1.15);
    // The edge action says what it would do to the selected pair, and does it.
    auto edge01 = [&s] {
      for (const Edge& e : s.graph().edges)
        if (e.a == 0 && e.b == 1) return true;
      return false;
    };
    QAction* edge = editor.edgeAction();
    QVERIFY(!edge->isEnabled());
    editor.setSelectedNodes({0, 1});
    QVERIFY(edge->isEnabled() && edge->isChecked());
    QVERIFY(edge->text().startsWith(QStringLiteral("Remove edge")));
    edge->trigger();
    QVERIFY(!edge01());
    editor.setSelectedNodes({0, 1});
    QVERIFY(!edge->isChecked() && edge->text().startsWith(QStringLiteral("Add edge")));
    edge->trigger();
    QVERIFY(edge01());
    // Opposite sides take two vertical planes: not a plane and a leg.
    editor.setSelectedNodes({1, 2});
    QVERIFY(!editor.oppositeAction()->isEnabled());
  }

  void cancelDuringRegistrationLeavesTheSessionAsItWas() {
    MainWindow w;
    w.setInteractive(false);
    w.show();
    QVERIFY(openViewsAndWait(w, demoViews()));
    AuthorSession* s = w.session();
    QSignalSpy cancelled(s, &AuthorSession::cancelled);
    QSignalSpy progress(s, &AuthorSession::progress);
    s->run(Stage::Graphed);
    QVERIFY(progress.wait(60000));  // it is under way
    // While it runs, parameters and graph edits are refused: the run works on its own copy, and
    // its end replaces the results and the graph.
    const ParamSpec spec = paramSpecs(ParamGroup::Extraction).front();
    AuthorParams was = s->params();
    const double value = spec.get(paramsOf(was, ParamGroup::Extraction));
    QVERIFY_EXCEPTION_THROWN(s->setParam(ParamGroup::Extraction, spec.name, spec.max_value), InputError);
    QVERIFY_EXCEPTION_THROWN(s->setParams(AuthorParams{}), InputError);
    QVERIFY(!s->edit(QStringLiteral("nothing"), [](FurnitureGraph&) {}).isEmpty());
    QVERIFY(!s->undoStack()->canUndo());
    AuthorParams now = s->params();
    QCOMPARE(spec.get(paramsOf(now, ParamGroup::Extraction)), value);
    QVERIFY(w.pipeline()->cancelButton()->isEnabled());
    QTest::mouseClick(w.pipeline()->cancelButton(), Qt::LeftButton);
    QVERIFY(cancelled.wait(60000));
    QCOMPARE(s->stage(), Stage::Loaded);
    QVERIFY(!s->hasGraph());
    QVERIFY(s->result().registration.merged.empty());
    QVERIFY(s->levelledViews().empty());
    QVERIFY(!s->busy());
    QVERIFY(w.pipeline()->runAllButton()->isEnabled());
  }

  void rendersTheComponentsAndTheGraphLikeTheBaselines() {
    MainWindow w;
    w.setInteractive(false);
    w.resize(1600, 1000);
    w.show();
    QVERIFY(QTest::qWaitForWindowExposed(&w));
    w.view()->setPointBudget(std::size_t(1) << 24);  // every point: the image must not depend on frame times
    QVERIFY(openViewsAndWait(w, demoViews()));
    w.session()->run(Stage::Graphed);
    QVERIFY(waitRun(w.session()));
    QCOMPARE(w.view()->shownPoints(), w.view()->finitePoints());
    w.view()->setCameraPreset(CloudView::Preset::Perspective, 1.05);
    QTest::qWait(100);
    const QImage view = w.view()->renderImage();
    const QImage graph = w.graphEditor()->grab().toImage();
    QVERIFY(nonBackgroundFraction(view) > 0.05);
    QString why;
    QVERIFY2(matchesBaseline(view, QStringLiteral("components_3d"), &why), qPrintable(why));
    QVERIFY2(matchesBaseline(graph, QStringLiteral("graph_editor"), &why), qPrintable(why));
  }
};

int main(int argc, char** argv) {
  QSurfaceFormat::setDefaultFormat(QVTKOpenGLNativeWidget::defaultFormat());
  QApplication app(argc, argv);
  QApplication::setOrganizationName(QStringLiteral("FurniGraphTest"));
  WorkbenchTest t;
  return QTest::qExec(&t, argc, argv);
}

#include "test_workbench.moc"
