// The workbench's project file (NAME.fgproj.json, docs/WORKBENCH.md "Project files"): the views (paths
// relative to the project's folder), the pipeline's parameters, the stage reached, the model's
// name, class and file, and the edited graph. Opening one re-runs the pipeline to that stage and
// puts the graph back. Format "furnigraph-project", version 1.
#pragma once

#include <QByteArray>
#include <QString>
#include <QStringList>

#include "furnigraph/author.h"
#include "furnigraph/graph.h"
#include "session.h"

namespace fg::ui {

struct Project {
  QStringList views;  ///< absolute paths
  AuthorParams params;
  Stage stage = Stage::Loaded;  ///< the stage the pipeline had reached (Loaded .. Graphed)
  QString name = QStringLiteral("model"), cls = QStringLiteral("chair");
  QString model_path;  ///< absolute; "" when the graph was never saved as a model
  bool dirty = true;   ///< the graph had edits not saved in the model file
  bool has_graph = false;
  FurnitureGraph graph;
};

/// The file's text for `p` saved as `path` (its folder makes the paths relative).
QByteArray projectJson(const Project& p, const QString& path);
/// Writes `p` to `path` atomically (the old file stays if the write fails). Throws InputError
/// (one line naming the file): no views, or the file exists and !overwrite, or the write failed.
void writeProject(const Project& p, const QString& path, bool overwrite);
/// Reads a project file. Throws InputError naming the file: unreadable, not JSON, another format
/// or version, no views, bad parameters or a bad graph.
Project readProject(const QString& path);

}  // namespace fg::ui
