// GUI smoke tests (Qt Test, under Xvfb): open a cloud, render, the image is not blank; a bad file
// leaves the window as it was; the --screenshot path of the executable works and fails cleanly.
#include <QVTKOpenGLNativeWidget.h>
#include <QProcess>
#include <QSignalSpy>
#include <QSurfaceFormat>
#include <QTemporaryDir>
#include <QtTest>

#include <QElapsedTimer>
#include <QJsonArray>
#include <QJsonDocument>
#include <QJsonObject>

#include "cloud_view.h"
#include "furnigraph/io.h"
#include "inspector.h"
#include "main_window.h"
#include "screenshot.h"

using fg::ui::MainWindow;

class MainWindowTest : public QObject {
  Q_OBJECT
 private:
  static QString data(const char* rel) { return QStringLiteral(FG_TEST_DATA_DIR "/") + QLatin1String(rel); }
  static bool openAndWait(MainWindow& w, const QString& path) {
    QSignalSpy ok(&w, &MainWindow::cloudLoaded);
    QSignalSpy bad(&w, &MainWindow::loadFailed);
    w.openCloud(path);
    for (int i = 0; i < 3000 && ok.isEmpty() && bad.isEmpty(); ++i) QTest::qWait(50);
    return !ok.isEmpty();
  }

 private slots:
  void opensACloudAndRendersIt() {
    MainWindow w;
    w.setInteractive(false);
    w.resize(900, 600);
    w.show();
    QVERIFY(QTest::qWaitForWindowExposed(&w));
    const double empty = fg::ui::nonBackgroundFraction(w.view()->renderImage());
    QVERIFY2(empty < 0.001, qPrintable(QString::number(empty)));  // nothing but the background
    const QString demo = QStringLiteral(FG_DEMO_CLOUD);
    QVERIFY(openAndWait(w, demo));
    const fg::Cloud expected = fg::loadCloud(demo.toStdString());
    QCOMPARE(w.view()->finitePoints(), fg::computeStats(expected).finite);
    QVERIFY(w.statusText().contains(QStringLiteral("view_00.pcd")));
    QVERIFY(w.statusText().contains(QStringLiteral("307200 points")));
    // A robot's view: shown in the world frame, where it is level.
    QVERIFY2(w.statusText().contains(QStringLiteral("VIEWPOINT applied")), qPrintable(w.statusText()));
    QVERIFY(w.cloud().viewpoint.isIdentity());
    // Its VIEWPOINT has a deliberate error of up to 1.5 deg: the floor is near +z, not exactly level.
    const fg::LevelCheck lc = fg::checkLevel(w.cloud(), [] {
      fg::LevelParams p;
      p.level_tolerance = 0.10f;
      p.level_tolerance_deg = 3.0f;
      return p;
    }());
    QVERIFY(lc.level);
    const QImage height = w.view()->renderImage();
    const double lit = fg::ui::nonBackgroundFraction(height);
    QVERIFY2(lit > 0.10, qPrintable(QStringLiteral("only %1 of the view shows the cloud").arg(lit)));
    w.view()->setColorMode(fg::ui::ColorMode::Rgb);
    const QImage rgb = w.view()->renderImage();
    QVERIFY(rgb != height);
    w.view()->setCameraPreset(fg::ui::CloudView::Preset::Top);
    const QImage top = w.view()->renderImage();
    top.save(QStringLiteral("top_view.actual.png"));
    QVERIFY2(fg::ui::nonBackgroundFraction(top) > 0.10,
             qPrintable(QString::number(fg::ui::nonBackgroundFraction(top))));
  }

  void aFileOpenedWhileAnotherLoadsSupersedesIt() {
    MainWindow w;
    w.setInteractive(false);
    w.show();
    QSignalSpy ok(&w, &MainWindow::cloudLoaded), bad(&w, &MainWindow::loadFailed);
    w.openCloud(QStringLiteral(FG_DEMO_CLOUD));
    QVERIFY(w.busy());
    const QString second = data("real/office1.pcd");
    w.openCloud(second);
    for (int i = 0; i < 3000 && (w.busy() || ok.isEmpty()) && bad.isEmpty(); ++i) QTest::qWait(20);
    QTest::qWait(50);
    QCOMPARE(bad.size(), 0);
    QCOMPARE(ok.size(), 1);  // the first load's result was dropped
    QCOMPARE(ok.first().first().toString(), second);
    QCOMPARE(w.currentFile(), second);
    QVERIFY(QApplication::overrideCursor() == nullptr);  // the busy cursor went with the last load
  }

  void labelsAreLaidOutWithoutOverlapsInsideTheView() {
    using fg::ui::LabelBox;
    // Two labels at one anchor: the upper one goes up a line; apart, neither moves.
    auto o = fg::ui::layoutLabelBoxes({{300, 200, 200}, {310, 205, 180}}, 900, 600, 22);
    QCOMPARE(o[0], QPoint(0, 0));
    QVERIFY(o[1].y() + 5 >= 22 && o[1].x() == 0);
    o = fg::ui::layoutLabelBoxes({{100, 200, 150}, {700, 200, 150}}, 900, 600, 22);
    QCOMPARE(o[0], QPoint(0, 0));
    QCOMPARE(o[1], QPoint(0, 0));
    // A label whose text would run past the left or right edge comes inside; one whose anchor is
    // out of the view stays out.
    o = fg::ui::layoutLabelBoxes({{20, 100, 200}, {890, 300, 200}, {-50, 100, 200}}, 900, 600, 22);
    QCOMPARE(o[0].x(), 82);   // its left end at 2 px
    QCOMPARE(o[1].x(), -92);  // its right end 2 px inside
    QCOMPARE(o[2].x(), 0);
    // Three at one place stack three lines.
    o = fg::ui::layoutLabelBoxes({{400, 300, 100}, {400, 300, 100}, {400, 300, 100}}, 900, 600, 22);
    QCOMPARE(o[0].y() + o[1].y() + o[2].y(), 0 + 22 + 44);
    // In the view: the labels of a scene get their offsets when a frame is drawn.
    MainWindow w;
    w.setInteractive(false);
    w.resize(900, 600);
    w.show();
    QVERIFY(QTest::qWaitForWindowExposed(&w));
    QVERIFY(openAndWait(w, QStringLiteral(FG_DEMO_CLOUD)));
    const fg::CloudStats st = fg::computeStats(w.cloud());
    const Eigen::Vector3f at = 0.5f * (st.min + st.max);
    w.view()->setLabels({{at, QStringLiteral("chair · chair_chair2 · 0.58"), Qt::white},
                         {at + Eigen::Vector3f(0.05f, 0, 0), QStringLiteral("couch · couch_sofa · 0.69"), Qt::white}});
    w.view()->renderImage();
    QVERIFY(std::abs(w.view()->labelOffset(1).y() - w.view()->labelOffset(0).y()) >= 20);
  }

  void opensSeveralViewsInTheWorldFrame() {
    MainWindow w;
    w.setInteractive(false);
    w.show();
    QStringList views;
    std::size_t finite = 0;
    for (int k = 0; k < 8; ++k) {
      views << QStringLiteral(FG_DEMO_DIR "/view_0%1.pcd").arg(k);
      finite += fg::computeStats(fg::loadCloud(views.last().toStdString())).finite;
    }
    QSignalSpy ok(&w, &MainWindow::cloudLoaded);
    w.openViews(views);
    QVERIFY(ok.wait(300000));  // returns at the signal; the sanitizer build needs minutes for eight views
    QCOMPARE(w.view()->finitePoints(), finite);
    // Drawn: every point, or every k-th within the point budget (level of detail).
    QVERIFY(w.view()->shownPoints() <= finite &&
            w.view()->shownPoints() + 1 >= std::min(finite, w.view()->pointBudget()) / 2);
    QVERIFY(w.statusText().contains(QStringLiteral("8 views")));
    QVERIFY(fg::checkLevel(w.cloud()).level);
  }

  void aBadFileKeepsTheCurrentCloud() {
    MainWindow w;
    w.setInteractive(false);
    w.show();
    QVERIFY(openAndWait(w, data("real/office1.pcd")));
    const std::size_t shown = w.view()->finitePoints();
    QTemporaryDir dir;
    const QString bad = dir.filePath(QStringLiteral("truncated.pcd"));
    QFile f(bad);
    QVERIFY(f.open(QIODevice::WriteOnly));
    f.write("# .PCD v0.7\nVERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 100\nHEIGHT 1\nDATA binary\n");
    f.close();
    QSignalSpy failed(&w, &MainWindow::loadFailed);
    QVERIFY(!openAndWait(w, bad));
    QCOMPARE(failed.size(), 1);
    QVERIFY(failed.first().first().toString().contains(QStringLiteral("truncated.pcd")));
    QVERIFY(w.currentFile().endsWith(QStringLiteral("office1.pcd")));
    QCOMPARE(w.view()->finitePoints(), shown);
  }

  /// tests/data/bad (MANIFEST.json) through every open path of the GUI: the workbench's Open view(s)
  /// and Open model, the inspector's Open scene and model library. Each refusal names the file and
  /// the problem, and the window keeps what it showed.
  void theBadCorpusThroughEveryOpenPath() {
    QFile mf(data("bad/MANIFEST.json"));
    QVERIFY(mf.open(QIODevice::ReadOnly));
    const QJsonArray cases = QJsonDocument::fromJson(mf.readAll()).array();
    QVERIFY(cases.size() >= 70);
    MainWindow w;
    w.setInteractive(false);
    w.show();
    const QString good = QStringLiteral(FG_DEMO_CLOUD);
    QVERIFY(openAndWait(w, good));
    const std::size_t shown = w.view()->finitePoints();
    fg::ui::InspectorWindow insp;
    insp.setInteractive(false);
    QCOMPARE(insp.setModels(QStringLiteral(FG_MODELS_DIR)), QString());
    const int models = int(insp.library().models.size());
    QTemporaryDir dir;
    int clouds = 0, files = 0;
    for (const QJsonValue& v : cases) {
      const QJsonObject c = v.toObject();
      const QString file = data("bad/") + c[QStringLiteral("file")].toString();
      const QString name = QFileInfo(file).fileName(), expect = c[QStringLiteral("expect")].toString();
      auto check = [&](const QString& message, const char* path) {
        QVERIFY2(message.contains(name) && message.contains(expect),
                 qPrintable(QStringLiteral("%1 via %2: '%3'").arg(name, QLatin1String(path), message)));
        QVERIFY2(!message.contains(QLatin1Char('\n')), qPrintable(message));
      };
      if (c[QStringLiteral("kind")].toString() == QLatin1String("cloud")) {
        ++clouds;
        const bool opens = c[QStringLiteral("accepted_by")].toArray().contains(QStringLiteral("workbench-open"));
        for (const QStringList& paths : {QStringList{file}, QStringList{good, file}}) {
          if (opens) break;  // a cloud to look at; Register refuses it later
          QSignalSpy failed(&w, &MainWindow::loadFailed);
          QSignalSpy ok(&w, &MainWindow::cloudLoaded);
          w.openViews(paths);
          for (int i = 0; i < 3000 && ok.isEmpty() && failed.isEmpty(); ++i) QTest::qWait(10);
          QVERIFY2(ok.isEmpty(), qPrintable(name));
          QCOMPARE(failed.size(), 1);
          check(failed.first().first().toString(), "Open views");
          QCOMPARE(w.currentFile(), good);
          QCOMPARE(w.view()->finitePoints(), shown);
        }
        QSignalSpy failed(&insp, &fg::ui::InspectorWindow::failed);
        insp.openScene(file);
        QElapsedTimer t;
        t.start();
        while ((insp.busy() || failed.isEmpty()) && t.elapsed() < 60000) QTest::qWait(10);
        QCOMPARE(failed.size(), 1);
        check(failed.first().first().toString(), "Inspector scene");
      } else {
        ++files;
        const QString m = w.openModelFrom(file);
        check(m, "Open model");
        QCOMPARE(w.currentFile(), good);
        // A library of only this file is refused; the inspector keeps the library it had.
        const QString lib = dir.filePath(name + QStringLiteral(".lib"));
        QVERIFY(QDir().mkpath(lib));
        QVERIFY(QFile::copy(file, lib + QLatin1Char('/') + name));
        check(insp.setModels(lib), "Inspector models");
        QCOMPARE(int(insp.library().models.size()), models);
      }
    }
    QVERIFY(clouds >= 40);
    QVERIFY(files >= 30);
  }

  void levelsAnUnlevelledCloud() {
    MainWindow w;
    w.setInteractive(false);
    w.show();
    QVERIFY(openAndWait(w, data("real/region_growing_rgb_tutorial.pcd")));
    QVERIFY(w.statusText().contains(QStringLiteral("not level")));
    QSignalSpy ok(&w, &MainWindow::cloudLoaded);
    w.levelCurrent();
    QVERIFY(ok.wait(30000));
    QVERIFY2(!w.statusText().contains(QStringLiteral("not level")), qPrintable(w.statusText()));
    QVERIFY(fg::checkLevel(w.cloud()).level);
  }

  void screenshotCommandWritesANonBlankPng() {
    QTemporaryDir dir;
    const QString out = dir.filePath(QStringLiteral("shot.png"));
    QProcess p;
    p.start(QStringLiteral(FG_GUI_EXE), {QStringLiteral(FG_DEMO_CLOUD), QStringLiteral("--screenshot"), out,
                                         QStringLiteral("--size"), QStringLiteral("800x500")});
    QVERIFY(p.waitForFinished(60000));
    QCOMPARE(p.exitCode(), 0);
    QImage img(out);
    QVERIFY(!img.isNull());
    QVERIFY(fg::ui::nonBackgroundFraction(img) > 0.05);
    // The same again refuses to overwrite; a missing file is one line and exit 2.
    p.start(QStringLiteral(FG_GUI_EXE), {QStringLiteral(FG_DEMO_CLOUD), QStringLiteral("--screenshot"), out});
    QVERIFY(p.waitForFinished(60000));
    QCOMPARE(p.exitCode(), 2);
    p.start(QStringLiteral(FG_GUI_EXE), {dir.filePath(QStringLiteral("missing.pcd")), QStringLiteral("--screenshot"),
                                         dir.filePath(QStringLiteral("x.png"))});
    QVERIFY(p.waitForFinished(60000));
    QCOMPARE(p.exitCode(), 2);
    const QString err = QString::fromUtf8(p.readAllStandardError()).trimmed();
    QCOMPARE(err.count(QLatin1Char('\n')), 0);
    QVERIFY(err.contains(QStringLiteral("missing.pcd")));
    QVERIFY(!QFile::exists(dir.filePath(QStringLiteral("x.png"))));
  }
};

int main(int argc, char** argv) {
  QSurfaceFormat::setDefaultFormat(QVTKOpenGLNativeWidget::defaultFormat());
  QApplication app(argc, argv);
  QApplication::setOrganizationName(QStringLiteral("FurniGraphTest"));
  MainWindowTest t;
  return QTest::qExec(&t, argc, argv);
}

#include "test_main_window.moc"
