#include "project.h"

#include <algorithm>

#include <QDir>
#include <QFile>
#include <QFileInfo>
#include <QJsonArray>
#include <QJsonDocument>
#include <QJsonObject>

#include "furnigraph/error.h"
#include "furnigraph/io.h"
#include "furnigraph/model.h"

namespace fg::ui {

QByteArray projectJson(const Project& p, const QString& path) {
  const QDir dir = QFileInfo(path).absoluteDir();
  QJsonArray views;
  for (const QString& v : p.views) views.append(dir.relativeFilePath(QFileInfo(v).absoluteFilePath()));
  QJsonObject o;
  o[QStringLiteral("format")] = QStringLiteral("furnigraph-project");
  o[QStringLiteral("version")] = 1;
  o[QStringLiteral("views")] = views;
  o[QStringLiteral("parameters")] =
      QJsonDocument::fromJson(QByteArray::fromStdString(authorParamsJson(p.params))).object();
  o[QStringLiteral("stage")] = int(p.stage);
  o[QStringLiteral("name")] = p.name;
  o[QStringLiteral("class")] = p.cls;
  o[QStringLiteral("model_file")] = p.model_path.isEmpty() ? QString() : dir.relativeFilePath(p.model_path);
  o[QStringLiteral("unsaved_edits")] = p.dirty;
  if (p.has_graph) {
    FurnitureModelFile m;
    m.name = p.name.toStdString();
    m.cls = p.cls.toStdString();
    m.graph = p.graph;
    m.tool = "furnigraph project";
    m.date = isoNow();
    o[QStringLiteral("graph")] = QJsonDocument::fromJson(QByteArray::fromStdString(modelToJson(m))).object();
  }
  return QJsonDocument(o).toJson();
}

void writeProject(const Project& p, const QString& path, bool overwrite) {
  if (p.views.isEmpty()) throw InputError(path.toStdString(), "no views to save in a project (open views first)");
  if (!overwrite && QFileInfo::exists(path))
    throw InputError(path.toStdString(), "already exists (use --force to replace it)");
  const QByteArray text = projectJson(p, path);
  // Atomic: a temporary file beside it, then rename. Core's writer, not QSaveFile: Qt 5.15's
  // QSaveFile commits a file cut short when the disk fills up.
  writeFileAtomically(path.toStdString(), overwrite,
                      [&](std::ostream& os) { os.write(text.constData(), text.size()); });
}

Project readProject(const QString& path) {
  auto fail = [&](const std::string& problem) { return InputError(path.toStdString(), problem); };
  QFile f(path);
  if (!f.open(QIODevice::ReadOnly)) throw fail("cannot be read: " + f.errorString().toStdString());
  QJsonParseError err{};
  const QJsonDocument doc = QJsonDocument::fromJson(f.readAll(), &err);
  if (doc.isNull() || !doc.isObject()) throw fail("is not a project file: " + err.errorString().toStdString());
  const QJsonObject o = doc.object();
  if (o.value(QStringLiteral("format")).toString() != QStringLiteral("furnigraph-project"))
    throw fail("format: expected \"furnigraph-project\"");
  if (o.value(QStringLiteral("version")).toInt() != 1) throw fail("version: only version 1 is known");
  Project p;
  const QDir dir = QFileInfo(path).absoluteDir();
  for (const QJsonValue& v : o.value(QStringLiteral("views")).toArray())
    p.views << QDir::cleanPath(dir.absoluteFilePath(v.toString()));
  if (p.views.isEmpty()) throw fail("views: expected at least one view");
  authorParamsFromJson(QJsonDocument(o.value(QStringLiteral("parameters")).toObject()).toJson().toStdString(), p.params,
                       path.toStdString());
  if (o.contains(QStringLiteral("graph"))) {
    p.graph = parseModel(QJsonDocument(o.value(QStringLiteral("graph")).toObject()).toJson().toStdString(),
                         path.toStdString() + " graph")
                  .graph;
    p.has_graph = true;
  }
  p.stage = Stage(std::clamp(o.value(QStringLiteral("stage")).toInt(1), 1, 4));
  p.name = o.value(QStringLiteral("name")).toString(QStringLiteral("model"));
  p.cls = o.value(QStringLiteral("class")).toString(QStringLiteral("chair"));
  const QString mf = o.value(QStringLiteral("model_file")).toString();
  p.model_path = mf.isEmpty() ? QString() : dir.absoluteFilePath(mf);
  p.dirty = o.value(QStringLiteral("unsaved_edits")).toBool(true);
  return p;
}

}  // namespace fg::ui
