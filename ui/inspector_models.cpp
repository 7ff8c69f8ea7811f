#include "inspector_models.h"

#include <QColor>
#include <QCoreApplication>
#include <QFont>

#include "item_models.h"

namespace fg::ui {

bool subgraphCosted(const SubgraphScore& s, const DetectionParams* params) {
  return !s.rejection.empty() && params && params->verify && params->ruleCost(s.rules) < 1.0f;
}

QString subgraphVerdict(const SubgraphScore& s, const DetectionParams* params) {
  if (s.rejection.empty()) return {};
  const QString why = QString::fromStdString(s.rejection);
  if (subgraphCosted(s, params))
    return QCoreApplication::translate("Inspector", "costs %1: %2")
        .arg(double(params->ruleCost(s.rules)), 0, 'f', 2)
        .arg(why);
  return QCoreApplication::translate("Inspector", "ruled out: %1").arg(why);
}

QString verdictText(fg::Verdict v) {
  switch (v) {
    case fg::Verdict::TruePositive: return QObject::tr("true positive");
    case fg::Verdict::FalsePositive: return QObject::tr("false positive");
    case fg::Verdict::Ignored: return QObject::tr("ignored (not expected)");
  }
  return {};
}

namespace {

QString num(double v, int d) {
  return QString::number(v, 'f', d);
}

QString termsTip(const ComponentSimilarity& s) {
  const char* names[3] = {"height", "height std", "area"};
  QString t = QObject::tr("s = %1 (eq. 5.2–5.5)").arg(num(s.s, 4));
  for (int i = 0; i < 3; ++i) {
    const auto& x = s.terms[std::size_t(i)];
    t += QStringLiteral("\n%1: model %2, scene %3, ε %4, d %5, weight %6")
             .arg(QString::fromLatin1(names[i]))
             .arg(num(x.model, 3), num(x.scene, 3), num(x.eps, 3), num(x.d, 3), num(x.weight, 2));
  }
  return t;
}

}  // namespace

// ---------------------------------------------------------------------------------------------
void DetectionsModel::setScene(const InspectedScene& s) {
  beginResetModel();
  s_ = s;
  endResetModel();
}

int DetectionsModel::rowCount(const QModelIndex& parent) const {
  return parent.isValid() || !s_.result ? 0 : int(s_.result->detections.size());
}
int DetectionsModel::columnCount(const QModelIndex& parent) const {
  return parent.isValid() ? 0 : ColumnCount;
}

QVariant DetectionsModel::data(const QModelIndex& index, int role) const {
  if (!index.isValid() || index.row() >= rowCount()) return {};
  const Detection& d = s_.result->detections[std::size_t(index.row())];
  const bool judged = s_.judgement && std::size_t(index.row()) < s_.judgement->detections.size();
  if (role == Qt::ForegroundRole && index.column() == Judged && judged)
    return s_.judgement->detections[std::size_t(index.row())].verdict == fg::Verdict::TruePositive
               ? QColor(30, 130, 30)
               : QColor(190, 30, 30);
  if (role == Qt::UserRole) return index.row();
  if (role == Qt::EditRole && index.column() == Score) return double(d.score);
  if (role == Qt::ToolTipRole && index.column() == Score && d.verification.done) {
    const Verification& v = d.verification;
    const QString evidence =
        v.sensor ? tr("verified against the sensor: %1 of %2 visible points explained, %3 seen through, %4 hidden")
                       .arg(v.explained)
                       .arg(v.visible)
                       .arg(v.violated)
                       .arg(v.hidden)
                 : tr("fitted to the scene's points, no sensor known: %1 of %2 model points on the scene's")
                       .arg(v.explained)
                       .arg(v.visible);
    return tr("decision %1, front (%2, %3); %4; %5 of %6 scene points inside it intrude")
        .arg(num(d.decision, 3), num(v.front.x(), 2), num(v.front.y(), 2), evidence)
        .arg(v.intruding)
        .arg(v.inside);
  }
  if (role != Qt::DisplayRole) return {};
  switch (index.column()) {
    case Class: return QString::fromStdString(d.cls);
    case Model: return QString::fromStdString(d.model_name);
    case Score: return num(d.score, 3);
    case Subgraph: return QString::fromStdString(d.subgraph);
    case Center:
      return QStringLiteral("%1, %2, %3")
          .arg(num(d.box.center.x(), 2), num(d.box.center.y(), 2), num(d.box.center.z(), 2));
    case Size:
      return QStringLiteral("%1 × %2 × %3").arg(num(d.box.size.x(), 2), num(d.box.size.y(), 2), num(d.box.size.z(), 2));
    case Judged: {
      if (!judged) return QString();
      const JudgedDetection& j = s_.judgement->detections[std::size_t(index.row())];
      QString t = verdictText(j.verdict);
      if (j.truth >= 0 && s_.truth)
        t += QStringLiteral(" (%1)").arg(QString::fromStdString(s_.truth->objects[std::size_t(j.truth)].instance));
      else if (j.verdict == fg::Verdict::FalsePositive)
        t += tr(" (on %1)").arg(QString::fromStdString(j.truth_class));
      return t;
    }
    default: return {};
  }
}

QVariant DetectionsModel::headerData(int section, Qt::Orientation o, int role) const {
  if (o != Qt::Horizontal || role != Qt::DisplayRole) return {};
  static const char* names[] = {"Class", "Model", "Score", "Subgraph", "Centre [m]", "Size [m]", "Ground truth"};
  return section >= 0 && section < ColumnCount ? tr(names[section]) : QVariant();
}

// ---------------------------------------------------------------------------------------------
void SimilarityModel::setScene(const InspectedScene& s) {
  beginResetModel();
  s_ = s;
  endResetModel();
}

int SimilarityModel::rowCount(const QModelIndex& parent) const {
  return parent.isValid() || !s_.result ? 0 : int(s_.result->graphs.size());
}
int SimilarityModel::columnCount(const QModelIndex& parent) const {
  return parent.isValid() || !s_.library ? 0 : int(s_.library->models.size());
}

QVariant SimilarityModel::data(const QModelIndex& index, int role) const {
  if (!index.isValid() || index.row() >= rowCount() || index.column() >= columnCount()) return {};
  const auto& row = s_.result->comparisons[std::size_t(index.row())];
  if (std::size_t(index.column()) >= row.size()) return {};
  const ModelComparison& mc = row[std::size_t(index.column())];
  switch (role) {
    case Qt::DisplayRole: return num(mc.main.s, 3);
    case Qt::EditRole: return double(mc.main.s);
    case Qt::ToolTipRole: {
      QString t = termsTip(mc.main);
      if (mc.candidate)
        t += mc.best >= 0 ? tr("\ncandidate: graph score %1").arg(num(mc.score, 3))
                          : tr("\ncandidate, ruled out: %1").arg(QString::fromStdString(mc.rejection));
      return t;
    }
    case Qt::BackgroundRole: return mc.candidate ? QVariant(QColor(200, 235, 200)) : QVariant();
    case Qt::FontRole:
      if (mc.candidate) {
        QFont f;
        f.setBold(true);
        return f;
      }
      return {};
    case Qt::TextAlignmentRole: return int(Qt::AlignRight | Qt::AlignVCenter);
    case Qt::UserRole: return mc.candidate;
    default: return {};
  }
}

QVariant SimilarityModel::headerData(int section, Qt::Orientation o, int role) const {
  if (!s_.result || !s_.library) return {};
  if (o == Qt::Horizontal) {
    if (section < 0 || std::size_t(section) >= s_.library->models.size()) return {};
    const FurnitureModelFile& m = s_.library->models[std::size_t(section)];
    if (role == Qt::DisplayRole) return QString::fromStdString(m.name);
    if (role == Qt::ToolTipRole) return QString::fromStdString(m.cls + " — " + s_.library->files[std::size_t(section)]);
    return {};
  }
  if (section < 0 || std::size_t(section) >= s_.result->graphs.size() || role != Qt::DisplayRole) return {};
  const SceneGraph& g = s_.result->graphs[std::size_t(section)];
  const Component& c = s_.result->components[std::size_t(g.main)];
  return QStringLiteral("H%1 (%2 m)").arg(g.main).arg(num(c.height, 2));
}

// ---------------------------------------------------------------------------------------------
void ComparisonModel::setScene(const InspectedScene& s) {
  s_ = s;
  rebuild();
}

void ComparisonModel::select(int graph, int model) {
  graph_ = graph;
  model_ = model;
  rebuild();
}

const ModelComparison* ComparisonModel::comparison() const {
  if (!s_.result || graph_ < 0 || model_ < 0 || std::size_t(graph_) >= s_.result->comparisons.size()) return nullptr;
  const auto& row = s_.result->comparisons[std::size_t(graph_)];
  return std::size_t(model_) < row.size() ? &row[std::size_t(model_)] : nullptr;
}

void ComparisonModel::rebuild() {
  beginResetModel();
  rows_.clear();
  if (const ModelComparison* mc = comparison())
    for (std::size_t s = 0; s < mc->subgraphs.size(); ++s) {
      rows_.push_back({int(s), -1});
      for (std::size_t k = 0; k < mc->subgraphs[s].nodes.size(); ++k) rows_.push_back({int(s), int(k)});
    }
  endResetModel();
}

int ComparisonModel::rowCount(const QModelIndex& parent) const {
  return parent.isValid() ? 0 : int(rows_.size());
}
int ComparisonModel::columnCount(const QModelIndex& parent) const {
  return parent.isValid() ? 0 : ColumnCount;
}

QVariant ComparisonModel::data(const QModelIndex& index, int role) const {
  const ModelComparison* mc = comparison();
  if (!mc || !index.isValid() || std::size_t(index.row()) >= rows_.size()) return {};
  const Row& r = rows_[std::size_t(index.row())];
  const SubgraphScore& s = mc->subgraphs[std::size_t(r.subgraph)];
  const bool best = r.subgraph == mc->best;
  const FurnitureGraph& model = s_.library->models[std::size_t(mc->model)].graph;
  if (role == Qt::FontRole && r.node < 0) {
    QFont f;
    f.setBold(true);
    return f;
  }
  if (role == Qt::BackgroundRole && best && r.node < 0) return QColor(200, 235, 200);
  if (role == Qt::ForegroundRole && r.node < 0 && !s.rejection.empty())
    return subgraphCosted(s, s_.params) ? QColor(170, 110, 0) : QColor(190, 30, 30);
  if (r.node >= 0) {
    const NodeMatch& m = s.nodes[std::size_t(r.node)];
    if (role == Qt::ToolTipRole && m.component >= 0) return termsTip(m.similarity);
    if (role == Qt::DecorationRole && index.column() == Node)
      if (const fg::Node* n = model.node(m.node)) return typeColor(n->type);
    if (role == Qt::EditRole && index.column() == Similarity) return double(m.similarity.s);
    if (role != Qt::DisplayRole) return {};
    const fg::Node* n = model.node(m.node);
    switch (index.column()) {
      case Node:
        return n ? QStringLiteral("%1 %2").arg(m.node).arg(QString::fromStdString(n->label)) : QString::number(m.node);
      case Component: {
        if (m.component < 0) return tr("— none");
        const fg::Component& c = s_.result->components[std::size_t(m.component)];
        const char t = c.type == ComponentType::Horizontal ? 'H' : c.type == ComponentType::Vertical ? 'V' : 'L';
        return QStringLiteral("%1%2 (%3 m)").arg(QLatin1Char(t)).arg(m.component).arg(num(c.height, 2));
      }
      case Weight: return num(100.0 * double(m.weight), 1) + QStringLiteral(" %");
      case Similarity: return m.component < 0 ? QString() : num(m.similarity.s, 3);
      default: return {};
    }
  }
  if (role == Qt::EditRole && index.column() == Score) return double(s.score);
  if (role != Qt::DisplayRole) return {};
  switch (index.column()) {
    case Subgraph: return QString::fromStdString(s.name);
    case Score: return num(s.score, 3);
    case Note: {
      QString t;
      if (!s.rejection.empty())
        t = subgraphVerdict(s, s_.params);
      else if (best)
        t = tr("best subgraph");
      t += tr("%1area shown %2 %")
               .arg(t.isEmpty() ? QString() : QStringLiteral("; "))
               .arg(num(100.0 * double(s.area_share), 0));
      if (!s.unmatched.empty()) t += tr("; %1 scene components unmatched").arg(s.unmatched.size());
      return t;
    }
    default: return {};
  }
}

QVariant ComparisonModel::headerData(int section, Qt::Orientation o, int role) const {
  if (o != Qt::Horizontal || role != Qt::DisplayRole) return {};
  static const char* names[] = {"Subgraph", "Score s_F",    "Model node", "Scene component",
                                "Weight w", "Similarity s", "Note"};
  return section >= 0 && section < ColumnCount ? tr(names[section]) : QVariant();
}

}  // namespace fg::ui
