// The workbench's project file (ui/project.h) without a window: a project written and read back is
// the same project, paths are stored relative to the project's folder (a moved folder still
// opens), and bad files are one line naming the file. The whole restore through the window is in
// test_workbench.cpp.
#include <QDir>
#include <QFile>
#include <QJsonArray>
#include <QJsonDocument>
#include <QJsonObject>
#include <QTemporaryDir>
#include <QtTest>

#include "furnigraph/error.h"
#include "project.h"

using namespace fg;
using namespace fg::ui;

namespace {

Project sample(const QDir& dir) {
  Project p;
  p.views =
      QStringList{dir.filePath(QStringLiteral("views/view_00.pcd")), dir.filePath(QStringLiteral("views/view_01.pcd"))};
  p.params.extraction.bin_size = 0.015f;
  p.stage = Stage::Graphed;
  p.name = QStringLiteral("stool");
  p.cls = QStringLiteral("chair");
  p.model_path = dir.filePath(QStringLiteral("models/stool.fgm.json"));
  p.dirty = false;
  p.has_graph = true;
  Node n;
  n.id = 0;
  n.type = ComponentType::Horizontal;
  n.main = true;
  n.features = {0.45f, 0.01f, 0.2f};
  n.uncertainty = {0.02f, 0.01f, 0.02f};
  n.box.center = Eigen::Vector3f(0, 0, 0.45f);
  n.box.size = Eigen::Vector3f(0.4f, 0.4f, 0.02f);
  p.graph.nodes = {n};
  updateSubgraphs(p.graph);
  return p;
}

void write(const QString& path, const QByteArray& text) {
  QFile f(path);
  QVERIFY(f.open(QIODevice::WriteOnly));
  f.write(text);
}

}  // namespace

class ProjectTest : public QObject {
  Q_OBJECT
 private slots:
  void aProjectReadBackIsTheProjectWritten() {
    QTemporaryDir tmp;
    const QDir dir(tmp.path());
    const Project p = sample(dir);
    const QString path = dir.filePath(QStringLiteral("session.fgproj.json"));
    writeProject(p, path, false);
    const Project q = readProject(path);
    QCOMPARE(q.views, p.views);
    QCOMPARE(q.params.extraction.bin_size, 0.015f);
    QCOMPARE(q.stage, Stage::Graphed);
    QCOMPARE(q.name, p.name);
    QCOMPARE(q.cls, p.cls);
    QCOMPARE(q.model_path, p.model_path);
    QCOMPARE(q.dirty, false);
    QVERIFY(q.has_graph);
    QCOMPARE(q.graph.nodes.size(), std::size_t(1));
    QCOMPARE(q.graph.nodes[0].features.height, 0.45f);
    QVERIFY(q.graph.nodes[0].main);
    // Nothing replaced without asking.
    QVERIFY_EXCEPTION_THROWN(writeProject(p, path, false), InputError);
    writeProject(p, path, true);
  }

  void pathsAreRelativeSoAMovedFolderStillOpens() {
    QTemporaryDir a, b;
    const Project p = sample(QDir(a.path()));
    const QString path = QDir(a.path()).filePath(QStringLiteral("s.fgproj.json"));
    writeProject(p, path, false);
    QFile f(path);
    QVERIFY(f.open(QIODevice::ReadOnly));
    const QJsonObject o = QJsonDocument::fromJson(f.readAll()).object();
    QCOMPARE(o.value(QStringLiteral("views")).toArray().first().toString(), QStringLiteral("views/view_00.pcd"));
    QCOMPARE(o.value(QStringLiteral("model_file")).toString(), QStringLiteral("models/stool.fgm.json"));
    const QString moved = QDir(b.path()).filePath(QStringLiteral("s.fgproj.json"));
    QVERIFY(QFile::copy(path, moved));
    const Project q = readProject(moved);
    QCOMPARE(q.views.first(), QDir(b.path()).filePath(QStringLiteral("views/view_00.pcd")));
    QCOMPARE(q.model_path, QDir(b.path()).filePath(QStringLiteral("models/stool.fgm.json")));
  }

  void badFilesAreOneLineNamingTheFile() {
    QTemporaryDir tmp;
    const QDir dir(tmp.path());
    const QString good = QString::fromUtf8(projectJson(sample(dir), dir.filePath(QStringLiteral("x.fgproj.json"))));
    auto replaced = [&](const QString& from, const QString& to) { return QString(good).replace(from, to).toUtf8(); };
    const QList<QPair<QByteArray, QString>> cases = {
        {"not json at all", QStringLiteral("is not a project file")},
        {"{\"format\": \"something-else\", \"version\": 1}", QStringLiteral("format")},
        {replaced(QStringLiteral("\"version\": 1"), QStringLiteral("\"version\": 2")), QStringLiteral("version")},
        {"{\"format\": \"furnigraph-project\", \"version\": 1, \"views\": []}", QStringLiteral("views")},
        {replaced(QStringLiteral("\"bin-size\""), QStringLiteral("\"no-such-parameter\"")),
         QStringLiteral("no-such-parameter")},
    };
    int k = 0;
    for (const auto& [text, problem] : cases) {
      const QString path = dir.filePath(QStringLiteral("bad%1.fgproj.json").arg(k++));
      write(path, text);
      try {
        readProject(path);
        QFAIL(qPrintable(QStringLiteral("accepted: ") + QString::fromUtf8(text.left(60))));
      } catch (const InputError& e) {
        const QString m = QString::fromStdString(e.what());
        QVERIFY2(m.contains(path) && m.contains(problem) && !m.contains(QLatin1Char('\n')), qPrintable(m));
      }
    }
    QVERIFY_EXCEPTION_THROWN(readProject(dir.filePath(QStringLiteral("missing.fgproj.json"))), InputError);
    Project empty;
    QVERIFY_EXCEPTION_THROWN(writeProject(empty, dir.filePath(QStringLiteral("e.fgproj.json")), false), InputError);
    QVERIFY(!QFile::exists(dir.filePath(QStringLiteral("e.fgproj.json"))));
  }
};

QTEST_GUILESS_MAIN(ProjectTest)
#include "test_project.moc"
