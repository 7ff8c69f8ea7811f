// furnigraph: the desktop workbench.
//   furnigraph [CLOUD] [--screenshot OUT.png [--size WxH]]
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <string>

#include <sys/stat.h>
#include <unistd.h>

#include <QVTKOpenGLNativeWidget.h>
#include <QApplication>
#include <QCommandLineParser>
#include <QDateTime>
#include <QEventLoop>
#include <QFile>
#include <QFileInfo>
#include <QMap>
#include <QMessageBox>
#include <QSurfaceFormat>
#include <QTimer>

#include "cloud_view.h"
#include "furnigraph/components.h"
#include "furnigraph/error.h"
#include "furnigraph/version.h"
#include "inspector.h"
#include "main_window.h"
#include "screenshot.h"

namespace {

/// The command line's options, declared once (their help is what --help prints).
struct Options {
  QCommandLineOption shot{QStringLiteral("screenshot"), QStringLiteral("render, save a PNG and exit"),
                          QStringLiteral("OUT.png")};
  QCommandLineOption size{QStringLiteral("size"), QStringLiteral("window size for --screenshot"), QStringLiteral("WxH"),
                          QStringLiteral("1280x800")};
  QCommandLineOption force{QStringLiteral("force"), QStringLiteral("replace an existing --screenshot file")};
  QCommandLineOption view_only{QStringLiteral("view-only"), QStringLiteral("--screenshot of the 3D view only")};
  QCommandLineOption camera{QStringLiteral("camera"), QStringLiteral("camera: perspective, top, front, side, sensor"),
                            QStringLiteral("NAME")};
  QCommandLineOption color{QStringLiteral("color"), QStringLiteral("colour by: height, rgb"), QStringLiteral("BY")};
  QCommandLineOption run_all{QStringLiteral("run-all"),
                             QStringLiteral("run the authoring pipeline on the opened views (as Run all does)")};
  QCommandLineOption model{QStringLiteral("model"), QStringLiteral("open a model file (NAME.fgm.json) for editing"),
                           QStringLiteral("FILE")};
  QCommandLineOption project{QStringLiteral("project"), QStringLiteral("open a project file (NAME.fgproj.json)"),
                             QStringLiteral("FILE")};
  QCommandLineOption recover{QStringLiteral("recover"),
                             QStringLiteral("restore the session autosaved before an abnormal end, without asking")};
  QCommandLineOption inspect{QStringLiteral("inspect"),
                             QStringLiteral("open the detection inspector on a scene or a folder of scenes"),
                             QStringLiteral("SCENE|DIR")};
  QCommandLineOption models{QStringLiteral("models"),
                            QStringLiteral("the inspector's model library (folder of *.fgm.json)"),
                            QStringLiteral("DIR")};
  QCommandLineOption report{QStringLiteral("report"),
                            QStringLiteral("with --inspect and --screenshot: also write the JSON report"),
                            QStringLiteral("OUT.json")};
  QCommandLineOption verify{QStringLiteral("verify"),
                            QStringLiteral("with --inspect: verify each detection against the sensor (pose, front)")};
  void addTo(QCommandLineParser& p) const {
    p.addOptions({shot, size, force, view_only, camera, color, run_all, model, project, recover, inspect, models,
                  report, verify});
  }
};

int fail(const QString& m) {
  std::fprintf(stderr, "furnigraph: %s\n", qUtf8Printable(m));
  return 2;
}

/// furnigraph --inspect SCENE|DIR --models DIR [--verify] [--screenshot OUT.png [--report OUT.json]]
int runInspector(const QCommandLineParser& parser, const Options& o) {
  const QCommandLineOption &inspect = o.inspect, &models = o.models, &shot = o.shot, &size = o.size, &force = o.force,
                           &report = o.report, &verify = o.verify;
  if (!parser.isSet(models)) return fail(QStringLiteral("--inspect needs --models DIR (a folder of *.fgm.json)"));
  const bool headless = parser.isSet(shot);
  // Refuse before any work: outputs are never replaced without --force.
  if (headless && !parser.isSet(force) && QFileInfo::exists(parser.value(shot)))
    return fail(QStringLiteral("%1: already exists (use --force to replace it)").arg(parser.value(shot)));
  if (parser.isSet(report) && !parser.isSet(force) && QFileInfo::exists(parser.value(report)))
    return fail(QStringLiteral("%1: already exists (use --force to replace it)").arg(parser.value(report)));
  fg::ui::InspectorWindow w;
  w.setInteractive(!headless);
  if (headless) {
    const QStringList wh = parser.value(size).split(QLatin1Char('x'));
    if (wh.size() == 2) w.resize(wh[0].toInt(), wh[1].toInt());
  }
  w.show();
  if (parser.isSet(verify)) w.setVerify(true);
  QString error = w.setModels(parser.value(models));
  if (!error.isEmpty()) {
    if (headless) return fail(error);
  } else {
    const QString target = parser.value(inspect);
    if (headless) {
      QEventLoop loop;
      QObject::connect(&w, &fg::ui::InspectorWindow::sceneDone, &loop, [&] { loop.quit(); });
      QObject::connect(&w, &fg::ui::InspectorWindow::failed, &loop, [&](const QString& m) {
        error = m;
        loop.quit();
      });
      if (QFileInfo(target).isDir())
        error = w.openFolder(target);
      else if (!QFileInfo::exists(target))
        error = QStringLiteral("%1: no such file").arg(target);
      else
        w.openScene(target);
      if (error.isEmpty() && w.busy()) loop.exec();
      if (!error.isEmpty()) return fail(error);
      QApplication::processEvents();
      w.view()->renderImage();
      try {
        if (parser.isSet(report)) {
          const QString e = w.exportReport(parser.value(report), parser.isSet(force));
          if (!e.isEmpty()) return fail(e);
        }
        fg::ui::saveImage(w.grab().toImage(), parser.value(shot), parser.isSet(force));
      } catch (const std::exception& e) {
        return fail(QString::fromStdString(e.what()));
      }
      return 0;
    }
    if (QFileInfo(target).isDir())
      w.openFolder(target);
    else
      w.openScene(target);
  }
  return QApplication::exec();
}

/// The workbench, interactive: the last run's layout, a recovery offered, the files opened.
int runWorkbench(fg::ui::MainWindow& window, const QCommandLineParser& parser, const Options& o) {
  const QCommandLineOption &project = o.project, &model = o.model, &recover = o.recover, &run_all = o.run_all;
  const QStringList files = parser.positionalArguments();
  window.restoreLayout();  // the last run's window and docks (the first run: most of the screen)
  window.show();
  // A recovery file left behind: the last session did not end normally (crash, kill).
  const QString recovery = fg::ui::MainWindow::recoveryPath();
  if (QFileInfo::exists(recovery) && files.isEmpty() && !parser.isSet(project) && !parser.isSet(model)) {
    const QString when = QFileInfo(recovery).lastModified().toString(Qt::ISODate);
    if (parser.isSet(recover) ||
        QMessageBox::question(
            &window, QStringLiteral("FurniGraph"),
            QStringLiteral("FurniGraph did not close normally. Restore the session autosaved at %1?").arg(when),
            QMessageBox::Yes | QMessageBox::No, QMessageBox::Yes) == QMessageBox::Yes) {
      // Restore from a copy: the running session autosaves to the same file.
      const QString copy = recovery + QStringLiteral(".restoring.fgproj.json");
      QFile::remove(copy);
      QFile::copy(recovery, copy);
      window.openProjectFrom(copy);
    } else {
      QFile::remove(recovery);
    }
  }
  if (parser.isSet(project)) window.openProjectFrom(parser.value(project));
  if (parser.isSet(model)) window.openModelFrom(parser.value(model));
  if (!files.isEmpty()) {
    window.openViews(files);
    if (parser.isSet(run_all)) {
      auto once = std::make_shared<QMetaObject::Connection>();
      *once = QObject::connect(&window, &fg::ui::MainWindow::cloudLoaded, &window, [&window, once] {
        QObject::disconnect(*once);
        window.session()->run(fg::ui::Stage::Graphed);
      });
    }
  }
  return QApplication::exec();
}

/// --screenshot's inputs: the files, the project, the model, and --run-all's run, each waited for.
/// Returns "" or the first error.
QString loadForScreenshot(fg::ui::MainWindow& window, const QCommandLineParser& parser, const Options& o) {
  const QCommandLineOption &project = o.project, &model = o.model, &run_all = o.run_all;
  const QStringList files = parser.positionalArguments();
  QString error;
  if (!files.isEmpty()) {
    QEventLoop loop;
    QObject::connect(&window, &fg::ui::MainWindow::cloudLoaded, &loop, [&] { loop.quit(); });
    QObject::connect(&window, &fg::ui::MainWindow::loadFailed, &loop, [&](const QString& m) {
      error = m;
      loop.quit();
    });
    window.openViews(files);
    loop.exec();
  }
  if (error.isEmpty() && parser.isSet(project)) {
    QEventLoop loop;
    QObject::connect(&window, &fg::ui::MainWindow::projectRestored, &loop, [&] { loop.quit(); });
    QObject::connect(&window, &fg::ui::MainWindow::loadFailed, &loop, [&](const QString& m) {
      error = m;
      loop.quit();
    });
    error = window.openProjectFrom(parser.value(project));
    if (error.isEmpty()) loop.exec();
  }
  if (error.isEmpty() && parser.isSet(model)) error = window.openModelFrom(parser.value(model));
  if (error.isEmpty() && parser.isSet(run_all) && !files.isEmpty()) {
    QEventLoop loop;
    fg::ui::AuthorSession* s = window.session();
    QObject::connect(s, &fg::ui::AuthorSession::finished, &loop, [&] { loop.quit(); });
    QObject::connect(s, &fg::ui::AuthorSession::failed, &loop, [&](const QString& m) {
      error = m;
      loop.quit();
    });
    s->run(fg::ui::Stage::Graphed);
    loop.exec();
  }
  return error;
}

/// Headless-style run: open, render, save, exit. Errors: one line on stderr, exit 2.
int runScreenshot(fg::ui::MainWindow& window, const QCommandLineParser& parser, const Options& o) {
  const QCommandLineOption &shot = o.shot, &size = o.size, &force = o.force, &view_only = o.view_only,
                           &camera = o.camera, &color = o.color;
  window.setInteractive(false);
  const QStringList wh = parser.value(size).split(QLatin1Char('x'));
  if (wh.size() == 2) window.resize(wh[0].toInt(), wh[1].toInt());
  window.show();
  if (const QString error = loadForScreenshot(window, parser, o); !error.isEmpty()) return fail(error);
  int code = 0;
  using Preset = fg::ui::CloudView::Preset;
  const QMap<QString, Preset> presets = {{QStringLiteral("perspective"), Preset::Perspective},
                                         {QStringLiteral("top"), Preset::Top},
                                         {QStringLiteral("front"), Preset::Front},
                                         {QStringLiteral("side"), Preset::Side},
                                         {QStringLiteral("sensor"), Preset::Sensor}};
  if (parser.isSet(camera)) {
    if (!presets.contains(parser.value(camera))) {
      std::fprintf(stderr, "furnigraph: --camera: unknown camera '%s'\n", qUtf8Printable(parser.value(camera)));
      return 2;
    }
    window.view()->setCameraPreset(presets.value(parser.value(camera)));
  }
  if (parser.isSet(color)) {
    const QString by = parser.value(color);
    if (by != QStringLiteral("height") && by != QStringLiteral("rgb")) {
      std::fprintf(stderr, "furnigraph: --color: expected height or rgb, not '%s'\n", qUtf8Printable(by));
      return 2;
    }
    window.setColorMode(by == QStringLiteral("rgb") ? fg::ui::ColorMode::Rgb : fg::ui::ColorMode::Height);
  }
  QApplication::processEvents();
  window.view()->renderImage();  // the 3D view's frame is current before the window is grabbed
  try {
    const QImage image = parser.isSet(view_only) ? window.view()->renderImage() : window.grab().toImage();
    fg::ui::saveImage(image, parser.value(shot), parser.isSet(force));
  } catch (const fg::InputError& e) {
    std::fprintf(stderr, "furnigraph: %s\n", e.what());
    code = 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "furnigraph: %s\n", e.what());
    code = 3;
  }
  return code;
}

}  // namespace

int main(int argc, char** argv) {
  // Without a session (ssh, CI, xvfb-run) Qt warns about XDG_RUNTIME_DIR on stderr; give it a
  // private one so that an error stays the only line there.
  if (!std::getenv("XDG_RUNTIME_DIR")) {
    const std::string dir = "/tmp/furnigraph-runtime-" + std::to_string(::getuid());
    ::mkdir(dir.c_str(), 0700);
    ::setenv("XDG_RUNTIME_DIR", dir.c_str(), 0);
  }
  fg::setImageThreads(1);  // the extraction's images are too small for a thread pool (docs/PERFORMANCE.md)
  // Must run before the QApplication exists (VTK's OpenGL context needs it).
  QSurfaceFormat::setDefaultFormat(QVTKOpenGLNativeWidget::defaultFormat());
  QApplication app(argc, argv);
  QApplication::setApplicationName(QStringLiteral("FurniGraph"));
  QApplication::setOrganizationName(QStringLiteral("FurniGraph"));
  QApplication::setApplicationVersion(QStringLiteral(FURNIGRAPH_VERSION));

  QCommandLineParser parser;
  parser.setApplicationDescription(QStringLiteral("FurniGraph: author and inspect graph models of furniture"));
  parser.addHelpOption();
  parser.addVersionOption();
  parser.addPositionalArgument(
      QStringLiteral("clouds"),
      QStringLiteral("point clouds to open (PCD, PLY, depth PNG); several = views of one scene"));
  const Options o;
  o.addTo(parser);
  parser.process(app);

  if (parser.isSet(o.inspect)) return runInspector(parser, o);
  fg::ui::MainWindow window;
  return parser.isSet(o.shot) ? runScreenshot(window, parser, o) : runWorkbench(window, parser, o);
}
