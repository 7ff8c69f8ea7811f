// The detection inspector (issue 8), Qt Test under Xvfb: a simulated scene folder with ground truth
// and the shipped models; the inspector's tables and report must agree exactly with
// `furnigraph-cli detect --json` for the same scenes; a threshold re-runs the matching; Next steps
// to the next scene; the running precision/recall; the headless --inspect screenshot; a render
// test against a baseline.
#include <QVTKOpenGLNativeWidget.h>
#include <QCheckBox>
#include <QDir>
#include <QGraphicsItem>
#include <QGraphicsScene>
#include <QJsonArray>
#include <QJsonDocument>
#include <QJsonObject>
#include <QProcess>
#include <QSignalSpy>
#include <QStatusBar>
#include <QSurfaceFormat>
#include <QTemporaryDir>
#include <QtTest>

#include "baseline.h"
#include "inspector.h"
#include "inspector_models.h"
#include "screenshot.h"

using namespace fg;
using namespace fg::ui;

namespace {

QJsonObject readJson(const QString& path) {
  QFile f(path);
  if (!f.open(QIODevice::ReadOnly)) return {};
  return QJsonDocument::fromJson(f.readAll()).object();
}

/// A scene's report without what differs between runs (timings) and how the file was named.
QJsonObject comparable(QJsonObject o) {
  o.remove(QStringLiteral("time_ms"));
  o.remove(QStringLiteral("timings_ms"));
  o.remove(QStringLiteral("file"));
  return o;
}

bool waitScene(InspectorWindow& w) {
  QSignalSpy done(&w, &InspectorWindow::sceneDone), failed(&w, &InspectorWindow::failed);
  QElapsedTimer t;
  t.start();
  while ((w.busy() || (done.isEmpty() && failed.isEmpty())) && t.elapsed() < 120000) QTest::qWait(20);
  return !done.isEmpty();
}

int run(const QString& exe, const QStringList& args, QString* err = nullptr) {
  QProcess p;
  p.start(exe, args);
  if (!p.waitForFinished(180000)) return -1;
  if (err) *err = QString::fromUtf8(p.readAllStandardError()).trimmed();
  return p.exitCode();
}

}  // namespace

class InspectorTest : public QObject {
  Q_OBJECT
  QTemporaryDir dir_;
  QString scenes_, cli_json_;

 private slots:
  void initTestCase() {
    scenes_ = dir_.filePath(QStringLiteral("scenes"));
    QCOMPARE(
        run(QStringLiteral(FG_CLI_EXE),
            {QStringLiteral("-q"), QStringLiteral("simulate"), QStringLiteral("scenes"), QStringLiteral("--count"),
             QStringLiteral("2"), QStringLiteral("--seed"), QStringLiteral("5"), QStringLiteral("--out"), scenes_}),
        0);
    cli_json_ = dir_.filePath(QStringLiteral("cli.json"));
    QCOMPARE(run(QStringLiteral(FG_CLI_EXE),
                 {QStringLiteral("-q"), QStringLiteral("detect"), QStringLiteral("--models"),
                  QStringLiteral(FG_MODELS_DIR), QStringLiteral("--json"), cli_json_,
                  scenes_ + QStringLiteral("/scene_000.pcd"), scenes_ + QStringLiteral("/scene_001.pcd")}),
             0);
  }

  void agreesWithTheCliSceneByScene() {
    const QJsonArray cli = readJson(cli_json_).value(QStringLiteral("scenes")).toArray();
    QCOMPARE(cli.size(), 2);
    InspectorWindow w;
    w.setInteractive(false);
    w.show();
    QCOMPARE(w.setModels(QStringLiteral(FG_MODELS_DIR)), QString());
    // Every model file of the folder (the shipped library).
    const int files = QDir(QStringLiteral(FG_MODELS_DIR)).entryList({QStringLiteral("*.fgm.json")}, QDir::Files).size();
    QVERIFY(files >= 19);
    QCOMPARE(w.library().models.size(), std::size_t(files));
    QCOMPARE(w.openFolder(scenes_), QString());
    QVERIFY(waitScene(w));
    QCOMPARE(w.scenes().size(), 2);
    for (int k = 0; k < 2; ++k) {
      if (k == 1) {
        w.next();
        QVERIFY(waitScene(w));
      }
      QCOMPARE(w.sceneIndex(), k);
      const QJsonObject c = cli[k].toObject();
      // The exported report is the CLI's, exactly.
      QCOMPARE(comparable(QJsonDocument::fromJson(w.reportJson().toUtf8()).object()), comparable(c));
      // Table 6.1: a row per scene graph, a column per model, the similarities and candidates.
      const QJsonArray graphs = c.value(QStringLiteral("graphs")).toArray();
      SimilarityModel* sim = w.similarityModel();
      QCOMPARE(sim->rowCount(), graphs.size());
      QCOMPARE(sim->columnCount(), files);
      for (int g = 0; g < graphs.size(); ++g) {
        const QJsonArray models = graphs[g].toObject().value(QStringLiteral("models")).toArray();
        for (int m = 0; m < models.size(); ++m) {
          const QJsonObject e = models[m].toObject();
          QCOMPARE(sim->index(g, m).data(Qt::EditRole).toDouble(),
                   e.value(QStringLiteral("main_similarity")).toObject().value(QStringLiteral("s")).toDouble());
          QCOMPARE(sim->index(g, m).data(Qt::UserRole).toBool(), e.value(QStringLiteral("candidate")).toBool());
        }
      }
      // The detections table.
      const QJsonArray dets = c.value(QStringLiteral("detections")).toArray();
      DetectionsModel* dm = w.detectionsModel();
      QCOMPARE(dm->rowCount(), dets.size());
      for (int d = 0; d < dets.size(); ++d) {
        const QJsonObject o = dets[d].toObject();
        QCOMPARE(dm->index(d, DetectionsModel::Class).data().toString(), o.value(QStringLiteral("class")).toString());
        QCOMPARE(dm->index(d, DetectionsModel::Model).data().toString(), o.value(QStringLiteral("model")).toString());
        QCOMPARE(dm->index(d, DetectionsModel::Score).data(Qt::EditRole).toDouble(),
                 o.value(QStringLiteral("score")).toDouble());
        QVERIFY(!dm->index(d, DetectionsModel::Judged).data().toString().isEmpty());  // the scene has ground truth
      }
      QVERIFY(w.hasTruth());
      QCOMPARE(w.view()->labelCount(),
               std::size_t(dets.size()) + w.judgement().missed.size());  // detections and misses
    }
    // Scene 1 has detections: the selected one's Table 6.2, its best subgraph scoring its score.
    const QJsonArray dets = cli[1].toObject().value(QStringLiteral("detections")).toArray();
    QVERIFY(dets.size() >= 1);
    const Detection& d0 = w.result().detections.front();
    ComparisonModel* cm = w.comparisonModel();
    cm->select(d0.graph, d0.model);
    QVERIFY(cm->rowCount() > 0);
    bool found = false;
    for (int r = 0; r < cm->rowCount(); ++r)
      if (cm->index(r, ComparisonModel::Subgraph).data().toString() == QString::fromStdString(d0.subgraph)) {
        QCOMPARE(cm->index(r, ComparisonModel::Score).data(Qt::EditRole).toDouble(), double(d0.score));
        found = true;
      }
    QVERIFY(found);
    // Fig. 6.3: one assignment line per matched node of the best subgraph.
    w.comparisonGraph()->show({&w.result(), &w.library(), nullptr, nullptr}, d0.graph, d0.model);
    int matched = 0;
    for (const NodeMatch& nm : d0.assignment) matched += nm.component >= 0;
    QCOMPARE(w.comparisonGraph()->assignmentLines(), matched);
    // Two scenes judged: the running tally holds both.
    std::size_t tp = 0;
    for (const auto& j : w.judgement().detections) tp += j.verdict == fg::Verdict::TruePositive;
    QVERIFY(w.tally().overall.tp >= tp);
    QVERIFY(w.tally().overall.tp + w.tally().overall.fn > 0);

    // A threshold re-runs only the matching: at 1.0 nothing is a candidate, nothing detected.
    const std::size_t components = w.result().components.size();
    w.setThresholds(1.0f, 0.5f);
    QCOMPARE(w.detectionsModel()->rowCount(), 0);
    for (int g = 0; g < w.similarityModel()->rowCount(); ++g)
      for (int m = 0; m < 19; ++m) QVERIFY(!w.similarityModel()->index(g, m).data(Qt::UserRole).toBool());
    QCOMPARE(w.result().components.size(), components);
    w.setThresholds(0.7f, 0.5f);
    QCOMPARE(w.detectionsModel()->rowCount(), dets.size());
    QCOMPARE(comparable(QJsonDocument::fromJson(w.reportJson().toUtf8()).object()), comparable(cli[1].toObject()));

    // Verification (the checkbox): the matching runs again, each detection posed with a unit front
    // and its box facing it; off again, the report is the CLI's once more.
    auto* verify = w.findChild<QCheckBox*>(QStringLiteral("verify"));
    QVERIFY(verify);
    QVERIFY(!w.verifying());
    verify->click();
    QVERIFY(w.verifying());
    QCOMPARE(w.result().components.size(), components);
    QVERIFY(w.detectionsModel()->rowCount() > 0);
    QVERIFY(!w.library().shapes.empty() && !w.library().shapes.front().empty());  // read when it was turned on
    for (int k = 0; k < w.detectionsModel()->rowCount(); ++k)
      QVERIFY(w.detectionsModel()
                  ->index(k, DetectionsModel::Score)
                  .data(Qt::ToolTipRole)
                  .toString()
                  .startsWith(QStringLiteral("decision ")));
    // Table 6.2 under verification: a subgraph whose rules cost less than a veto is costed, not
    // ruled out, and its note says so; one at a veto's cost is ruled out.
    int costed = 0;
    const DetectionParams verified_params = [] {
      DetectionParams p;
      p.verify = true;
      return p;
    }();
    for (std::size_t g = 0; g < w.result().comparisons.size(); ++g)
      for (std::size_t m = 0; m < w.result().comparisons[g].size(); ++m) {
        w.comparisonModel()->select(int(g), int(m));
        const ModelComparison& mc = w.result().comparisons[g][m];
        for (int row = 0, si = -1; row < w.comparisonModel()->rowCount(); ++row) {
          if (w.comparisonModel()->index(row, ComparisonModel::Subgraph).data().toString().isEmpty()) continue;
          const SubgraphScore& sc = mc.subgraphs[std::size_t(++si)];
          if (sc.rejection.empty()) continue;
          const QString note = w.comparisonModel()->index(row, ComparisonModel::Note).data().toString();
          const bool soft = verified_params.ruleCost(sc.rules) < 1.0f;
          costed += soft;
          QVERIFY2(note.startsWith(soft ? QStringLiteral("costs ") : QStringLiteral("ruled out: ")), qPrintable(note));
        }
      }
    QVERIFY(costed > 0);
    for (const Detection& d : w.result().detections) {
      QVERIFY(d.verification.done);
      QVERIFY(std::abs(d.verification.front.norm() - 1.0f) < 1e-4f);
      QVERIFY(std::abs(std::sin(d.box.yaw) - d.verification.front.x()) < 1e-4f);
      QVERIFY(d.decision <= d.score + 1e-6f);
    }
    verify->click();
    QVERIFY(!w.verifying());
    QCOMPARE(comparable(QJsonDocument::fromJson(w.reportJson().toUtf8()).object()), comparable(cli[1].toObject()));

    // Export: written once, never replaced without being asked.
    const QString out = dir_.filePath(QStringLiteral("report.json"));
    QCOMPARE(w.exportReport(out, false), QString());
    QCOMPARE(comparable(readJson(out)), comparable(cli[1].toObject()));
    QVERIFY(!w.exportReport(out, false).isEmpty());
    w.previous();
    QVERIFY(waitScene(w));
    QCOMPARE(w.sceneIndex(), 0);
  }

  void badInputIsOneLineAndChangesNothing() {
    InspectorWindow w;
    w.setInteractive(false);
    QVERIFY(w.setModels(dir_.filePath(QStringLiteral("no-such-folder"))).contains(QStringLiteral("no-such-folder")));
    QSignalSpy failed(&w, &InspectorWindow::failed);
    w.openScene(scenes_ + QStringLiteral("/scene_000.pcd"));  // no library yet
    QCOMPARE(failed.size(), 1);
    QCOMPARE(w.setModels(QStringLiteral(FG_MODELS_DIR)), QString());
    w.openScene(scenes_ + QStringLiteral("/scene_001.pcd"));
    QVERIFY(waitScene(w));
    const std::size_t n = w.result().detections.size();
    QFile bad(dir_.filePath(QStringLiteral("broken.pcd")));
    QVERIFY(bad.open(QIODevice::WriteOnly));
    bad.write(
        "# .PCD v0.7\nVERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 10\nHEIGHT 1\nPOINTS "
        "10\nDATA binary\nxx");
    bad.close();
    w.openScene(bad.fileName());
    QVERIFY(!waitScene(w));
    QVERIFY(failed.last().first().toString().contains(QStringLiteral("broken.pcd")));
    QVERIFY(w.scenePath().endsWith(QStringLiteral("scene_001.pcd")));
    QCOMPARE(w.result().detections.size(), n);
  }

  void aSceneAskedForWhileOneLoadsSupersedesIt() {
    // Next pressed twice quickly: the second scene is the one shown; the first one's load is
    // cancelled and its result dropped (sceneDone once, for the second).
    InspectorWindow w;
    w.setInteractive(false);
    QCOMPARE(w.setModels(QStringLiteral(FG_MODELS_DIR)), QString());
    QSignalSpy done(&w, &InspectorWindow::sceneDone), failed(&w, &InspectorWindow::failed);
    w.openScene(scenes_ + QStringLiteral("/scene_000.pcd"));
    QVERIFY(w.busy());
    w.openScene(scenes_ + QStringLiteral("/scene_001.pcd"));
    w.waitForJobs();
    QCOMPARE(failed.size(), 0);
    QCOMPARE(done.size(), 1);
    QVERIFY(done.first().first().toString().endsWith(QStringLiteral("scene_001.pcd")));
    QVERIFY(w.scenePath().endsWith(QStringLiteral("scene_001.pcd")));
    QVERIFY(!w.busy());
    QVERIFY(!w.statusBar()->currentMessage().contains(QStringLiteral("cancelled")));
  }

  void aJsonOfAnotherFormatBesideTheSceneOpensItWithoutGroundTruth() {
    QTemporaryDir d;
    const QString scene = d.filePath(QStringLiteral("scene_000.pcd"));
    QVERIFY(QFile::copy(scenes_ + QStringLiteral("/scene_000.pcd"), scene));
    QFile other(d.filePath(QStringLiteral("scene_000.json")));
    QVERIFY(other.open(QIODevice::WriteOnly));
    other.write("{\"labels\": [\"chair\"], \"annotator\": \"someone\"}");
    other.close();
    InspectorWindow w;
    w.setInteractive(false);
    QCOMPARE(w.setModels(QStringLiteral(FG_MODELS_DIR)), QString());
    QSignalSpy failed(&w, &InspectorWindow::failed);
    w.openScene(scene);
    QVERIFY(waitScene(w));
    QCOMPARE(failed.size(), 0);
    QVERIFY(!w.hasTruth());
    QVERIFY(w.truthNote().contains(QStringLiteral("scene_000.json")));
    QVERIFY(w.statusBar()->currentMessage().contains(QStringLiteral("without ground truth")));
    QVERIFY(!w.result().components.empty());  // detected as any scene
    // The simulator's own ground truth beside it is read as before.
    w.openScene(scenes_ + QStringLiteral("/scene_001.pcd"));
    QVERIFY(waitScene(w));
    QVERIFY(w.hasTruth());
    QVERIFY(w.truthNote().isEmpty());
  }

  void selectingADetectionHighlightsAndFramesIt() {
    InspectorWindow w;
    w.setInteractive(false);
    w.resize(1400, 900);
    w.show();
    QVERIFY(QTest::qWaitForWindowExposed(&w));
    QCOMPARE(w.setModels(QStringLiteral(FG_MODELS_DIR)), QString());
    w.openScene(scenes_ + QStringLiteral("/scene_000.pcd"));
    QVERIFY(waitScene(w));
    QVERIFY(!w.result().detections.empty());
    QCOMPARE(w.selectedDetection(), -1);  // a new scene is drawn whole
    const int k = int(w.result().detections.size()) - 1;
    const Eigen::Vector3f c = w.result().detections[std::size_t(k)].box.center;
    QVERIFY((w.view()->focalPoint() - c).norm() > 0.05f || k == 0);
    const QImage before = w.view()->renderImage();
    w.showDetection(k);
    QCOMPARE(w.selectedDetection(), k);
    QVERIFY((w.view()->focalPoint() - c).norm() < 1e-3f);  // the camera looks at it
    const QImage after = w.view()->renderImage();
    QVERIFY(imageDifference(before, after).first > 1.0);  // highlighted, the rest dimmed, framed
    // Each detection's comparison: the similarity labels sit on plates over their lines, apart.
    int plates = 0;
    for (int d = 0; d < int(w.result().detections.size()); ++d) {
      w.showDetection(d);
      QList<QRectF> rects;
      for (QGraphicsItem* it : w.comparisonGraph()->scene()->items())
        if (it->data(0).toString() == QStringLiteral("similarity")) rects << it->sceneBoundingRect();
      plates += rects.size();
      for (int i = 0; i < rects.size(); ++i)
        for (int j = i + 1; j < rects.size(); ++j)
          QVERIFY2(!rects[i].intersects(rects[j]),
                   qPrintable(QStringLiteral("detection %1: labels %2 and %3 overlap").arg(d).arg(i).arg(j)));
    }
    QVERIFY(plates > 0);
  }

  void headlessInspectWritesTheScreenshotAndTheReport() {
    const QString png = dir_.filePath(QStringLiteral("inspect.png")),
                  json = dir_.filePath(QStringLiteral("inspect.json"));
    const QStringList args = {QStringLiteral("--inspect"),    scenes_ + QStringLiteral("/scene_001.pcd"),
                              QStringLiteral("--models"),     QStringLiteral(FG_MODELS_DIR),
                              QStringLiteral("--screenshot"), png,
                              QStringLiteral("--report"),     json,
                              QStringLiteral("--size"),       QStringLiteral("1500x950")};
    QCOMPARE(run(QStringLiteral(FG_GUI_EXE), args), 0);
    const QImage img(png);
    QVERIFY(!img.isNull());
    QCOMPARE(img.size(), QSize(1500, 950));
    QVERIFY(nonBackgroundFraction(img) > 0.2);
    const QJsonArray cli = readJson(cli_json_).value(QStringLiteral("scenes")).toArray();
    QCOMPARE(comparable(readJson(json)), comparable(cli[1].toObject()));
    // Again: refuses to replace; a missing library is one line, exit 2, nothing written.
    QString err;
    QCOMPARE(run(QStringLiteral(FG_GUI_EXE), args, &err), 2);
    QVERIFY(err.contains(QStringLiteral("already exists")));
    const QString none = dir_.filePath(QStringLiteral("none.png"));
    QCOMPARE(run(QStringLiteral(FG_GUI_EXE),
                 {QStringLiteral("--inspect"), scenes_, QStringLiteral("--models"),
                  dir_.filePath(QStringLiteral("nothing")), QStringLiteral("--screenshot"), none},
                 &err),
             2);
    QCOMPARE(err.count(QLatin1Char('\n')), 0);
    QVERIFY(err.contains(QStringLiteral("nothing")));
    QVERIFY(!QFile::exists(none));
  }

  void rendersTheSceneLikeTheBaseline() {
    InspectorWindow w;
    w.setInteractive(false);
    w.resize(1500, 950);
    w.show();
    QVERIFY(QTest::qWaitForWindowExposed(&w));
    w.view()->setPointBudget(std::size_t(1) << 24);  // every point: independent of frame times
    QCOMPARE(w.setModels(QStringLiteral(FG_MODELS_DIR)), QString());
    w.openScene(scenes_ + QStringLiteral("/scene_001.pcd"));
    QVERIFY(waitScene(w));
    QTest::qWait(100);
    QString why;
    QVERIFY2(matchesBaseline(w.view()->renderImage(), QStringLiteral("inspector_3d"), &why), qPrintable(why));
  }
};

int main(int argc, char** argv) {
  QSurfaceFormat::setDefaultFormat(QVTKOpenGLNativeWidget::defaultFormat());
  QApplication app(argc, argv);
  QApplication::setOrganizationName(QStringLiteral("FurniGraphTest"));
  InspectorTest t;
  return QTest::qExec(&t, argc, argv);
}

#include "test_inspector.moc"
