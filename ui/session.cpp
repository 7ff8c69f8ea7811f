#include "session.h"

#include <chrono>
#include <cmath>
#include <filesystem>

#include <QCoreApplication>
#include <QDir>
#include <QFileInfo>
#include <QTimer>

#include "furnigraph/error.h"
#include "furnigraph/graph_edit.h"
#include "furnigraph/io.h"
#include "furnigraph/text.h"

namespace fg::ui {

QString stageName(Stage s) {
  switch (s) {
    case Stage::Empty: return QObject::tr("no views");
    case Stage::Loaded: return QObject::tr("views loaded");
    case Stage::Registered: return QObject::tr("registered");
    case Stage::Extracted: return QObject::tr("components extracted");
    case Stage::Graphed: return QObject::tr("graph built");
  }
  return {};
}

QString paramGroupName(ParamGroup g) {
  switch (g) {
    case ParamGroup::Level: return QObject::tr("Levelling");
    case ParamGroup::Segment: return QObject::tr("Segmentation");
    case ParamGroup::Registration: return QObject::tr("Registration (ICP)");
    case ParamGroup::Extraction: return QObject::tr("Components");
    case ParamGroup::Graph: return QObject::tr("Graph");
    case ParamGroup::Author: return QObject::tr("Model");
  }
  return {};
}

std::vector<ParamSpec> paramSpecs(ParamGroup g) {
  switch (g) {
    case ParamGroup::Level: return LevelParams::describe();
    case ParamGroup::Segment: return SegmentParams::describe();
    case ParamGroup::Registration: return RegistrationParams::describe();
    case ParamGroup::Extraction: return ExtractionParams::describe();
    case ParamGroup::Graph: return GraphParams::describe();
    case ParamGroup::Author: return AuthorParams::describe();
  }
  return {};
}

void* paramsOf(AuthorParams& p, ParamGroup g) {
  switch (g) {
    case ParamGroup::Level: return &p.level;
    case ParamGroup::Segment: return &p.segment;
    case ParamGroup::Registration: return &p.registration;
    case ParamGroup::Extraction: return &p.extraction;
    case ParamGroup::Graph: return &p.graph;
    case ParamGroup::Author: return &p;
  }
  return nullptr;
}

Stage stageOf(ParamGroup g) {
  switch (g) {
    case ParamGroup::Level:
    case ParamGroup::Segment:
    case ParamGroup::Registration: return Stage::Registered;
    case ParamGroup::Extraction: return Stage::Extracted;
    case ParamGroup::Graph:
    case ParamGroup::Author: return Stage::Graphed;
  }
  return Stage::Registered;
}

namespace {

/// One undoable graph edit: the graphs before and after (a model graph is a few kB).
class GraphCommand : public QUndoCommand {
 public:
  GraphCommand(AuthorSession* s, FurnitureGraph before, FurnitureGraph after, const QString& text, int id)
      : s_(s), before_(std::move(before)), after_(std::move(after)), id_(id) {
    setText(text);
  }
  void undo() override { s_->setGraph(before_); }
  void redo() override { s_->setGraph(after_); }
  int id() const override { return id_; }
  bool mergeWith(const QUndoCommand* other) override {
    if (other->id() != id_ || id_ < 0) return false;
    after_ = static_cast<const GraphCommand*>(other)->after_;
    return true;
  }

 private:
  AuthorSession* s_;
  FurnitureGraph before_, after_;
  int id_;
};

std::vector<std::string> names(const QStringList& paths) {
  std::vector<std::string> out;
  for (const QString& p : paths) out.push_back(QFileInfo(p).fileName().toStdString());
  return out;
}

}  // namespace

/// What a run hands back to the GUI thread.
struct AuthorSession::RunOutput {
  AuthorResult result;
  std::vector<Cloud> levelled;
  Stage reached = Stage::Loaded;
  QString error;
  bool cancelled = false;
  double ms = 0;
};

AuthorSession::AuthorSession(QObject* parent) : QObject(parent) {
  qRegisterMetaType<fg::ui::Stage>();
  poll_ = new QTimer(this);
  poll_->setInterval(50);
  connect(poll_, &QTimer::timeout, this, [this] {
    if (const CancelFlag* f = jobs_.progress()) emit progress(f->fraction(), f->stage());
  });
  connect(&undo_, &QUndoStack::cleanChanged, this, [this](bool clean) { setDirty(!clean || model_path_.isEmpty()); });
}

AuthorSession::~AuthorSession() {
  jobs_.stop();
}

QString proposedModelName(const QStringList& paths) {
  if (paths.isEmpty()) return QStringLiteral("model");
  // Several views of one folder are named after it (chair_views/view_00.pcd ...), one view after
  // its file; characters a model name cannot hold become '_'.
  const QFileInfo first(paths.first());
  bool one_folder = paths.size() > 1;
  for (const QString& p : paths) one_folder = one_folder && QFileInfo(p).absolutePath() == first.absolutePath();
  QString name = one_folder ? first.absoluteDir().dirName() : first.completeBaseName();
  for (QChar& c : name)
    if (!(c.isLetterOrNumber() && c.unicode() < 128) && c != QLatin1Char('_') && c != QLatin1Char('-'))
      c = QLatin1Char('_');
  if (name.isEmpty() || !plainNameProblem(name.toStdString()).empty()) return QStringLiteral("model");
  return name;
}

QString proposedModelClass(const QString& name) {
  const QString n = name.toLower();
  // Most specific first: a "dining_chair" is a chair, a "coffee_table" a centre table; a
  // "bedside_table" is none of the six classes (no class proposed).
  const std::pair<const char*, const char*> words[] = {{"bedside", ""},
                                                       {"chair", "chair"},
                                                       {"stool", "chair"},
                                                       {"sofa", "couch"},
                                                       {"couch", "couch"},
                                                       {"drawer", "chest_of_drawers"},
                                                       {"chest", "chest_of_drawers"},
                                                       {"dresser", "chest_of_drawers"},
                                                       {"coffee", "center_table"},
                                                       {"center", "center_table"},
                                                       {"centre", "center_table"},
                                                       {"dining", "dining_table"},
                                                       {"bed", "bed"},
                                                       {"table", "dining_table"}};
  for (const auto& [w, cls] : words)
    if (n.contains(QLatin1String(w))) return QLatin1String(cls);
  return {};
}

void AuthorSession::setViews(const QStringList& paths, std::vector<Cloud> clouds) {
  if (busy()) return;
  paths_ = paths;
  raw_ = std::move(clouds);
  levelled_.clear();
  result_ = AuthorResult{};
  stage_ = shown_ = raw_.empty() ? Stage::Empty : Stage::Loaded;
  // New views start a new session: no graph, no undo history, no model file; the name and class
  // are proposed from the views, never inherited from the previous model.
  undo_.clear();
  graph_ = FurnitureGraph{};
  model_path_.clear();
  opened_ = FurnitureModelFile{};
  name_ = proposedModelName(paths);
  cls_ = proposedModelClass(name_);
  setDirty(false);
  emit viewsChanged();
  emit stageChanged();
  emit graphChanged();
}

void AuthorSession::setParam(ParamGroup g, const std::string& name, double value) {
  if (busy())
    throw InputError("parameters", "a run is in progress: cancel it (Esc) or wait for it before changing " + name);
  for (const ParamSpec& s : paramSpecs(g)) {
    if (s.name != name) continue;
    void* p = paramsOf(params_, g);
    if (s.get(p) == value) return;
    s.set(p, value);
    const Stage first = stageOf(g);
    if (stage_ >= first) stage_ = Stage(int(first) - 1);
    emit paramsChanged();
    emit stageChanged();
    return;
  }
  throw InputError("parameters", "no parameter '" + name + "' in " + paramGroupName(g).toStdString());
}

void AuthorSession::setParams(const AuthorParams& p) {
  if (busy())
    throw InputError("parameters",
                     "a run is in progress: cancel it (Esc) or wait for it before changing the parameters");
  params_ = p;
  if (stage_ > Stage::Loaded) stage_ = Stage::Loaded;
  emit paramsChanged();
  emit stageChanged();
}

void AuthorSession::run(Stage target) {
  if (busy() || raw_.empty() || target <= stage_) {
    if (!busy() && target <= stage_) emit finished(stage_);
    return;
  }
  // The job works on copies: the session's state is untouched until it succeeds (a cancel or an
  // error leaves everything as it was).
  const Stage from = stage_;
  const AuthorParams params = params_;
  const std::vector<std::string> view_names = names(paths_);
  // raw_, levelled_ and result_ change only on the GUI thread when no run is going (setViews and
  // openModel refuse while busy): the worker copies them itself, the GUI thread copies nothing.
  const std::vector<Cloud>* src_views = from < Stage::Registered ? &raw_ : &levelled_;
  const AuthorResult* src_result = from >= Stage::Registered ? &result_ : nullptr;
  jobs_.start<std::shared_ptr<RunOutput>>(
      [=](CancelFlag& flag) {
        std::vector<Cloud> inputs = *src_views;
        AuthorResult base = src_result ? *src_result : AuthorResult{};
        auto out = std::make_shared<RunOutput>();
        const auto t0 = std::chrono::steady_clock::now();
        out->reached = from;
        try {
          if (from < Stage::Registered) {
            base = registerViewsOf(inputs, view_names, params, nullptr, &flag);
            out->reached = Stage::Registered;
          }
          if (target >= Stage::Extracted && from < Stage::Extracted) {
            extractModelComponents(base, params, &flag);
            out->reached = Stage::Extracted;
          }
          if (target >= Stage::Graphed && from < Stage::Graphed) {
            buildModelGraph(base, inputs, params, &flag);
            out->reached = Stage::Graphed;
          }
        } catch (const CancelledError&) {
          out->cancelled = true;
        } catch (const std::exception& e) {
          out->error = QString::fromStdString(e.what());
        }
        out->result = std::move(base);
        out->levelled = std::move(inputs);
        out->ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
        return out;
      },
      [this](std::shared_ptr<RunOutput>& out) { onRunFinished(*out); });
  poll_->start();
}

void AuthorSession::cancel() {
  jobs_.cancel();
}

void AuthorSession::waitForRun() {
  jobs_.wait();
}

void AuthorSession::onRunFinished(RunOutput& run) {
  poll_->stop();
  RunOutput* out = &run;
  last_run_ms_ = out->ms;
  if (out->cancelled) {
    emit cancelled();
    return;
  }
  // Stages that completed before an error are kept (a registration that worked stays when the
  // extraction then finds no plane).
  const bool progressed = out->reached > stage_;
  if (progressed) {
    const Stage before = stage_;
    result_ = std::move(out->result);
    levelled_ = std::move(out->levelled);
    stage_ = shown_ = out->reached;
    if (stage_ >= Stage::Graphed && before < Stage::Graphed) {
      undo_.clear();
      graph_ = result_.graph;
      opened_ = FurnitureModelFile{};
      model_path_.clear();
      setDirty(true);
      emit graphChanged();
    } else if (stage_ < Stage::Graphed && before < stage_) {
      // A re-run below the graph: the old graph no longer matches what is shown.
      undo_.clear();
      graph_ = FurnitureGraph{};
      emit graphChanged();
    }
    emit stageChanged();
  }
  if (!out->error.isEmpty()) {
    emit failed(out->error);
    return;
  }
  emit finished(stage_);
}

namespace {

/// The weights of `g` (the whole graph's and each subgraph's) differ from the area weights
/// updateSubgraphs gives it: someone set them by hand (setNodeWeight).
bool hasHandSetWeights(const FurnitureGraph& g) {
  FurnitureGraph area = g;
  updateSubgraphs(area);
  auto differ = [](const std::vector<float>& a, const std::vector<float>& b) {
    if (a.size() != b.size()) return true;
    for (std::size_t i = 0; i < a.size(); ++i)
      if (std::abs(a[i] - b[i]) > 1e-5f) return true;
    return false;
  };
  if (differ(g.weights, area.weights) || g.subgraphs.size() != area.subgraphs.size()) return true;
  for (std::size_t k = 0; k < g.subgraphs.size(); ++k)
    if (differ(g.subgraphs[k].weights, area.subgraphs[k].weights)) return true;
  return false;
}

}  // namespace

QString AuthorSession::edit(const QString& text, const std::function<void(FurnitureGraph&)>& fn, int merge_id) {
  if (busy()) return tr("a run is in progress: cancel it (Esc) or wait for it before editing the graph");
  FurnitureGraph after = graph_;
  try {
    fn(after);
  } catch (const std::exception& e) {
    return QString::fromStdString(e.what());
  }
  // A structural edit recomputes the area weights (graph_edit.h): weights set by hand before it
  // are gone after it, and the user is told so (undo brings them back).
  const bool reset = hasHandSetWeights(graph_) && !hasHandSetWeights(after);
  undo_.push(new GraphCommand(this, graph_, std::move(after), text, merge_id));
  if (reset)
    emit notice(
        tr("%1 recomputed the node weights from the areas: the weights set by hand are gone (Undo brings them back)")
            .arg(text));
  return {};
}

void AuthorSession::setGraph(const FurnitureGraph& g) {
  graph_ = g;
  emit graphChanged();
}

void AuthorSession::restoreGraph(const FurnitureGraph& g, const QString& model_path, bool dirty) {
  // The model file holds no point indices: each node takes those of the re-run's node it is (the
  // pipeline is deterministic: same point count, same centre). A merged node takes the points of
  // the re-run's nodes whose counts and centres add up to it.
  FurnitureGraph restored = g;
  for (Node& n : restored.nodes) {
    if (n.indices) continue;
    for (const Node& fresh : result_.graph.nodes)
      if (fresh.points == n.points && (fresh.center - n.center).norm() < 1e-3f) n.indices = fresh.indices;
    if (n.indices) continue;
    for (const Node& a : result_.graph.nodes)
      for (const Node& b : result_.graph.nodes) {
        if (a.id >= b.id || n.indices || a.points + b.points != n.points || !a.indices || !b.indices) continue;
        const double w = double(a.points) / double(n.points);
        if ((float(w) * a.center + float(1 - w) * b.center - n.center).norm() > 1e-3f) continue;
        auto all = std::make_shared<std::vector<int>>(*a.indices);
        all->insert(all->end(), b.indices->begin(), b.indices->end());
        n.indices = std::move(all);
      }
  }
  undo_.clear();
  graph_ = std::move(restored);
  model_path_ = model_path;
  dirty_ = !dirty;  // force the signal
  setDirty(dirty);
  emit graphChanged();
}

void AuthorSession::setDirty(bool d) {
  if (d == dirty_) return;
  dirty_ = d;
  emit dirtyChanged(d);
}

void AuthorSession::setModelName(const QString& name, const QString& cls) {
  name_ = name;
  cls_ = cls;
}

namespace {

/// Reads back what saveModel wrote, before the window says "Saved": a model or cloud that the
/// readers refuse, or that differs from what was written (a full disk, a file replaced meanwhile),
/// is an error now rather than when the model is next opened. Throws InputError.
void checkSaved(const FurnitureModelFile& m, const Cloud* cloud, const QString& path) {
  const std::string file = path.toStdString();
  const FurnitureModelFile back = readModel(file);  // the reader's own message if it is broken
  if (back.name != m.name || back.cls != m.cls || back.graph.nodes.size() != m.graph.nodes.size() ||
      back.graph.edges.size() != m.graph.edges.size() || back.cloud != m.cloud)
    throw InputError(file, "the model read back differs from the one saved (name, class, nodes, edges or cloud)");
  if (!cloud) return;
  const std::string cloud_file = QFileInfo(path).dir().filePath(QString::fromStdString(m.cloud)).toStdString();
  const Cloud c = loadCloud(cloud_file);
  if (c.size() != cloud->size())
    throw InputError(cloud_file, "the cloud read back has " + std::to_string(c.size()) + " points, " +
                                     std::to_string(cloud->size()) + " were saved");
}

}  // namespace

void AuthorSession::saveModel(const QString& path, bool overwrite) {
  if (!hasGraph()) throw InputError(path.toStdString(), "there is no model graph to save yet (run the pipeline)");
  const std::string file = QFileInfo(path).fileName().toStdString();
  if (file.size() < 9 || file.substr(file.size() - 9) != ".fgm.json")
    throw InputError(path.toStdString(), "a model file's name ends in .fgm.json");
  // NAME.fgm.json and its cloud NAME.pcd share the file's base name: the model is named after the
  // file it is saved as, and never writes the cloud of a model of another name.
  const std::string base = file.substr(0, file.size() - 9);
  if (const std::string why = plainNameProblem(base); !why.empty())
    throw InputError(path.toStdString(), "model name '" + printable(base) + "' " + why);
  name_ = QString::fromStdString(base);
  FurnitureModelFile m;
  const Cloud* cloud = nullptr;
  Cloud opened_cloud;
  if (!opened_.name.empty()) {
    m = opened_;
    m.graph = graph_;
    m.name = name_.toStdString();
    m.cls = cls_.toStdString();
    m.date = isoNow();
    if (!model_path_.isEmpty()) rebaseSources(m, model_path_.toStdString(), path.toStdString());
    if (!m.cloud.empty()) {
      m.cloud = m.name + ".pcd";
      opened_cloud = result_.registration.merged;
      cloud = &opened_cloud;
    }
  } else {
    std::vector<std::string> files;
    for (const QString& p : paths_) files.push_back(sourcePathFor(p.toStdString(), path.toStdString()));
    m = makeModelFile(result_, graph_, params_, name_.toStdString(), cls_.toStdString(), files);
    cloud = &result_.registration.merged;
  }
  if (cloud && cloud->empty()) m.cloud.clear(), cloud = nullptr;
  if (cloud)
    writeModelAndCloud(m, *cloud, path.toStdString(), overwrite);
  else
    writeModel(m, path.toStdString(), overwrite);
  checkSaved(m, cloud, path);
  if (!opened_.name.empty()) opened_.sources = m.sources;  // now relative to where it was saved
  model_path_ = path;
  undo_.setClean();
  setDirty(false);
}

void AuthorSession::openModel(const QString& path) {
  if (busy()) throw InputError(path.toStdString(), "the pipeline is running; cancel it first");
  FurnitureModelFile m = readModel(path.toStdString());  // throws with the validation message
  Cloud cloud;
  if (!m.cloud.empty()) {
    const QString cp = QFileInfo(path).dir().filePath(QString::fromStdString(m.cloud));
    if (QFileInfo::exists(cp)) cloud = loadCloud(cp.toStdString());
  }
  paths_.clear();
  raw_.clear();
  levelled_.clear();
  result_ = AuthorResult{};
  result_.registration.merged = std::move(cloud);
  stage_ = shown_ = Stage::Empty;
  opened_ = m;
  name_ = QString::fromStdString(m.name);
  cls_ = QString::fromStdString(m.cls);
  try {
    authorParamsFromJson(m.parameters, params_, path.toStdString());
  } catch (const InputError&) {
    // Models built by `model build` hold only some groups; unknown ones keep the defaults.
  }
  undo_.clear();
  graph_ = m.graph;
  model_path_ = path;
  setDirty(false);
  emit viewsChanged();
  emit paramsChanged();
  emit stageChanged();
  emit graphChanged();
}

}  // namespace fg::ui
